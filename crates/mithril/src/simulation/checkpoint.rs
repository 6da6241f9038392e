//! Checkpoints of a run and the exact restart from them.
//!
//! A checkpoint holds every checkpointed registry field of the particles, the integrator's and
//! the block timesteps' per-particle state, the tree as it stands (its structure and boxes, so
//! that the next neighbour sums run in the same order), time, step, the output bookkeeping,
//! the length of `conserved.csv` at that moment and the resolved parameters. Restarting from
//! it continues the run bit for bit: the restarted run writes the same snapshots and the same
//! `conserved.csv` as a run that was never interrupted. Nothing else in the driver carries
//! state from one step to the next (the schemes are immutable; density and force accumulators
//! and the gravity moments are rebuilt at every evaluation; no random numbers are drawn after
//! the initial conditions).
//!
//! Files are `OUTPUT_DIR/checkpoint_NNNN.ckpt`, written atomically; the two newest are kept.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::{Monitor, Simulation, io_err, prepare_output};
use crate::config::Validated;
use crate::error::{Error, Result};
use crate::hydro::Hydrodynamics;
use crate::io::checkpoint::{Checkpoint, CheckpointWriter};
use crate::io::conserved::{Conserved, ConservedLog};
use crate::io::snapshot::snapshot_path;
use crate::io::timings::{Phase, TimingsLog};
use crate::math::Vector;
use crate::parameters::Parameters;
use crate::particles::FieldSet;
use crate::tree::{Node, Tree};

/// When checkpoints are due, and what the run started from.
#[derive(Debug, Clone)]
pub struct Bookkeeping {
    /// Checkpoints written so far by this run (and the runs it continues): the next file's
    /// number.
    pub written: u64,
    /// Index k of the next `output.checkpoint_dt` checkpoint, due at k * checkpoint_dt.
    next_by_time: u64,
    /// Wall-clock time of the last checkpoint (or of the start).
    last_wall: Instant,
    /// The conserved quantities at t = 0 (`None` until the run has logged them).
    pub initial: Option<Conserved>,
}

impl Default for Bookkeeping {
    fn default() -> Self {
        Self {
            written: 0,
            next_by_time: 1,
            last_wall: Instant::now(),
            initial: None,
        }
    }
}

/// The path of checkpoint number `k`.
pub fn checkpoint_path(dir: &Path, k: u64) -> PathBuf {
    dir.join(format!("checkpoint_{k:04}.ckpt"))
}

/// The checkpoints in `dir`, newest (highest number) first.
fn checkpoints_in(dir: &Path) -> Result<Vec<(u64, PathBuf)>> {
    let entries = std::fs::read_dir(dir).map_err(io_err(format!(
        "cannot read the output folder {}",
        dir.display()
    )))?;
    let mut found: Vec<(u64, PathBuf)> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let k = name
                .strip_prefix("checkpoint_")?
                .strip_suffix(".ckpt")?
                .parse()
                .ok()?;
            Some((k, e.path()))
        })
        .collect();
    found.sort_by_key(|f| std::cmp::Reverse(f.0));
    Ok(found)
}

/// The newest checkpoint in `dir` that reads back whole; a damaged or truncated one is
/// reported through `monitor` and the one before it is tried.
pub fn latest(dir: &Path, monitor: &mut dyn Monitor) -> Result<Checkpoint> {
    let found = checkpoints_in(dir)?;
    if found.is_empty() {
        return Err(Error::Restart(format!(
            "no checkpoint_NNNN.ckpt in {}",
            dir.display()
        )));
    }
    let mut problems = Vec::new();
    for (_, path) in &found {
        match Checkpoint::open(path) {
            Ok(c) => {
                if !problems.is_empty() {
                    monitor.log(&format!(
                        "skipped unusable checkpoints ({}); restarting from {}",
                        problems.join("; "),
                        path.display()
                    ));
                }
                return Ok(c);
            }
            Err(e) => problems.push(e.to_string()),
        }
    }
    Err(Error::Restart(format!(
        "no usable checkpoint in {}: {}",
        dir.display(),
        problems.join("; ")
    )))
}

