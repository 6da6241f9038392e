//! TOML decoding with positions: typed sections from spanned TOML values, `--set` overrides
//! spliced into the document, and serde's messages rewritten into located, house-style errors
//! with "did you mean" suggestions.

use serde::de::{DeserializeOwned, IntoDeserializer};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::ParamError;

/// Turns spanned TOML values into typed sections, and errors into located `ParamError`s.
pub struct Decoder<'a> {
    text: &'a str,
    origin: &'a str,
    /// Key paths set on the command line, with the `--set` text that set them.
    overrides: Vec<(String, String)>,
}

/// Span start used for values spliced in from `--set`; never a real file position.
const OVERRIDE_SPAN: usize = usize::MAX / 2;

impl<'a> Decoder<'a> {
    /// A decoder for the parameter text `text`; `origin` names it in error messages.
    pub fn new(text: &'a str, origin: &'a str) -> Self {
        Self {
            text,
            origin,
            overrides: Vec::new(),
        }
    }

    /// Parses the text into a spanned document; a syntax error is located in the file.
    pub fn parse_document(&self) -> Result<DeTable<'a>, ParamError> {
        let (text, origin) = (self.text, self.origin);
        DeTable::parse(text)
            .map(|doc| doc.into_inner())
            .map_err(|e| {
                let location = match e.span() {
                    Some(span) => format!("{origin}:{}", line_col(text, span.start)),
                    None => origin.to_string(),
                };
                ParamError {
                    location,
                    key: String::new(),
                    message: format!("invalid TOML: {}", e.message()),
                }
            })
    }

    /// Deserialises one section (or sub-table) into `T`, with `prefix` its dotted path.
    pub fn decode<T: DeserializeOwned>(
        &self,
        value: Spanned<DeValue<'a>>,
        prefix: &str,
    ) -> Result<T, ParamError> {
        let result: Result<T, serde_path_to_error::Error<toml::de::Error>> =
            serde_path_to_error::deserialize(value.into_deserializer());
        result.map_err(|err| {
            let inner = err.inner();
            let mut key = join(prefix, &err.path().to_string());
            let raw = inner.message().to_string();
            let message = explain(&raw, &mut key);
            let location = self.locate_span(&key, inner.span());
            ParamError {
                location,
                key,
                message,
            }
        })
    }

    /// An error at `key` located by `span`.
    pub fn located(
        &self,
        key: &str,
        span: Option<std::ops::Range<usize>>,
        message: String,
    ) -> ParamError {
        ParamError {
            location: self.locate_span(key, span),
            key: key.to_string(),
            message,
        }
    }

    /// `file:line:col` of a span, or the `--set` that produced the key.
    pub fn locate_span(&self, key: &str, span: Option<std::ops::Range<usize>>) -> String {
        if let Some(set) = self.override_for(key) {
            return format!("--set {set}");
        }
        match span {
            Some(s) if s.start < OVERRIDE_SPAN && s.start <= self.text.len() => {
                format!("{}:{}", self.origin, line_col(self.text, s.start))
            }
            _ => self.origin.to_string(),
        }
    }

    fn override_for(&self, key: &str) -> Option<&str> {
        self.overrides
            .iter()
            .rev()
            .find(|(path, _)| key == path || key.starts_with(&format!("{path}.")))
            .map(|(_, set)| set.as_str())
    }

    /// A validation error at `key`: located at the key's value in the file if it is there,
    /// else at its section header, else at the file.
    pub fn error_at_key(&self, doc: &DeTable<'a>, key: String, message: String) -> ParamError {
        let location = if let Some(set) = self.override_for(&key) {
            format!("--set {set}")
        } else {
            let mut span = None;
            let parts: Vec<&str> = key.split('.').collect();
            // Longest prefix of the path that exists in the document.
            for n in (1..=parts.len()).rev() {
                if let Some(s) = find_span(doc, &parts[..n]) {
                    span = Some(s);
                    break;
                }
            }
            match span {
                Some(s) if s < OVERRIDE_SPAN => {
                    format!("{}:{}", self.origin, line_col(self.text, s))
                }
                _ => self.origin.to_string(),
            }
        };
        ParamError {
            location,
            key,
            message,
        }
    }

    /// Splices `key.path=value` into the document. The value is parsed as TOML; if it is not
    /// valid TOML it is taken as a string, so `--set output.dir=out/x` works unquoted.
    pub fn apply_override(&mut self, doc: &mut DeTable<'a>, set: &str) -> Result<(), ParamError> {
        let bad = |message: String| ParamError {
            location: format!("--set {set}"),
            key: String::new(),
            message,
        };
        let (path, raw) = set
            .split_once('=')
            .ok_or_else(|| bad("expected key.path=value".into()))?;
        let path = path.trim();
        let raw = raw.trim();
        if path.is_empty() || path.split('.').any(|p| p.is_empty()) {
            return Err(bad(format!("`{path}` is not a dotted key path")));
        }
        let value = parse_override_value(raw);
        let parts: Vec<&str> = path.split('.').collect();
        let mut table = doc;
        for (n, part) in parts.iter().enumerate() {
            let last = n + 1 == parts.len();
            let key = Spanned::new(
                OVERRIDE_SPAN..OVERRIDE_SPAN,
                std::borrow::Cow::Owned(part.to_string()),
            );
            if last {
                table.insert(key, Spanned::new(OVERRIDE_SPAN..OVERRIDE_SPAN, value));
                break;
            }
            let entry = table.entry(key).or_insert_with(|| {
                Spanned::new(OVERRIDE_SPAN..OVERRIDE_SPAN, DeValue::Table(DeTable::new()))
            });
            match entry.get_mut() {
                DeValue::Table(t) => table = t,
                _ => {
                    return Err(bad(format!(
                        "`{}` is a value, not a table, so `{path}` cannot be set",
                        parts[..=n].join(".")
                    )));
                }
            }
        }
        self.overrides.push((path.to_string(), set.to_string()));
        Ok(())
    }
}

