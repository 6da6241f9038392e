//! Checkpoint files: the complete state of a run at full precision, for an exact restart.
//!
//! Layout (little-endian): the magic `MITHRIL-CHECKPOINT`, a format version (u32), then
//! entries `name_len: u32, name, tag: u8, count: u64, payload`, and last a 64-bit checksum of
//! every byte before it. Entries are named values: scalars, strings, and whole fields of the
//! registry (`particles::field`), so a checkpoint holds whatever the field declarations say,
//! in their order. The checksum (FNV-1a, 64 bit) detects a truncated or damaged file; the
//! writer goes through a temporary file and a rename, so a kill leaves the previous checkpoint
//! intact.

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::math::Vector;
use crate::particles::field::{Column, ColumnMut, FieldSet};

const MAGIC: &[u8] = b"MITHRIL-CHECKPOINT";
const VERSION: u32 = 1;

const TAG_F64: u8 = 1;
const TAG_U64: u8 = 2;
const TAG_U8: u8 = 3;
const TAG_BOOL: u8 = 4;
const TAG_VECTOR: u8 = 5;
const TAG_STRING: u8 = 6;
/// D x D matrices, row-major, preceded by D.
const TAG_MATRIX: u8 = 7;

#[derive(Debug, Error)]
pub enum CheckpointError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a Mithril checkpoint, or written by another format version")]
    NotACheckpoint { path: PathBuf },
    #[error("{path}: checksum mismatch: the file is truncated or damaged")]
    Checksum { path: PathBuf },
    #[error("{path}: {message}")]
    Malformed { path: PathBuf, message: String },
}

/// FNV-1a over bytes (Fowler, Noll & Vo), 64-bit.
#[derive(Clone, Copy)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// Streams a checkpoint to `PATH.tmp`; `finish` appends the checksum and renames it to `PATH`.
pub struct CheckpointWriter {
    out: BufWriter<File>,
    hash: Fnv,
    tmp: PathBuf,
    path: PathBuf,
}

impl CheckpointWriter {
    pub fn create(path: &Path) -> Result<Self, CheckpointError> {
        let tmp = path.with_extension("tmp");
        let file = File::create(&tmp).map_err(|source| CheckpointError::Io {
            path: tmp.clone(),
            source,
        })?;
        let mut w = Self {
            out: BufWriter::with_capacity(1 << 20, file),
            hash: Fnv::new(),
            tmp,
            path: path.to_owned(),
        };
        w.raw(MAGIC)?;
        w.raw(&VERSION.to_le_bytes())?;
        Ok(w)
    }

    fn raw(&mut self, bytes: &[u8]) -> Result<(), CheckpointError> {
        self.hash.update(bytes);
        self.out
            .write_all(bytes)
            .map_err(|source| CheckpointError::Io {
                path: self.tmp.clone(),
                source,
            })
    }

    fn entry(&mut self, name: &str, tag: u8, count: usize) -> Result<(), CheckpointError> {
        self.raw(&(name.len() as u32).to_le_bytes())?;
        self.raw(name.as_bytes())?;
        self.raw(&[tag])?;
        self.raw(&(count as u64).to_le_bytes())
    }

    pub fn f64(&mut self, name: &str, v: f64) -> Result<(), CheckpointError> {
        self.f64s(name, &[v])
    }

    pub fn u64(&mut self, name: &str, v: u64) -> Result<(), CheckpointError> {
        self.u64s(name, &[v])
    }

    pub fn f64s(&mut self, name: &str, v: &[f64]) -> Result<(), CheckpointError> {
        self.entry(name, TAG_F64, v.len())?;
        for x in v {
            self.raw(&x.to_le_bytes())?;
        }
        Ok(())
    }

    pub fn u64s(&mut self, name: &str, v: &[u64]) -> Result<(), CheckpointError> {
        self.entry(name, TAG_U64, v.len())?;
        for x in v {
            self.raw(&x.to_le_bytes())?;
        }
        Ok(())
    }

    pub fn string(&mut self, name: &str, s: &str) -> Result<(), CheckpointError> {
        self.entry(name, TAG_STRING, s.len())?;
        self.raw(s.as_bytes())
    }

