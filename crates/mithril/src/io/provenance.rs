//! Where a file came from: the `Code` group of every snapshot (name, version, git commit,
//! build profile and target features, compiler, date, host, command line).
//!
//! The library knows its own version; the binary that links it knows how it was built and
//! says so once at start-up (`set_build`), so that a commit rebuilds only the binary.

use std::sync::OnceLock;
use std::time::{SystemTime, UNIX_EPOCH};

/// How the running program was built.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Build {
    pub git_hash: String,
    pub profile: String,
    pub target_features: String,
    pub compiler: String,
}

static BUILD: OnceLock<Build> = OnceLock::new();

/// Records the build of the running binary (first call wins).
pub fn set_build(build: Build) {
    let _ = BUILD.set(build);
}

/// The `Code` group's attributes, as (name, text).
pub fn code_attributes() -> Vec<(&'static str, String)> {
    let unknown = || "unknown (not recorded by this program)".to_string();
    let build = BUILD.get();
    vec![
        ("Name", "Mithril".into()),
        ("Version", env!("CARGO_PKG_VERSION").into()),
        (
            "GitHash",
            build.map_or_else(unknown, |b| b.git_hash.clone()),
        ),
        (
            "BuildProfile",
            build.map_or_else(unknown, |b| b.profile.clone()),
        ),
        (
            "TargetFeatures",
            build.map_or_else(unknown, |b| b.target_features.clone()),
        ),
        (
            "Compiler",
            build.map_or_else(unknown, |b| b.compiler.clone()),
        ),
        ("Date", utc_now()),
        ("Host", host()),
        (
            "CommandLine",
            std::env::args().collect::<Vec<_>>().join(" "),
        ),
    ]
}

fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|h| h.trim().to_string())
        .unwrap_or_else(|_| "unknown".into())
}

/// The current time as ISO 8601 UTC, e.g. 2026-12-18T10:14:03Z.
pub fn utc_now() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    iso8601(secs)
}

/// Seconds since 1970-01-01T00:00:00Z as ISO 8601, by the days-to-civil-date conversion of
/// the proleptic Gregorian calendar (eras of 400 years).
fn iso8601(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_convert_to_the_calendar() {
        assert_eq!(iso8601(0), "1970-01-01T00:00:00Z");
        // 2000-02-29 (a leap day of a year divisible by 400), 12:34:56.
        assert_eq!(iso8601(951_827_696), "2000-02-29T12:34:56Z");
        assert_eq!(iso8601(1_797_588_843), "2026-12-18T10:14:03Z");
    }
}