/// The parameters stored in `ckpt`, with `overrides` applied and the output folder set to
/// `dir` (where the checkpoint is, wherever the run first wrote).
pub fn parameters(
    ckpt: &Checkpoint,
    dir: &Path,
    overrides: &[String],
) -> Result<Validated<Parameters>> {
    let text = ckpt.string("parameters")?;
    let mut all = vec![format!(
        "output.dir={}",
        toml::Value::String(dir.display().to_string())
    )];
    all.extend_from_slice(overrides);
    let origin = format!("{} (stored parameters)", ckpt.path().display());
    Ok(Parameters::from_toml_str(&text, &origin, &all)?)
}

const NO_STEP: u64 = u64::MAX;

impl<const D: usize, S: Hydrodynamics<D>> Simulation<D, S> {
    /// Writes a checkpoint if one is due after the step just taken: on request (the monitor's
    /// `stop_requested`, then the run stops and the checkpoint is returned), every
    /// `output.checkpoint_interval` minutes of wall-clock time, and each time the simulated
    /// time passes a multiple of `output.checkpoint_dt`.
    pub(super) fn checkpoint_if_due(
        &mut self,
        monitor: &mut dyn Monitor,
    ) -> Result<Option<PathBuf>> {
        let out = &self.params.output;
        let stop = monitor.stop_requested();
        let by_clock = out.checkpoint_interval > 0.0
            && self.checkpoints.last_wall.elapsed().as_secs_f64() >= 60.0 * out.checkpoint_interval;
        let by_time = out.checkpoint_dt.is_some_and(|dt| {
            self.time >= self.checkpoints.next_by_time as f64 * dt * (1.0 - 1e-12)
        });
        if !(stop || by_clock || by_time) {
            return Ok(None);
        }
        if let Some(dt) = out.checkpoint_dt {
            while self.checkpoints.next_by_time as f64 * dt <= self.time * (1.0 + 1e-12) {
                self.checkpoints.next_by_time += 1;
            }
        }
        let path = self.write_checkpoint()?;
        if stop {
            monitor.log(&format!(
                "stopped at step {}, t = {:.6e}: checkpoint {}",
                self.step,
                self.time,
                path.display()
            ));
            return Ok(Some(path));
        }
        Ok(None)
    }

    /// Writes `checkpoint_NNNN.ckpt` into the output folder (and flushes `conserved.csv`
    /// first), keeping the two newest checkpoints.
    pub fn write_checkpoint(&mut self) -> Result<PathBuf> {
        let clock = Instant::now();
        let log_len = self
            .log
            .flushed_len()
            .map_err(io_err("cannot write conserved.csv".into()))?;
        // The steps since the last row go into a row of their own, before the cut a restart
        // makes.
        let timings_len = self
            .timings
            .write_row(self.step, self.time)
            .and_then(|()| self.timings.flushed_len())
            .map_err(io_err("cannot write timings.csv".into()))?;
        let k = self.checkpoints.written;
        let path = checkpoint_path(&self.out_dir, k);
        let mut w = CheckpointWriter::create(&path)?;
        w.string("parameters", &self.params.to_toml_string())?;
        w.u64("dimension", D as u64)?;
        w.u64("particles", self.parts.len() as u64)?;
        w.f64("time", self.time)?;
        w.f64("start_time", self.start_time)?;
        w.u64("step", self.step)?;
        w.u64("updates", self.updates)?;
        w.u64("relaxed", u64::from(self.relaxed))?;
        w.u64("snapshots", self.snapshots.len() as u64)?;
        w.u64("next_snapshot", self.next_snapshot)?;
        w.u64(
            "last_snapshot_step",
            self.last_snapshot_step.unwrap_or(NO_STEP),
        )?;
        w.u64("conserved_len", log_len)?;
        w.u64("timings_len", timings_len)?;
        w.u64("checkpoints_written", k + 1)?;
        w.u64("next_checkpoint_by_time", self.checkpoints.next_by_time)?;
        if let Some(c) = &self.checkpoints.initial {
            w.f64s("initial", &conserved_to_array(c))?;
        }
        w.field_set("gas", &self.parts)?;
        if self.half.len() == self.parts.len() {
            w.field_set("half", &self.half)?;
        }
        if FieldSet::<D>::len(&self.block.slots) == self.parts.len() {
            w.field_set::<D>("block", &self.block.slots)?;
            let (ints, reals) = self.block.cycle_state();
            w.u64s("block_cycle_ints", &ints)?;
            w.f64s("block_cycle_reals", &reals)?;
        }
        write_tree(&mut w, &self.tree)?;
        for m in &self.modules {
            m.checkpoint(&mut w)?;
        }
        let mut lengths = Vec::new();
        self.flush_module_logs(Some(&mut lengths))?;
        for (key, len) in &lengths {
            w.u64(key, *len)?;
        }
        let path = w.finish()?;
        self.checkpoints.written = k + 1;
        self.checkpoints.last_wall = Instant::now();
        if k >= 2 {
            // Best effort: an old checkpoint left behind costs disk, not correctness.
            let _ = std::fs::remove_file(checkpoint_path(&self.out_dir, k - 2));
        }
        self.timings.add(Phase::Io, clock);
        Ok(path)
    }