    /// One registry field, under `prefix.name`.
    pub fn column<const D: usize>(
        &mut self,
        name: &str,
        column: Column<'_, D>,
    ) -> Result<(), CheckpointError> {
        match column {
            Column::F64(v) => self.f64s(name, v),
            Column::U64(v) => self.u64s(name, v),
            Column::U8(v) => {
                self.entry(name, TAG_U8, v.len())?;
                self.raw(v)
            }
            Column::Bool(v) => {
                self.entry(name, TAG_BOOL, v.len())?;
                let bytes: Vec<u8> = v.iter().map(|&b| u8::from(b)).collect();
                self.raw(&bytes)
            }
            Column::Vector(v) => {
                self.entry(name, TAG_VECTOR, v.len())?;
                self.raw(&(D as u64).to_le_bytes())?;
                for x in v {
                    for k in 0..D {
                        self.raw(&x[k].to_le_bytes())?;
                    }
                }
                Ok(())
            }
            Column::Matrix(v) => {
                self.entry(name, TAG_MATRIX, v.len())?;
                self.raw(&(D as u64).to_le_bytes())?;
                for m in v {
                    for x in m.0.iter().flatten() {
                        self.raw(&x.to_le_bytes())?;
                    }
                }
                Ok(())
            }
        }
    }

    /// Every checkpointed field of `set`, each under `prefix.name`.
    pub fn field_set<const D: usize>(
        &mut self,
        prefix: &str,
        set: &impl FieldSet<D>,
    ) -> Result<(), CheckpointError> {
        let mut result = Ok(());
        set.columns(&mut |spec, column| {
            if result.is_ok() && spec.checkpoint {
                result = self.column(&format!("{prefix}.{}", spec.name), column);
            }
        });
        result
    }

    /// Appends the checksum, syncs the file to disk and renames it into place.
    pub fn finish(mut self) -> Result<PathBuf, CheckpointError> {
        let sum = self.hash.0.to_le_bytes();
        let io = |path: &Path| {
            let path = path.to_owned();
            move |source| CheckpointError::Io { path, source }
        };
        self.out.write_all(&sum).map_err(io(&self.tmp))?;
        let file = self
            .out
            .into_inner()
            .map_err(|e| e.into_error())
            .map_err(io(&self.tmp))?;
        file.sync_all().map_err(io(&self.tmp))?;
        drop(file);
        std::fs::rename(&self.tmp, &self.path).map_err(io(&self.path))?;
        Ok(self.path)
    }
}

/// A checkpoint read into memory and verified.
pub struct Checkpoint {
    path: PathBuf,
    bytes: Vec<u8>,
    /// name -> (tag, count, payload range)
    entries: HashMap<String, (u8, usize, std::ops::Range<usize>)>,
}