/// The few bytes of each `--set` text are leaked so the parsed value can live as long as the
/// document; this happens once per override per run.
fn parse_override_value(raw: &str) -> DeValue<'static> {
    let text: &'static str = Box::leak(format!("v = {raw}").into_boxed_str());
    if let Ok(t) = DeTable::parse(text) {
        let mut t = t.into_inner();
        t.make_owned();
        if let Some((_, v)) = t.into_iter().next() {
            // Re-span the value so errors inside it are attributed to the override.
            return respan(v.into_inner());
        }
    }
    DeValue::String(std::borrow::Cow::Owned(raw.to_string()))
}

fn respan(v: DeValue<'static>) -> DeValue<'static> {
    match v {
        DeValue::Array(a) => {
            let mut out = toml::de::DeArray::new();
            for item in a {
                out.push(Spanned::new(
                    OVERRIDE_SPAN..OVERRIDE_SPAN,
                    respan(item.into_inner()),
                ));
            }
            DeValue::Array(out)
        }
        DeValue::Table(t) => {
            let mut out = DeTable::new();
            for (k, item) in t {
                out.insert(
                    Spanned::new(OVERRIDE_SPAN..OVERRIDE_SPAN, k.into_inner()),
                    Spanned::new(OVERRIDE_SPAN..OVERRIDE_SPAN, respan(item.into_inner())),
                );
            }
            DeValue::Table(out)
        }
        other => other,
    }
}

/// Span start of the value at `path` (or of its key when the value has no span).
fn find_span(doc: &DeTable<'_>, path: &[&str]) -> Option<usize> {
    let (first, rest) = path.split_first()?;
    let (k, v) = doc.iter().find(|(k, _)| k.get_ref().as_ref() == *first)?;
    if rest.is_empty() {
        return Some(if v.span().start < OVERRIDE_SPAN {
            v.span().start
        } else {
            k.span().start
        });
    }
    match v.get_ref() {
        DeValue::Table(t) => find_span(t, rest),
        DeValue::Array(a) => {
            let idx: usize = rest[0].parse().ok()?;
            let item = a.get(idx)?;
            if rest.len() == 1 {
                Some(item.span().start)
            } else {
                None
            }
        }
        _ => None,
    }
}

fn join(prefix: &str, path: &str) -> String {
    if path == "." || path.is_empty() {
        prefix.to_string()
    } else if prefix.is_empty() {
        path.to_string()
    } else {
        format!("{prefix}.{path}")
    }
}

/// 1-based `line:column` of a byte offset.
fn line_col(text: &str, offset: usize) -> String {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rfind('\n').map_or(offset, |p| offset - p - 1) + 1;
    format!("{line}:{col}")
}

/// Rewrites serde's messages into the house style, adding "did you mean" where it helps.
/// For an unknown key the key path is completed with the offending name.
fn explain(raw: &str, key: &mut String) -> String {
    if let Some(rest) = raw.strip_prefix("unknown field `") {
        let (name, tail) = rest.split_once('`').unwrap_or((rest, ""));
        if !key.ends_with(name) {
            *key = join(key, name);
        }
        let expected = backticked(tail);
        let hint = suggestion(
            name,
            &expected.iter().map(String::as_str).collect::<Vec<_>>(),
        );
        let allowed = if expected.is_empty() {
            String::new()
        } else {
            format!(" (allowed here: {})", expected.join(", "))
        };
        return format!("unknown key{hint}{allowed}");
    }
    if let Some(rest) = raw.strip_prefix("unknown variant `") {
        let (name, tail) = rest.split_once('`').unwrap_or((rest, ""));
        let expected = backticked(tail);
        let hint = suggestion(
            name,
            &expected.iter().map(String::as_str).collect::<Vec<_>>(),
        );
        return format!(
            "unknown value \"{name}\"{hint} (allowed: {})",
            expected
                .iter()
                .map(|e| format!("\"{e}\""))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if let Some(rest) = raw.strip_prefix("invalid type: ") {
        if let Some((found, expected)) = rest.split_once(", expected ") {
            return format!(
                "wrong type: expected {}, found {found}",
                friendly_type(expected)
            );
        }
    }
    if let Some(rest) = raw.strip_prefix("missing field `") {
        let (name, _) = rest.split_once('`').unwrap_or((rest, ""));
        *key = join(key, name);
        return "required key is missing".to_string();
    }
    if let Some(rest) = raw.strip_prefix("invalid length ") {
        return format!("wrong number of entries: {rest}");
    }
    if raw.starts_with("invalid value: integer") && raw.contains("expected usize") {
        return "must be a non-negative integer".to_string();
    }
    raw.to_string()
}

fn friendly_type(expected: &str) -> String {
    match expected {
        "f64" | "f32" => "a number".to_string(),
        "usize" | "u64" | "u32" | "i64" | "i32" => "an integer".to_string(),
        "a boolean" => "true or false".to_string(),
        other => other.to_string(),
    }
}

fn backticked(text: &str) -> Vec<String> {
    text.split('`')
        .enumerate()
        .filter(|(i, _)| i % 2 == 1)
        .map(|(_, s)| s.to_string())
        .collect()
}

/// "; did you mean `x`?" for the closest candidate within a small edit distance.
pub fn suggestion(name: &str, candidates: &[&str]) -> String {
    let best = candidates
        .iter()
        .map(|c| (strsim::damerau_levenshtein(name, c), *c))
        .min_by_key(|(d, _)| *d);
    match best {
        Some((d, c)) if d <= 3.max(name.len() / 3) && d < name.len().max(c.len()) => {
            format!("; did you mean `{c}`?")
        }
        _ => String::new(),
    }
}