    /// The run that wrote `ckpt`, as it stood then, with `params` (the stored ones, possibly
    /// overridden) and `scheme` built from them. No forces are evaluated: the stored ones are
    /// those the uninterrupted run would use.
    pub fn resume(params: Validated<Parameters>, scheme: S, ckpt: &Checkpoint) -> Result<Self> {
        let dim = ckpt.u64("dimension")?;
        if dim != D as u64 {
            return Err(Error::Restart(format!(
                "{}: the checkpoint is {dim}-dimensional, the parameters {D}-dimensional",
                ckpt.path().display()
            )));
        }
        let n = ckpt.u64("particles")? as usize;
        let mut parts = crate::particles::Particles::<D>::default();
        scheme.add_fields(&mut parts);
        ckpt.field_set_allowing("gas", n, &mut parts, NEWER_FIELDS)?;
        let boundary = params.boundary.build::<D>();
        let out_dir = prepare_output(&params, false)?;
        let log_path = out_dir.join("conserved.csv");
        let log = ConservedLog::resume(&log_path, ckpt.u64("conserved_len")?)
            .map_err(io_err(format!("cannot continue {}", log_path.display())))?;
        let timings_path = out_dir.join("timings.csv");
        let timings_len = if ckpt.has("timings_len") {
            ckpt.u64("timings_len")?
        } else {
            0
        };
        let timings =
            TimingsLog::resume(&timings_path, timings_len, params.output.timings_every).map_err(
                io_err(format!("cannot continue {}", timings_path.display())),
            )?;
        let mut sim = Self::assemble(params, scheme, parts, boundary, out_dir, log)?;
        for m in &mut sim.modules {
            m.restore(ckpt)?;
        }
        sim.open_module_logs(Some(ckpt))?;
        sim.timings = timings;
        sim.time = ckpt.f64("time")?;
        sim.start_time = if ckpt.has("start_time") {
            ckpt.f64("start_time")?
        } else {
            0.0
        };
        sim.step = ckpt.u64("step")?;
        sim.updates = ckpt.u64("updates")?;
        sim.relaxed = ckpt.u64("relaxed")? != 0;
        sim.snapshots = (0..ckpt.u64("snapshots")? as usize)
            .map(|k| snapshot_path(&sim.out_dir, k))
            .collect();
        sim.next_snapshot = ckpt.u64("next_snapshot")?;
        sim.last_snapshot_step = Some(ckpt.u64("last_snapshot_step")?).filter(|&s| s != NO_STEP);
        sim.checkpoints.written = ckpt.u64("checkpoints_written")?;
        sim.checkpoints.next_by_time = ckpt.u64("next_checkpoint_by_time")?;
        if ckpt.has("initial") {
            sim.checkpoints.initial = Some(conserved_from_array(&ckpt.f64s("initial")?));
        }
        if ckpt.has("half.u_half") {
            ckpt.field_set_allowing("half", n, &mut sim.half, NEWER_FIELDS)?;
        }
        if ckpt.has("block.level") {
            ckpt.field_set::<D>("block", n, &mut sim.block.slots)?;
            let ints = ckpt.u64s("block_cycle_ints")?;
            let reals = ckpt.f64s("block_cycle_reals")?;
            let (Ok(ints), Ok(reals)) = (ints.try_into(), reals.try_into()) else {
                return Err(Error::Restart(format!(
                    "{}: the block-timestep cycle state has the wrong length",
                    ckpt.path().display()
                )));
            };
            sim.block.set_cycle_state(ints, reals);
        }
        sim.tree = read_tree(ckpt)?;
        Ok(sim)
    }
}

