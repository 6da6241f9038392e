//! A CSV time series (`conserved.csv`, a module's `sinks.csv`): whole rows only, so a run
//! killed between flushes leaves no torn line, and cut back to its checkpoint on a restart.

use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

pub struct RowLog {
    out: BufWriter<File>,
}

impl RowLog {
    /// A new file with the header line `header` (column names, comma-separated).
    pub fn create(path: &Path, header: &str) -> std::io::Result<Self> {
        let mut out = BufWriter::new(File::create(path)?);
        writeln!(out, "{header}")?;
        Ok(Self { out })
    }

    /// Appends one row (without its newline); it reaches the buffer in one piece.
    pub fn row(&mut self, line: &str) -> std::io::Result<()> {
        let mut whole = String::with_capacity(line.len() + 1);
        whole.push_str(line);
        whole.push('\n');
        self.out.write_all(whole.as_bytes())
    }

    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// Flushes and returns the file's length: the point a restart cuts back to.
    pub fn flushed_len(&mut self) -> std::io::Result<u64> {
        self.out.flush()?;
        self.out.get_mut().stream_position()
    }

    /// Re-opens the file of an interrupted run, cut back to `len` bytes, for appending.
    pub fn resume(path: &Path, len: u64) -> std::io::Result<Self> {
        let mut file = std::fs::OpenOptions::new().write(true).open(path)?;
        if file.metadata()?.len() < len {
            return Err(std::io::Error::new(
                std::io::ErrorKind::UnexpectedEof,
                format!(
                    "{} is shorter than the checkpoint recorded ({len} bytes)",
                    path.display()
                ),
            ));
        }
        file.set_len(len)?;
        file.seek(std::io::SeekFrom::End(0))?;
        Ok(Self {
            out: BufWriter::new(file),
        })
    }
}