impl Checkpoint {
    /// Reads and verifies `path` (magic, version, checksum, entry structure).
    pub fn open(path: &Path) -> Result<Self, CheckpointError> {
        let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
            path: path.to_owned(),
            source,
        })?;
        let not = || CheckpointError::NotACheckpoint {
            path: path.to_owned(),
        };
        let head = MAGIC.len() + 4;
        if bytes.len() < head + 8 || &bytes[..MAGIC.len()] != MAGIC {
            return Err(not());
        }
        if bytes[MAGIC.len()..head] != VERSION.to_le_bytes() {
            return Err(not());
        }
        let body = bytes.len() - 8;
        let mut hash = Fnv::new();
        hash.update(&bytes[..body]);
        if bytes[body..] != hash.0.to_le_bytes() {
            return Err(CheckpointError::Checksum {
                path: path.to_owned(),
            });
        }
        let malformed = |message: String| CheckpointError::Malformed {
            path: path.to_owned(),
            message,
        };
        let mut entries = HashMap::new();
        let mut at = head;
        let take = |at: &mut usize, n: usize| -> Result<std::ops::Range<usize>, CheckpointError> {
            if *at + n > body {
                return Err(malformed(format!("entry runs past the end at byte {at}")));
            }
            let r = *at..*at + n;
            *at += n;
            Ok(r)
        };
        while at < body {
            let r = take(&mut at, 4)?;
            let len = u32::from_le_bytes(bytes[r].try_into().unwrap()) as usize;
            let r = take(&mut at, len)?;
            let name = String::from_utf8(bytes[r].to_vec())
                .map_err(|_| malformed("an entry name is not UTF-8".into()))?;
            let tag = bytes[take(&mut at, 1)?.start];
            let r = take(&mut at, 8)?;
            let count = u64::from_le_bytes(bytes[r].try_into().unwrap()) as usize;
            let size = match tag {
                TAG_F64 | TAG_U64 => 8 * count,
                TAG_U8 | TAG_BOOL | TAG_STRING => count,
                TAG_VECTOR => {
                    let r = take(&mut at, 8)?;
                    let d = u64::from_le_bytes(bytes[r].try_into().unwrap()) as usize;
                    8 * d * count
                }
                TAG_MATRIX => {
                    let r = take(&mut at, 8)?;
                    let d = u64::from_le_bytes(bytes[r].try_into().unwrap()) as usize;
                    8 * d * d * count
                }
                t => return Err(malformed(format!("entry {name} has unknown type tag {t}"))),
            };
            let payload = take(&mut at, size)?;
            entries.insert(name, (tag, count, payload));
        }
        Ok(Self {
            path: path.to_owned(),
            bytes,
            entries,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn malformed(&self, message: String) -> CheckpointError {
        CheckpointError::Malformed {
            path: self.path.clone(),
            message,
        }
    }

    fn get(&self, name: &str, tag: u8) -> Result<(usize, &[u8]), CheckpointError> {
        let (t, count, range) = self
            .entries
            .get(name)
            .ok_or_else(|| self.malformed(format!("missing entry {name}")))?;
        if *t != tag {
            return Err(self.malformed(format!("entry {name} has type tag {t}, expected {tag}")));
        }
        Ok((*count, &self.bytes[range.clone()]))
    }

    pub fn has(&self, name: &str) -> bool {
        self.entries.contains_key(name)
    }

    pub fn f64s(&self, name: &str) -> Result<Vec<f64>, CheckpointError> {
        let (_, b) = self.get(name, TAG_F64)?;
        Ok(b.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect())
    }

    pub fn u64s(&self, name: &str) -> Result<Vec<u64>, CheckpointError> {
        let (_, b) = self.get(name, TAG_U64)?;
        Ok(b.chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
            .collect())
    }

    pub fn f64(&self, name: &str) -> Result<f64, CheckpointError> {
        self.scalar(name, self.f64s(name)?)
    }

    pub fn u64(&self, name: &str) -> Result<u64, CheckpointError> {
        self.scalar(name, self.u64s(name)?)
    }

    fn scalar<T: Copy>(&self, name: &str, v: Vec<T>) -> Result<T, CheckpointError> {
        match v[..] {
            [x] => Ok(x),
            _ => Err(self.malformed(format!("entry {name} has {} values, expected 1", v.len()))),
        }
    }

    pub fn string(&self, name: &str) -> Result<String, CheckpointError> {
        let (_, b) = self.get(name, TAG_STRING)?;
        String::from_utf8(b.to_vec()).map_err(|_| self.malformed(format!("{name} is not UTF-8")))
    }

    /// Fills one registry field from the entry `name`, which must hold `n` values.
    pub fn column<const D: usize>(
        &self,
        name: &str,
        n: usize,
        column: ColumnMut<'_, D>,
    ) -> Result<(), CheckpointError> {
        let tag = match column {
            ColumnMut::F64(_) => TAG_F64,
            ColumnMut::U64(_) => TAG_U64,
            ColumnMut::U8(_) => TAG_U8,
            ColumnMut::Bool(_) => TAG_BOOL,
            ColumnMut::Vector(_) => TAG_VECTOR,
            ColumnMut::Matrix(_) => TAG_MATRIX,
        };
        let (count, b) = self.get(name, tag)?;
        if count != n {
            return Err(self.malformed(format!("entry {name} has {count} values, expected {n}")));
        }
        match column {
            ColumnMut::F64(v) => *v = self.f64s(name)?,
            ColumnMut::U64(v) => *v = self.u64s(name)?,
            ColumnMut::U8(v) => *v = b.to_vec(),
            ColumnMut::Bool(v) => *v = b.iter().map(|&x| x != 0).collect(),
            ColumnMut::Vector(v) => {
                let d = b.len() / (8 * n.max(1));
                if n > 0 && d != D {
                    return Err(self.malformed(format!(
                        "entry {name} holds {d}-dimensional vectors, expected {D}"
                    )));
                }
                *v = b
                    .chunks_exact(8 * D)
                    .map(|c| {
                        Vector::from_fn(|k| {
                            f64::from_le_bytes(c[8 * k..8 * k + 8].try_into().unwrap())
                        })
                    })
                    .collect();
            }
            ColumnMut::Matrix(v) => {
                if n > 0 && b.len() != 8 * D * D * n {
                    return Err(
                        self.malformed(format!("entry {name} does not hold {D} x {D} matrices"))
                    );
                }
                *v = b
                    .chunks_exact(8 * D * D)
                    .map(|c| {
                        let x =
                            |k: usize| f64::from_le_bytes(c[8 * k..8 * k + 8].try_into().unwrap());
                        crate::math::Matrix(std::array::from_fn(|r| {
                            std::array::from_fn(|s| x(r * D + s))
                        }))
                    })
                    .collect();
            }
        }
        Ok(())
    }

    /// Fills every checkpointed field of `set` (sized to `n` first) from `prefix.name` entries.
    pub fn field_set<const D: usize>(
        &self,
        prefix: &str,
        n: usize,
        set: &mut impl FieldSet<D>,
    ) -> Result<(), CheckpointError> {
        self.field_set_allowing(prefix, n, set, &[])
    }

    /// As `field_set`, except that the fields named in `newer` (added after some checkpoints
    /// were written) may be absent from the file: they then keep their defaults.
    pub fn field_set_allowing<const D: usize>(
        &self,
        prefix: &str,
        n: usize,
        set: &mut impl FieldSet<D>,
        newer: &[&str],
    ) -> Result<(), CheckpointError> {
        set.resize(n);
        let mut result = Ok(());
        set.columns_mut(&mut |spec, column| {
            let name = format!("{prefix}.{}", spec.name);
            let absent_newer = newer.contains(&spec.name) && !self.has(&name);
            if result.is_ok() && spec.checkpoint && !absent_newer {
                result = self.column(&name, n, column);
            }
        });
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::Particles;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("mithril-ckpt-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join("c.ckpt")
    }

    fn sample() -> Particles<2> {
        let mut p = Particles::<2>::default();
        for i in 0..5 {
            let x = i as f64;
            p.push(
                i,
                0.1 * x,
                Vector([x, -x]),
                Vector([1.0 / 3.0, x]),
                x * x,
                0.2,
            );
        }
        p.visc.div_v_prev[3] = 1e-300;
        p
    }

    /// A checkpoint without a field set's newer fields reads with their defaults when they are
    /// named as newer, and is refused, naming an entry, when they are not.
    #[test]
    fn newer_fields_may_be_absent() {
        let path = temp("newer");
        let p = sample();
        let mut w = CheckpointWriter::create(&path).unwrap();
        w.field_set("gas", &p).unwrap();
        w.finish().unwrap();
        let c = Checkpoint::open(&path).unwrap();
        let with_half = || Particles::<2> {
            meshless: Some(Default::default()),
            ..Default::default()
        };
        let mut names = Vec::new();
        crate::hydro::meshless::fields::MeshlessFields::<2>::default()
            .columns(&mut |s, _| names.push(s.name));
        let mut q = with_half();
        c.field_set_allowing("gas", p.len(), &mut q, &names)
            .unwrap();
        assert_eq!(q.u, p.u);
        assert_eq!(q.meshless.as_ref().unwrap().since, vec![0.0; p.len()]);
        let mut q = with_half();
        let e = c.field_set("gas", p.len(), &mut q).unwrap_err().to_string();
        assert!(e.contains("gas."), "{e}");
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let path = temp("round");
        let p = sample();
        let mut w = CheckpointWriter::create(&path).unwrap();
        w.f64("time", 0.1 + 0.2).unwrap();
        w.string("params", "a = 1").unwrap();
        w.field_set("gas", &p).unwrap();
        w.finish().unwrap();
        let c = Checkpoint::open(&path).unwrap();
        assert_eq!(c.f64("time").unwrap().to_bits(), (0.1f64 + 0.2).to_bits());
        assert_eq!(c.string("params").unwrap(), "a = 1");
        let mut q = Particles::<2>::default();
        c.field_set("gas", p.len(), &mut q).unwrap();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        p.columns(&mut |s, col| a.push((s.name, format!("{col:?}"))));
        q.columns(&mut |s, col| b.push((s.name, format!("{col:?}"))));
        assert_eq!(a, b);
        assert!(q.visc.div_v_prev[0].is_nan());
    }

    #[test]
    fn truncation_and_damage_are_detected() {
        let path = temp("damage");
        let mut w = CheckpointWriter::create(&path).unwrap();
        w.field_set("gas", &sample()).unwrap();
        w.finish().unwrap();
        let good = std::fs::read(&path).unwrap();
        std::fs::write(&path, &good[..good.len() - 100]).unwrap();
        assert!(matches!(
            Checkpoint::open(&path),
            Err(CheckpointError::Checksum { .. })
        ));
        let mut bad = good.clone();
        bad[200] ^= 1;
        std::fs::write(&path, &bad).unwrap();
        assert!(matches!(
            Checkpoint::open(&path),
            Err(CheckpointError::Checksum { .. })
        ));
        std::fs::write(&path, b"hello").unwrap();
        assert!(matches!(
            Checkpoint::open(&path),
            Err(CheckpointError::NotACheckpoint { .. })
        ));
    }
}
