//! `timings.csv`: where a run's wall-clock time goes, phase by phase, so that a slow batch job
//! can be diagnosed from its output folder.
//!
//! One row per `output.timings_every` steps (summed over them), columns
//!
//! `step,steps,time,updates,wall,tree,density,force,gravity,io,kick_drift`
//!
//! with `step` the last step of the row, `steps` how many it sums, `updates` the particle-updates
//! they did, and wall-clock seconds: `wall` in total, then the tree (building and re-stocking),
//! the density loop (the h-rho solve), the hydro force loop, the modules' forces (self-gravity),
//! output (snapshots, `conserved.csv`, checkpoints), and `kick_drift`: the rest of the step —
//! kicks, drifts, timestep selection and the driver's bookkeeping. The row of step 0 is the set-up:
//! the first force evaluation, the relaxation phase and the first snapshot. A checkpoint ends
//! the row it falls in, so that a restart loses no step from the file.

use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;
use std::time::Instant;

/// A measured part of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Tree,
    Density,
    Force,
    Gravity,
    Io,
}

const PHASES: usize = 5;

/// Wall-clock seconds spent in each phase since the simulation's timings log was made, whether
/// or not `timings.csv` is written: what `mithril bench` differences around the steps it times.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseSeconds {
    pub tree: f64,
    pub density: f64,
    pub force: f64,
    pub gravity: f64,
    pub io: f64,
}

const HEADER: &str = "step,steps,time,updates,wall,tree,density,force,gravity,io,kick_drift";

/// The timings log of a run, or nothing (`output.timings_every = 0`, and runs that are not
/// driven by `Simulation::run`, which never call `row`).
pub struct TimingsLog {
    out: Option<BufWriter<File>>,
    every: u64,
    steps: u64,
    updates: u64,
    spent: [f64; PHASES],
    /// Per phase since the log was made, never reset (`PhaseSeconds`).
    total: [f64; PHASES],
    row_start: Instant,
}

impl TimingsLog {
    /// A log that records nothing.
    pub fn disabled() -> Self {
        Self {
            out: None,
            every: 0,
            steps: 0,
            updates: 0,
            spent: [0.0; PHASES],
            total: [0.0; PHASES],
            row_start: Instant::now(),
        }
    }

    /// A new `timings.csv` at `path` with a row every `every` steps (none if 0).
    pub fn create(path: &Path, every: u64) -> std::io::Result<Self> {
        let mut log = Self::disabled();
        if every > 0 {
            let mut out = BufWriter::new(File::create(path)?);
            writeln!(out, "{HEADER}")?;
            log.out = Some(out);
            log.every = every;
        }
        Ok(log)
    }

    /// The log of an interrupted run, cut back to `len` bytes (its rows up to the checkpoint)
    /// and appended to; a missing or shorter file is started anew.
    pub fn resume(path: &Path, len: u64, every: u64) -> std::io::Result<Self> {
        if every == 0 {
            return Ok(Self::disabled());
        }
        let file = std::fs::OpenOptions::new().write(true).open(path);
        let mut file = match file {
            Ok(f) if f.metadata()?.len() >= len && len > 0 => f,
            _ => return Self::create(path, every),
        };
        file.set_len(len)?;
        file.seek(std::io::SeekFrom::End(0))?;
        let mut log = Self::disabled();
        log.out = Some(BufWriter::new(file));
        log.every = every;
        Ok(log)
    }

    /// Adds the time since `since` to `phase`.
    #[inline]
    pub fn add(&mut self, phase: Phase, since: Instant) {
        let t = since.elapsed().as_secs_f64();
        self.spent[phase as usize] += t;
        self.total[phase as usize] += t;
    }

    /// The seconds spent per phase since the log was made.
    pub fn totals(&self) -> PhaseSeconds {
        let t = self.total;
        PhaseSeconds {
            tree: t[Phase::Tree as usize],
            density: t[Phase::Density as usize],
            force: t[Phase::Force as usize],
            gravity: t[Phase::Gravity as usize],
            io: t[Phase::Io as usize],
        }
    }

    /// Records that a step ended at `time` with `step` steps taken and `updates`
    /// particle-updates in it; writes the row when `output.timings_every` steps have gathered.
    pub fn step_done(&mut self, step: u64, time: f64, updates: u64) -> std::io::Result<()> {
        if self.out.is_none() {
            return Ok(());
        }
        self.steps += 1;
        self.updates += updates;
        if self.steps >= self.every {
            self.write_row(step, time)?;
        }
        Ok(())
    }

    /// Writes what has gathered since the last row as a row for `step` (the set-up row of step
    /// 0, the last row of a run, the part-row before a checkpoint), if anything has.
    pub fn write_row(&mut self, step: u64, time: f64) -> std::io::Result<()> {
        let Some(out) = &mut self.out else {
            return Ok(());
        };
        if self.steps == 0 && self.spent.iter().all(|&t| t == 0.0) {
            return Ok(());
        }
        let wall = self.row_start.elapsed().as_secs_f64();
        let s = self.spent;
        let rest = (wall - s.iter().sum::<f64>()).max(0.0);
        // One write per row, so a kill between flushes leaves no torn line.
        let line = format!(
            "{step},{},{time:.16e},{},{wall:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{rest:.6e}\n",
            self.steps, self.updates, s[0], s[1], s[2], s[3], s[4]
        );
        out.write_all(line.as_bytes())?;
        self.steps = 0;
        self.updates = 0;
        self.spent = [0.0; PHASES];
        self.row_start = Instant::now();
        Ok(())
    }

    /// Flushes and returns the file's length (0 without a file): what a restart cuts back to.
    pub fn flushed_len(&mut self) -> std::io::Result<u64> {
        match &mut self.out {
            Some(out) => {
                out.flush()?;
                out.get_mut().stream_position()
            }
            None => Ok(0),
        }
    }

    pub fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.out {
            Some(out) => out.flush(),
            None => Ok(()),
        }
    }
}