/// Fields added after checkpoints were first written, which an older checkpoint lacks and
/// which then start from their defaults: the meshless schemes' block-timestep clock and
/// impulses (older runs could not put those schemes on block timesteps, and a zero clock makes
/// the driver set it afresh) and the half-step mass (older runs kept it within one global
/// step only).
const NEWER_FIELDS: &[&str] = &[
    "mass_half",
    "since",
    "active",
    "pending_mass",
    "pending_momentum",
    "pending_energy",
    "pending_lever",
];

pub(super) fn conserved_to_array(c: &Conserved) -> [f64; 10] {
    let [px, py, pz] = c.momentum;
    let [lx, ly, lz] = c.angular_momentum;
    [
        c.kinetic,
        c.thermal,
        c.potential,
        c.mass,
        px,
        py,
        pz,
        lx,
        ly,
        lz,
    ]
}

pub(super) fn conserved_from_array(a: &[f64]) -> Conserved {
    let at = |k: usize| a.get(k).copied().unwrap_or(f64::NAN);
    Conserved {
        kinetic: at(0),
        thermal: at(1),
        potential: at(2),
        mass: at(3),
        momentum: [at(4), at(5), at(6)],
        angular_momentum: [at(7), at(8), at(9)],
    }
}

/// The tree's nodes and leaf list, exactly.
fn write_tree<const D: usize>(w: &mut CheckpointWriter, tree: &Tree<D>) -> Result<()> {
    let nodes = &tree.nodes;
    let boxes: Vec<f64> = nodes
        .iter()
        .flat_map(|n| n.lo.0.into_iter().chain(n.hi.0).chain([n.r_max]))
        .collect();
    let links: Vec<u64> = nodes
        .iter()
        .flat_map(|n| [n.first_child, n.next, n.start, n.count].map(u64::from))
        .collect();
    w.f64s("tree.boxes", &boxes)?;
    w.u64s("tree.links", &links)?;
    let leaves: Vec<u64> = tree.leaves.iter().map(|&l| u64::from(l)).collect();
    w.u64s("tree.leaves", &leaves)?;
    Ok(())
}

fn read_tree<const D: usize>(ckpt: &Checkpoint) -> Result<Tree<D>> {
    let boxes = ckpt.f64s("tree.boxes")?;
    let links = ckpt.u64s("tree.links")?;
    let leaves = ckpt.u64s("tree.leaves")?;
    let per_box = 2 * D + 1;
    let bad = || Error::Restart(format!("{}: malformed tree", ckpt.path().display()));
    if boxes.len() % per_box != 0 || links.len() != 4 * (boxes.len() / per_box) {
        return Err(bad());
    }
    let narrow = |x: u64| u32::try_from(x).map_err(|_| bad());
    let mut nodes = Vec::with_capacity(links.len() / 4);
    for (b, l) in boxes.chunks_exact(per_box).zip(links.chunks_exact(4)) {
        nodes.push(Node {
            lo: Vector::from_slice(&b[..D]),
            hi: Vector::from_slice(&b[D..2 * D]),
            r_max: b[2 * D],
            first_child: narrow(l[0])?,
            next: narrow(l[1])?,
            start: narrow(l[2])?,
            count: narrow(l[3])?,
        });
    }
    let leaves = leaves.into_iter().map(narrow).collect::<Result<_>>()?;
    Ok(Tree { nodes, leaves })
}
