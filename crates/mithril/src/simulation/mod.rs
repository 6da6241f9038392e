//! The driver: owns the particles and the step loop.

mod block_step;
pub mod checkpoint;
pub mod grid_run;
mod integrators;
pub mod params;

pub use params::{RelaxationParams, SimulationParams};

/// What a relaxation phase did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RelaxSummary {
    pub steps: u64,
    /// Mass-weighted rms speed just before the velocities were zeroed.
    pub final_rms_speed: f64,
}

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::boundary::Boundary;
use crate::config::Validated;
use crate::error::{Error, Result};
use crate::gravity::module::SelfGravity;
use crate::gravity::solver::{KernelLaw, PlummerLaw};
use crate::hydro::collisionless::Collisionless;
use crate::hydro::gradh_sph::GradhSph;
use crate::hydro::meshless::{Meshless, Method};
use crate::hydro::pressure_entropy_sph::PressureEntropySph;
use crate::hydro::{DensitySums, Hydrodynamics, SchemeKind};
use crate::io::conserved::{Conserved, ConservedLog};
use crate::io::snapshot::{SnapshotMeta, snapshot_path, write_snapshot_with_groups};
use crate::io::timings::{Phase, TimingsLog};
use crate::math::Vector;
use crate::module::{ForceContext, PhysicsModule};
use crate::neighbours::{DensitySettings, PairSums, density_loop, force_loop, gradient_loop};
use crate::parallel::CHEAP_ITEMS;
use crate::parameters::Parameters;
use crate::particles::{FieldSet, Particles};
use crate::time::IntegratorKind;
use crate::tree::{self, Tree};
use crate::viscosity::Viscosity;
use crate::viscosity::conductivity::Conductivity;
use rayon::prelude::*;

/// What the driver reports while it runs; the command line shows it as a progress bar.
pub trait Monitor {
    /// A line for the run log.
    fn log(&mut self, message: &str);
    /// Called after every step.
    fn step(&mut self, report: &StepReport);
    /// Asked after every step: true makes the run write a checkpoint and stop (the command
    /// line answers true after SIGINT or SIGTERM).
    fn stop_requested(&mut self) -> bool {
        false
    }
    /// Called once when the run ends.
    fn finish(&mut self) {}
}

/// Where a run stands after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    pub time: f64,
    pub t_end: f64,
    pub step: u64,
    pub dt: f64,
    /// Particle-updates done since the run (or the restart) began, this process.
    pub updates: u64,
}

/// A monitor that stays silent (tests, `--quiet`).
pub struct Silent;

impl Monitor for Silent {
    fn log(&mut self, _: &str) {}
    fn step(&mut self, _: &StepReport) {}
}

/// The particle that sets the global timestep and the criterion that does (`timestep_limit`).
#[derive(Debug, Clone, PartialEq)]
pub struct TimestepLimit {
    pub slot: usize,
    pub id: u64,
    pub dt: f64,
    pub criterion: String,
}

/// What a finished run leaves behind.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub steps: u64,
    pub time: f64,
    pub snapshots: Vec<PathBuf>,
    pub initial: Conserved,
    pub last: Conserved,
    /// Set when the run stopped on request before t_end: the checkpoint it wrote.
    pub stopped_at: Option<PathBuf>,
}

/// The state of a run in `D` dimensions with hydro scheme `S`.
pub struct Simulation<const D: usize, S: Hydrodynamics<D>> {
    pub params: Validated<Parameters>,
    pub parts: Particles<D>,
    pub boundary: Boundary<D>,
    pub scheme: S,
    pub tree: Tree<D>,
    pub time: f64,
    /// Where the run began: `simulation.t_begin`, the IC file's time, or 0. Snapshots fall at
    /// start_time + k `output.snapshot_dt`.
    pub start_time: f64,
    pub step: u64,
    /// Particle-updates done (one = one particle's density and force evaluation).
    pub updates: u64,
    out_dir: PathBuf,
    snapshots: Vec<PathBuf>,
    /// Index k of the next regular snapshot, due at k * output.snapshot_dt (a product, not a
    /// running sum, so that 8 * 0.1 lands on 0.8).
    next_snapshot: u64,
    /// Step at which the last snapshot was written (the final one is not written twice).
    last_snapshot_step: Option<u64>,
    log: ConservedLog,
    /// The modules' own CSV files (`PhysicsModule::log_columns`), one entry per module.
    module_logs: Vec<Option<crate::io::rows::RowLog>>,
    /// `timings.csv`: wall time per phase.
    timings: TimingsLog,
    density_sums: Vec<DensitySums<D>>,
    /// The scheme's per-particle density weights (`Hydrodynamics::density_weight`), reused.
    density_weights: Vec<f64>,
    force_acc: PairSums<S::ForceAcc>,
    /// The force loop's neighbour lists under block timesteps with the limiter, which the
    /// limiter reads at the start of the next sub-step instead of a neighbour search of its
    /// own; stamped with `layout`.
    pub(crate) force_neighbours: crate::neighbours::NeighbourLists,
    /// Tree builds so far (each re-orders the slots), for `force_neighbours`' stamp.
    tree_builds: u64,
    /// The gradient pass's per-particle sums (schemes with `GRADIENT_PASS`).
    gradient_acc: PairSums<S::GradientAcc>,
    /// Half-step velocity, energy and mass of the leapfrogs (v_n, u_n for DKD), per slot.
    pub(crate) half: crate::time::HalfStep<D>,
    /// a_n and du/dt_n saved by the RK2 and predictor-corrector predictors.
    pub(crate) acc_start: Vec<Vector<D>>,
    pub(crate) du_start: Vec<f64>,
    /// Block-timestep state (`time.block_levels` > 1).
    pub block: crate::time::block::BlockState,
    /// The optional physics in use (self-gravity), called at their hooks each step.
    pub modules: Vec<Box<dyn PhysicsModule<D>>>,
    /// Whether the `[relaxation]` phase has run (it runs once).
    relaxed: bool,
    /// During the relaxation phase: the modules' own particles (stars) stay where they are.
    relaxing: bool,
    /// When the next checkpoint is due, and what a restart resumed from.
    checkpoints: checkpoint::Bookkeeping,
}

/// How a run begins: from its initial conditions, or from a checkpoint of an earlier run.
pub enum Start {
    Fresh,
    Resume(Box<crate::io::checkpoint::Checkpoint>),
}

/// Runs the simulation a parameter set describes: the dimension, kernel and scheme are chosen
/// here, once, and the rest of the run is monomorphised for them.
pub fn run(params: Validated<Parameters>, monitor: &mut dyn Monitor) -> Result<RunSummary> {
    run_from(params, Start::Fresh, monitor)
}

/// Continues the interrupted run in `dir` from its newest valid checkpoint (see
/// `checkpoint::latest`), with its stored parameters and the `overrides` (`--set`; e.g. a later
/// `simulation.t_end`).
pub fn restart(dir: &Path, overrides: &[String], monitor: &mut dyn Monitor) -> Result<RunSummary> {
    let ckpt = checkpoint::latest(dir, monitor)?;
    let params = checkpoint::parameters(&ckpt, dir, overrides)?;
    monitor.log(&format!(
        "resuming from {} at t = {:.16e}, step {}",
        ckpt.path().display(),
        ckpt.f64("time")?,
        ckpt.u64("step")?
    ));
    run_from(params, Start::Resume(Box::new(ckpt)), monitor)
}

fn run_from(
    params: Validated<Parameters>,
    start: Start,
    monitor: &mut dyn Monitor,
) -> Result<RunSummary> {
    if params.grid.enabled() {
        return match params.simulation.dimensions {
            1 => grid_run::run_grid::<1>(params, start, monitor),
            2 => grid_run::run_grid::<2>(params, start, monitor),
            _ => grid_run::run_grid::<3>(params, start, monitor),
        };
    }
    match params.simulation.dimensions {
        1 => build::<1>(params, start)?.run(monitor),
        2 => build::<2>(params, start)?.run(monitor),
        3 => build::<3>(params, start)?.run(monitor),
        d => Err(Error::Param(crate::config::ParamError {
            location: "parameters".into(),
            key: "simulation.dimensions".into(),
            message: format!("must be 1, 2 or 3, got {d}"),
        })),
    }
}

/// A simulation in `D` dimensions of whichever scheme and kernel its parameters name, behind
/// one vtable: `build` makes that choice once, and every call runs the code monomorphised for
/// that scheme and kernel (the CLI, `validate` and the tests all come through here).
pub trait DynSimulation<const D: usize>: Send {
    fn parts(&self) -> &Particles<D>;
    fn time(&self) -> f64;
    /// Steps taken so far.
    fn step_count(&self) -> u64;
    /// The resolved parameters the run uses.
    fn params(&self) -> &Parameters;
    /// The output folder (`output.dir`).
    fn out_dir(&self) -> &Path;
    /// Moves the end of the run to `t_end`, which must lie after the current time (the Python
    /// module's `Simulation.run(t_end)` continues a run this way).
    fn set_t_end(&mut self, t_end: f64) -> Result<()>;
    /// Writes the current state to `path` as a snapshot (atomically).
    fn write_snapshot_to(&self, path: &Path) -> Result<()>;
    fn run(&mut self, monitor: &mut dyn Monitor) -> Result<RunSummary>;
    fn timestep(&self) -> f64;
    fn advance(&mut self, dt: f64) -> Result<()>;
    fn relax(&mut self) -> Result<RelaxSummary>;
    fn conserved(&self) -> Conserved;
    /// The N-body stars of `[stars]`, if the run has them.
    fn stars(&self) -> Option<&crate::nbody::Stars<D>>;
}

impl<const D: usize, S: Hydrodynamics<D>> DynSimulation<D> for Simulation<D, S> {
    fn parts(&self) -> &Particles<D> {
        &self.parts
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn step_count(&self) -> u64 {
        self.step
    }
    fn params(&self) -> &Parameters {
        &self.params
    }
    fn out_dir(&self) -> &Path {
        &self.out_dir
    }
    fn set_t_end(&mut self, t_end: f64) -> Result<()> {
        if !(t_end > self.time) {
            return Err(Error::Param(crate::config::ParamError {
                location: "parameters".into(),
                key: "simulation.t_end".into(),
                message: format!(
                    "must lie after the current time {:.16e}, got {t_end}",
                    self.time
                ),
            }));
        }
        let mut p = self.params.clone().into_inner();
        p.simulation.t_end = t_end;
        self.params = p.validated().map_err(|inv| {
            Error::Param(crate::config::ParamError {
                location: "parameters".into(),
                key: inv.key.to_string(),
                message: inv.message,
            })
        })?;
        Ok(())
    }
    fn write_snapshot_to(&self, path: &Path) -> Result<()> {
        Simulation::write_snapshot_to(self, path)
    }
    fn run(&mut self, monitor: &mut dyn Monitor) -> Result<RunSummary> {
        Simulation::run(self, monitor)
    }
    fn timestep(&self) -> f64 {
        Simulation::timestep(self)
    }
    fn advance(&mut self, dt: f64) -> Result<()> {
        Simulation::advance(self, dt)
    }
    fn relax(&mut self) -> Result<RelaxSummary> {
        Simulation::relax(self)
    }
    fn conserved(&self) -> Conserved {
        Simulation::conserved(self)
    }
    fn stars(&self) -> Option<&crate::nbody::Stars<D>> {
        self.modules.iter().find_map(|m| {
            m.as_any()
                .downcast_ref::<crate::nbody::module::StarsModule<D>>()
                .map(|s| &s.stars)
        })
    }
}

/// A fresh simulation in whichever dimension its parameters name: for callers that learn D
/// only at run time (the Python module). Building it here keeps the monomorphised engine in
/// this crate; the caller only calls through `DynSimulation`.
pub enum AnySimulation {
    D1(Box<dyn DynSimulation<1>>),
    D2(Box<dyn DynSimulation<2>>),
    D3(Box<dyn DynSimulation<3>>),
}

impl AnySimulation {
    /// Makes the initial conditions, prepares the output folder and evaluates the first
    /// forces (`build`). Grid runs (`[grid]`) are not particle simulations and are refused.
    pub fn build(params: Validated<Parameters>) -> Result<Self> {
        if params.grid.enabled() {
            return Err(Error::Param(crate::config::ParamError {
                location: "parameters".into(),
                key: "grid".into(),
                message: "a grid run has no particles to step; run it with `mithril run`".into(),
            }));
        }
        Ok(match params.simulation.dimensions {
            1 => Self::D1(build::<1>(params, Start::Fresh)?),
            2 => Self::D2(build::<2>(params, Start::Fresh)?),
            _ => Self::D3(build::<3>(params, Start::Fresh)?),
        })
    }

    pub fn dimensions(&self) -> usize {
        match self {
            Self::D1(_) => 1,
            Self::D2(_) => 2,
            Self::D3(_) => 3,
        }
    }
}

/// The simulation `params` describe in `D` dimensions (which must be
/// `simulation.dimensions`): the one place where the kernel and the scheme are chosen.
pub fn build<const D: usize>(
    params: Validated<Parameters>,
    start: Start,
) -> Result<Box<dyn DynSimulation<D>>> {
    if params.simulation.dimensions != D {
        return Err(Error::Param(crate::config::ParamError {
            location: "parameters".into(),
            key: "simulation.dimensions".into(),
            message: format!(
                "is {}, but a {D}-dimensional simulation was asked for",
                params.simulation.dimensions
            ),
        }));
    }
    Ok(match params.hydro.scheme {
        SchemeKind::GradhSph => Box::new(start_with::<D, GradhSph>(params, start)?),
        SchemeKind::PressureEntropySph => {
            Box::new(start_with::<D, PressureEntropySph>(params, start)?)
        }
        SchemeKind::Mfm | SchemeKind::Mfv => Box::new(start_with::<D, Meshless>(params, start)?),
        SchemeKind::None => Box::new(start_with::<D, Collisionless>(params, start)?),
    })
}

fn start_with<const D: usize, S: Hydrodynamics<D> + FromParameters>(
    params: Validated<Parameters>,
    start: Start,
) -> Result<Simulation<D, S>> {
    let scheme = S::from_parameters(&params);
    Simulation::start(params, scheme, start)
}

/// The grad-h SPH scheme configured by a parameter set.
pub fn gradh_scheme(params: &Parameters) -> GradhSph {
    GradhSph::new(
        params.eos.build(),
        Viscosity::new(&params.viscosity),
        params.time.courant,
    )
    .with_kernel(params.hydro.kernel)
    .with_conductivity(Conductivity::new(&params.conductivity))
}

/// The pressure-entropy (pressure-energy) SPH scheme configured by a parameter set.
pub fn pressure_entropy_scheme(params: &Parameters) -> PressureEntropySph {
    PressureEntropySph::new(
        params.eos.gamma,
        Viscosity::new(&params.viscosity),
        params.time.courant,
    )
    .with_kernel(params.hydro.kernel)
    .with_conductivity(Conductivity::new(&params.conductivity))
    .with_h_from(params.hydro.h_from)
}

/// A scheme as a parameter set configures it: what `build` instantiates for
/// `hydro.scheme`, and what generic callers (the tests' helpers) use to build any scheme.
pub trait FromParameters: Sized {
    fn from_parameters(params: &Parameters) -> Self;
}

impl FromParameters for GradhSph {
    fn from_parameters(params: &Parameters) -> Self {
        gradh_scheme(params)
    }
}

impl FromParameters for PressureEntropySph {
    fn from_parameters(params: &Parameters) -> Self {
        pressure_entropy_scheme(params)
    }
}

impl FromParameters for Meshless {
    fn from_parameters(params: &Parameters) -> Self {
        let method = if params.hydro.scheme == SchemeKind::Mfv {
            Method::FiniteVolume
        } else {
            Method::FiniteMass
        };
        Meshless::new(
            method,
            params.eos.build(),
            params.eos.gamma,
            params.time.courant,
            params.hydro.riemann_solver,
            params.hydro.slope_limiter,
            params.hydro.slope_beta,
        )
        .with_kernel(params.hydro.kernel)
        .with_dual_energy(params.hydro.dual_energy_eta)
        .with_block_timesteps(params.time.block_levels > 1)
    }
}

impl FromParameters for Collisionless {
    fn from_parameters(params: &Parameters) -> Self {
        Collisionless {
            kernel: params.hydro.kernel,
        }
    }
}

fn io_err(context: String) -> impl FnOnce(std::io::Error) -> Error {
    move |source| Error::Io { context, source }
}

impl<const D: usize, S: Hydrodynamics<D>> Simulation<D, S> {
    /// A new run (`Start::Fresh`, as `new`) or a restarted one (`Start::Resume`, as `resume`).
    pub fn start(params: Validated<Parameters>, scheme: S, start: Start) -> Result<Self> {
        match start {
            Start::Fresh => Self::new(params, scheme),
            Start::Resume(ckpt) => Self::resume(params, scheme, &ckpt),
        }
    }

    /// Builds the initial state, prepares the output folder and evaluates the first forces.
    pub fn new(params: Validated<Parameters>, scheme: S) -> Result<Self> {
        let (parts, start) = params.initial_state::<D>()?;
        Self::from_particles_at(params, scheme, parts, start)
    }

    /// As `new`, from given particles, starting at `simulation.t_begin` (or 0).
    pub fn from_particles(
        params: Validated<Parameters>,
        scheme: S,
        parts: Particles<D>,
    ) -> Result<Self> {
        let start = params.simulation.t_begin.unwrap_or(0.0);
        Self::from_particles_at(params, scheme, parts, start)
    }

    /// As `new`, from given particles at time `start`.
    fn from_particles_at(
        params: Validated<Parameters>,
        scheme: S,
        mut parts: Particles<D>,
        start: f64,
    ) -> Result<Self> {
        let boundary = params.boundary.build::<D>();
        for i in 0..parts.len() {
            let (x, v) = (&mut parts.pos[i], &mut parts.vel[i]);
            boundary.apply(x, v);
        }
        let alpha = params.viscosity.initial_alpha();
        parts.visc.alpha.iter_mut().for_each(|a| *a = alpha);
        if !S::ACTIVE {
            // Collisionless bodies: h is the softening length (the acceleration timestep
            // criterion uses it), and there is no density.
            let eps = params.gravity.softening;
            parts.h.iter_mut().for_each(|h| *h = eps);
            parts.u.iter_mut().for_each(|u| *u = 0.0);
        }
        let out_dir = prepare_output(&params, true)?;
        let log = ConservedLog::create(&out_dir.join("conserved.csv")).map_err(io_err(format!(
            "cannot create {}",
            out_dir.join("conserved.csv").display()
        )))?;
        let timings_path = out_dir.join("timings.csv");
        let timings = TimingsLog::create(&timings_path, params.output.timings_every)
            .map_err(io_err(format!("cannot create {}", timings_path.display())))?;
        let mut sim = Self::assemble(params, scheme, parts, boundary, out_dir, log)?;
        sim.open_module_logs(None)?;
        sim.timings = timings;
        sim.time = start;
        sim.start_time = start;
        sim.rebuild_tree();
        sim.compute_forces()?;
        Ok(sim)
    }

    /// The simulation around a given state, before any force evaluation: the one place the
    /// driver's fields are set up (a new run and a restart both come through here).
    fn assemble(
        params: Validated<Parameters>,
        scheme: S,
        mut parts: Particles<D>,
        boundary: Boundary<D>,
        out_dir: PathBuf,
        log: ConservedLog,
    ) -> Result<Self> {
        scheme.add_fields(&mut parts);
        let mut modules: Vec<Box<dyn PhysicsModule<D>>> = Vec::new();
        if params.gravity.enabled {
            if S::ACTIVE {
                let gravity = params.gravity.clone();
                modules.push(crate::with_kernel!(scheme.kernel(), K => Box::new(
                    SelfGravity::<KernelLaw<K>>::gas(gravity)
                )));
            } else {
                modules.push(Box::new(SelfGravity::<PlummerLaw>::bodies(
                    params.gravity.clone(),
                )));
            }
        }
        if params.stars.enabled() || params.sinks.enabled {
            modules.push(Box::new(crate::nbody::module::StarsModule::<D>::new(
                &params.stars,
                &params.sinks,
                &params.gravity,
                crate::gravity::softening::KernelGravity::of(scheme.kernel()),
                params.simulation.t_begin.unwrap_or(0.0),
            )?));
        }
        Ok(Self {
            params,
            parts,
            boundary,
            scheme,
            tree: Tree::default(),
            time: 0.0,
            start_time: 0.0,
            step: 0,
            updates: 0,
            out_dir,
            snapshots: Vec::new(),
            next_snapshot: 0,
            last_snapshot_step: None,
            log,
            module_logs: Vec::new(),
            timings: TimingsLog::disabled(),
            density_sums: Vec::new(),
            density_weights: Vec::new(),
            force_acc: PairSums::default(),
            force_neighbours: Default::default(),
            tree_builds: 0,
            gradient_acc: PairSums::default(),
            half: Default::default(),
            acc_start: Vec::new(),
            du_start: Vec::new(),
            block: Default::default(),
            modules,
            relaxed: false,
            relaxing: false,
            checkpoints: checkpoint::Bookkeeping::default(),
        })
    }

    fn density_settings(&self) -> DensitySettings {
        DensitySettings {
            eta: self.params.hydro.eta,
            tolerance: self.params.hydro.h_tolerance,
            max_iterations: self.params.hydro.h_max_iterations,
            velocity_gradient: self.scheme.velocity_gradient(),
            h_from_weight: S::WEIGHTED_DENSITY && self.scheme.h_from_weight(),
        }
    }

    fn supports(&self) -> Vec<f64> {
        if !S::ACTIVE {
            return vec![0.0; self.parts.len()];
        }
        let factor = self.scheme.kernel().support();
        self.parts
            .h
            .par_iter()
            .with_min_len(CHEAP_ITEMS)
            .map(|h| factor * h)
            .collect()
    }

    /// What slot numbers refer to: the tree builds so far (each re-orders the slots) and the
    /// particle number (removals change it).
    pub(crate) fn layout(&self) -> (u64, usize) {
        (self.tree_builds, self.parts.len())
    }

    /// Builds the tree and re-orders the particles so its leaves are contiguous.
    pub fn rebuild_tree(&mut self) {
        let clock = Instant::now();
        let (tree, perm) = tree::build(
            self.params.tree.kind,
            &self.parts.pos,
            self.params.tree.leaf_size,
        );
        self.parts.permute(&perm);
        // Per-slot integrator state that outlives a step follows its particles.
        let n = self.parts.len();
        if self.half.len() == n {
            self.half.permute(&perm);
        }
        self.block.permute(&perm);
        self.tree = tree;
        self.tree_builds += 1;
        let support = self.supports();
        self.tree.restock(&self.parts.pos, &support);
        self.timings.add(Phase::Tree, clock);
    }

    /// Density (h-rho solve), hydro forces and self-gravity for every particle at the current
    /// state.
    pub fn compute_forces(&mut self) -> Result<()> {
        self.compute_forces_for(None)
    }

    /// As `compute_forces` for the particles marked in `active` only (all with `None`): the
    /// others keep their density, forces and potential and serve as neighbours and sources
    /// with the state the store holds (drifted and predicted by the block integrator).
    /// `updates` grows by the number of particles evaluated.
    pub fn compute_forces_for(&mut self, active: Option<&[bool]>) -> Result<()> {
        let is_active = |i: usize| active.is_none_or(|m| m[i]);
        if S::ACTIVE {
            self.compute_hydro(active)?;
        } else {
            for (i, a) in self.parts.acc.iter_mut().enumerate() {
                if is_active(i) {
                    *a = Vector::zero();
                }
            }
        }
        if !self.modules.is_empty() {
            let clock = Instant::now();
            let support = self.supports();
            self.tree.restock(&self.parts.pos, &support);
            self.timings.add(Phase::Tree, clock);
            let clock = Instant::now();
            for m in &mut self.modules {
                m.forces(ForceContext {
                    tree: &self.tree,
                    parts: &mut self.parts,
                    boundary: &self.boundary,
                    active,
                })?;
            }
            self.timings.add(Phase::Gravity, clock);
        }
        self.updates +=
            active.map_or(self.parts.len(), |m| m.iter().filter(|&&a| a).count()) as u64;
        self.check_state()
    }

    fn compute_hydro(&mut self, active: Option<&[bool]>) -> Result<()> {
        let is_active = |i: usize| active.is_none_or(|m| m[i]);
        let clock = Instant::now();
        let support = self.supports();
        self.tree.restock(&self.parts.pos, &support);
        self.timings.add(Phase::Tree, clock);
        let clock = Instant::now();
        let settings = self.density_settings();
        let mut sums = std::mem::take(&mut self.density_sums);
        let module_sum = self.modules.iter().find_map(|m| m.density_sum());
        let mut weights = std::mem::take(&mut self.density_weights);
        weights.clear();
        if S::WEIGHTED_DENSITY {
            weights
                .extend((0..self.parts.len()).map(|j| self.scheme.density_weight(&self.parts, j)));
        }
        let res = crate::with_kernel!(self.scheme.kernel(), K => density_loop::<K, D>(
            &self.tree,
            &self.parts,
            &self.boundary,
            &settings,
            module_sum,
            S::WEIGHTED_DENSITY.then_some(weights.as_slice()),
            active,
            self.step,
            self.time,
            &mut sums,
        ));
        self.density_weights = weights;
        if let Err(e) = res {
            self.density_sums = sums;
            return Err(self.with_diagnostic(e));
        }
        for (i, s) in sums.iter().enumerate() {
            if !is_active(i) {
                continue;
            }
            self.parts.h[i] = s.h;
            self.parts.rho[i] = s.rho;
            self.scheme.finish_density(&mut self.parts, i, s);
            for m in &mut self.modules {
                m.after_density(&mut self.parts, i, s.module_sum);
            }
        }
        self.density_sums = sums;
        self.timings.add(Phase::Density, clock);
        let clock = Instant::now();
        let support = self.supports();
        self.tree.restock(&self.parts.pos, &support);
        self.timings.add(Phase::Tree, clock);
        if S::GRADIENT_PASS {
            let clock = Instant::now();
            let mut grads = std::mem::take(&mut self.gradient_acc);
            gradient_loop(
                &self.scheme,
                &self.tree,
                &self.parts,
                &self.boundary,
                active,
                &mut grads,
            );
            for (i, g) in grads.iter().enumerate() {
                if is_active(i) {
                    self.scheme.finish_gradient(&mut self.parts, i, g);
                }
            }
            self.gradient_acc = grads;
            self.timings.add(Phase::Density, clock);
        }
        let clock = Instant::now();
        let mut acc = std::mem::take(&mut self.force_acc);
        // The block driver reads the force loop's pairs for the limiter and, under pair
        // exchange, to find the inactive neighbours of active particles.
        let record =
            self.params.time.block_levels > 1 && (self.params.time.limiter || S::PAIR_EXCHANGE);
        if record {
            self.force_neighbours.start(self.layout());
        } else {
            self.force_neighbours.invalidate();
        }
        force_loop(
            &self.scheme,
            &self.tree,
            &self.parts,
            &self.boundary,
            active,
            record.then_some(&mut self.force_neighbours),
            &mut acc,
        );
        for (i, a) in acc.iter().enumerate() {
            if is_active(i) {
                self.scheme.finish_force(&mut self.parts, i, a);
            }
        }
        self.force_acc = acc;
        self.timings.add(Phase::Force, clock);
        Ok(())
    }

    /// Stops the run on a non-finite or unphysical state, naming the first bad particle.
    fn check_state(&self) -> Result<()> {
        let p = &self.parts;
        for i in 0..p.len() {
            let problem = if S::ACTIVE && !(p.rho[i] > 0.0) {
                Some(format!("density is {} (must be positive)", p.rho[i]))
            } else if !p.pos[i].is_finite() || !p.vel[i].is_finite() {
                Some("position or velocity is not finite".to_string())
            } else if !p.acc[i].is_finite() || !p.du_dt[i].is_finite() {
                Some("acceleration or heating rate is not finite".to_string())
            } else if !(p.u[i] >= 0.0) {
                Some(format!(
                    "internal energy is {} (must be non-negative)",
                    p.u[i]
                ))
            } else {
                None
            };
            if let Some(message) = problem {
                let e = Error::Physics {
                    message,
                    id: p.id[i],
                    step: self.step,
                    time: self.time,
                    snapshot: String::new(),
                };
                return Err(self.with_diagnostic(e));
            }
        }
        Ok(())
    }

    /// Writes `diagnostic.hdf5` next to the snapshots and records it in a physics error.
    fn with_diagnostic(&self, e: Error) -> Error {
        match e {
            Error::Physics {
                message,
                id,
                step,
                time,
                ..
            } => {
                let path = self.out_dir.join("diagnostic.hdf5");
                let snapshot = match self.write_snapshot_to(&path) {
                    Ok(()) => format!("; state written to {}", path.display()),
                    Err(w) => format!("; the diagnostic snapshot could not be written: {w}"),
                };
                Error::Physics {
                    message,
                    id,
                    step,
                    time,
                    snapshot,
                }
            }
            other => other,
        }
    }

    /// The timestep particle `i` asks for: the minimum of the scheme's (Courant) limit, the
    /// acceleration criterion C_a sqrt(h / |a|) (the lecture's Delta t_2) and the
    /// energy-change criterion C_u u / |du/dt|, capped at `time.dt_max`.
    pub fn particle_timestep(&self, i: usize) -> f64 {
        let tp = &self.params.time;
        let p = &self.parts;
        let mut dt = self.scheme.timestep(p, i);
        let a = p.acc[i].norm();
        if a > 0.0 {
            dt = dt.min(tp.accel * (p.h[i] / a).sqrt());
        }
        let du = p.du_dt[i].abs();
        if du > 0.0 && p.u[i] > 0.0 {
            dt = dt.min(tp.energy * p.u[i] / du);
        }
        for m in &self.modules {
            dt = dt.min(m.timestep(p, i));
        }
        dt.min(tp.dt_max)
    }

    /// Which particle sets the global timestep, and by which criterion: for the error of a run
    /// whose step has collapsed or that runs out of `simulation.max_steps`.
    pub fn timestep_limit(&self) -> TimestepLimit {
        let (dt, i) = (0..self.parts.len())
            .into_par_iter()
            .with_min_len(CHEAP_ITEMS)
            .map(|i| (self.particle_timestep(i), i))
            .reduce(
                || (f64::INFINITY, usize::MAX),
                |a, b| {
                    if b.0 < a.0 || (b.0 == a.0 && b.1 < a.1) {
                        b
                    } else {
                        a
                    }
                },
            );
        if i == usize::MAX {
            return TimestepLimit {
                slot: 0,
                id: 0,
                dt,
                criterion: "time.dt_max".into(),
            };
        }
        let tp = &self.params.time;
        let p = &self.parts;
        let mut criteria = vec![(
            self.scheme.timestep(p, i),
            format!(
                "Courant (time.courant = {}: h = {:.3e}, sound speed {:.3e}, div v = {:.3e}, \
                 signal velocity {:.3e})",
                tp.courant, p.h[i], p.sound_speed[i], p.div_v[i], p.v_signal[i]
            ),
        )];
        let a = p.acc[i].norm();
        if a > 0.0 {
            criteria.push((
                tp.accel * (p.h[i] / a).sqrt(),
                format!(
                    "acceleration (time.accel = {}: |a| = {a:.3e}, h = {:.3e})",
                    tp.accel, p.h[i]
                ),
            ));
        }
        let du = p.du_dt[i].abs();
        if du > 0.0 && p.u[i] > 0.0 {
            criteria.push((
                tp.energy * p.u[i] / du,
                format!(
                    "energy (time.energy = {}: u = {:.3e}, du/dt = {:.3e})",
                    tp.energy, p.u[i], p.du_dt[i]
                ),
            ));
        }
        for m in &self.modules {
            criteria.push((m.timestep(p, i), format!("the {} module", m.name())));
        }
        criteria.push((tp.dt_max, "time.dt_max".into()));
        let criterion = criteria
            .into_iter()
            .fold((f64::INFINITY, String::new()), |best, c| {
                if c.0 < best.0 { c } else { best }
            })
            .1;
        TimestepLimit {
            slot: i,
            id: p.id[i],
            dt,
            criterion,
        }
    }

    /// A run that cannot reach t_end: the particle that sets the step, in a physics error with
    /// a diagnostic snapshot.
    fn runaway(&self, why: String) -> Error {
        let limit = self.timestep_limit();
        self.with_diagnostic(Error::Physics {
            message: format!(
                "{why}; the timestep dt = {:.3e} is set by particle id {} through the {} criterion",
                limit.dt, limit.id, limit.criterion
            ),
            id: limit.id,
            step: self.step,
            time: self.time,
            snapshot: String::new(),
        })
    }

    /// Wall-clock seconds spent so far per phase of the step (tree, density, force, gravity,
    /// output), as `timings.csv` splits them.
    pub fn phase_seconds(&self) -> crate::io::timings::PhaseSeconds {
        self.timings.totals()
    }

    /// The global timestep: the minimum over particles of `particle_timestep`.
    pub fn timestep(&self) -> f64 {
        (0..self.parts.len())
            .into_par_iter()
            .with_min_len(CHEAP_ITEMS)
            .map(|i| self.particle_timestep(i))
            .reduce(|| f64::INFINITY, f64::min)
            .min(self.params.time.dt_max)
    }

    pub(crate) fn evolves_energy(&self) -> bool {
        self.params.eos.build().evolves_energy()
    }

    /// One global step of size `dt` with the integrator of `time.integrator` (see
    /// `simulation::integrators`), then the end-of-step hooks of every particle and the
    /// after-step hooks (which may add or remove particles).
    pub fn advance(&mut self, dt: f64) -> Result<()> {
        if self.step % self.params.tree.rebuild_every == 0 {
            self.rebuild_tree();
        }
        // During relaxation the modules' own particles (stars) stay where they are.
        let moving = !self.relaxing;
        if moving {
            self.start_modules(dt)?;
        }
        match self.params.time.integrator {
            IntegratorKind::LeapfrogKdk => self.step_leapfrog_kdk(dt)?,
            IntegratorKind::LeapfrogDkd => self.step_leapfrog_dkd(dt)?,
            IntegratorKind::Rk2 => self.step_rk2(dt)?,
            IntegratorKind::PredictorCorrector => self.step_predictor_corrector(dt)?,
        }
        if moving {
            for m in &mut self.modules {
                m.finish_step(&self.parts, dt);
            }
        }
        for i in 0..self.parts.len() {
            self.end_of_step(i, dt);
        }
        if moving {
            self.after_step()?;
        }
        Ok(())
    }

    /// The modules' start-of-step hooks for a (sub-)step of length `dt` from now: the stars
    /// take their first half kick from the gas and move through dt among themselves.
    pub(crate) fn start_modules(&mut self, dt: f64) -> Result<()> {
        let (time, step) = (self.time, self.step);
        let started: Result<()> = self
            .modules
            .iter_mut()
            .try_for_each(|m| m.start_step(&self.parts, time, step, dt));
        started.map_err(|e| self.with_diagnostic(e))
    }

    /// END-OF-STEP HOOKS: called once for every particle that has just completed a step, with
    /// that particle's own step `dt` (the global dt, or its block step; the block integrator
    /// calls it for the active particles only, after their closing kick). Per-particle
    /// end-of-step physics goes here: the scheme's switches (viscosity alpha).
    #[inline]
    pub(crate) fn end_of_step(&mut self, i: usize, dt: f64) {
        self.scheme.evolve_switch(&mut self.parts, i, dt);
        for m in &mut self.modules {
            m.end_of_step(&mut self.parts, i, dt);
        }
    }

    /// AFTER-STEP HOOKS: once per (sub-)step, after every particle's end-of-step hooks. A
    /// module that added or removed particles makes the driver rebuild the tree and evaluate
    /// the forces again: the accelerations the next step's first kick uses must be those
    /// among the particles that remain, or the pairs with a removed particle would kick one
    /// side only and momentum would not be conserved.
    ///
    /// Under block timesteps only the active particles (whose next step starts now, with an
    /// opening kick from these accelerations) are evaluated again; the others' accelerations
    /// are replaced at the end of their steps.
    pub(crate) fn after_step(&mut self) -> Result<()> {
        let n_before = self.parts.len();
        let mut changed = false;
        let mut removed = Vec::new();
        for m in &mut self.modules {
            changed |= m.after_step(&mut self.parts, &mut removed)?;
        }
        self.remove_driver_slots(n_before, &removed);
        if changed {
            self.rebuild_tree();
            let updates = self.updates;
            if self.params.time.block_levels > 1 && self.block.in_cycle {
                let active = std::mem::take(&mut self.block.slots.active);
                let res = self.compute_forces_for(Some(&active));
                self.block.slots.active = active;
                res?;
            } else {
                self.compute_forces()?;
            }
            // A re-evaluation, not new work on the step's particles.
            self.updates = updates;
        }
        Ok(())
    }

    /// Removes from the driver's own per-particle state (half-step values, block-timestep
    /// slots) the slots `removed` took out of `n_before` particles, by the same sequence of
    /// swap-removals, so that slot i stays particle i's.
    fn remove_driver_slots(&mut self, n_before: usize, removed: &[usize]) {
        if removed.is_empty() {
            return;
        }
        self.force_neighbours.invalidate();
        let half = FieldSet::<D>::len(&self.half) == n_before;
        let slots = FieldSet::<D>::len(&self.block.slots) == n_before;
        for &j in removed {
            if half {
                FieldSet::<D>::swap_remove(&mut self.half, j);
            }
            if slots {
                FieldSet::<D>::swap_remove(&mut self.block.slots, j);
            }
        }
    }

    /// The damped relaxation phase of `[relaxation]` (see `RelaxationParams`); does nothing if
    /// its duration is 0 or it has already run. Call it on a fresh simulation, before stepping:
    /// it resets time and step to 0. `run` calls it first.
    pub fn relax(&mut self) -> Result<RelaxSummary> {
        let rp = self.params.relaxation.clone();
        if rp.duration == 0.0 || self.relaxed {
            return Ok(RelaxSummary::default());
        }
        let mut steps = 0;
        let mut t = 0.0;
        self.relaxing = true;
        while t < rp.duration * (1.0 - 1e-12) {
            let dt = self.timestep().min(rp.duration - t);
            if let Err(e) = self.advance(dt) {
                self.relaxing = false;
                return Err(e);
            }
            let damp = (-dt / rp.damping_time).exp();
            self.parts.vel.iter_mut().for_each(|v| *v *= damp);
            t += dt;
            steps += 1;
        }
        self.relaxing = false;
        let p = &self.parts;
        let (mut mv2, mut m) = (0.0, 0.0);
        for i in 0..p.len() {
            mv2 += p.mass[i] * p.vel[i].norm2();
            m += p.mass[i];
        }
        self.parts.vel.iter_mut().for_each(|v| *v = Vector::zero());
        // The switches restart too: alpha at its initial value, no divergence history (the
        // relaxation's flow is not the run's).
        let alpha = self.params.viscosity.initial_alpha();
        self.parts.visc.alpha.iter_mut().for_each(|a| *a = alpha);
        self.parts
            .visc
            .div_v_prev
            .iter_mut()
            .for_each(|d| *d = f64::NAN);
        self.parts.visc.div_v_dt.iter_mut().for_each(|d| *d = 0.0);
        self.time = self.start_time;
        self.step = 0;
        self.relaxed = true;
        // Viscosity and the h prediction see the velocities: recompute at rest.
        self.compute_forces()?;
        Ok(RelaxSummary {
            steps,
            final_rms_speed: (mv2 / m).sqrt(),
        })
    }

    fn step_report(&self, t_end: f64, dt: f64, updates_at_start: u64) -> StepReport {
        StepReport {
            time: self.time,
            t_end,
            step: self.step,
            dt,
            updates: self.updates - updates_at_start,
        }
    }

    /// The conserved quantities: the particles' (`Conserved::of`) and every module's terms
    /// (`PhysicsModule::conserved`; gravity's is the potential energy).
    pub fn conserved(&self) -> Conserved {
        let mut c = Conserved::of(&self.parts);
        for m in &self.modules {
            let t = m.conserved(&self.parts);
            c.kinetic += t.kinetic;
            c.potential += t.energy;
            c.mass += t.mass;
            for k in 0..3 {
                c.momentum[k] += t.momentum[k];
                c.angular_momentum[k] += t.angular_momentum[k];
            }
        }
        c
    }

    /// The step loop: snapshots at t = 0, every `output.snapshot_dt` and at `t_end`.
    pub fn run(&mut self, monitor: &mut dyn Monitor) -> Result<RunSummary> {
        let t_end = self.params.simulation.t_end;
        let updates_at_start = self.updates;
        let others: String = self
            .modules
            .iter()
            .filter_map(|m| m.snapshot_group().map(|g| (m.name(), g.set.len())))
            .map(|(name, n)| format!(" and {n} {name}"))
            .collect();
        monitor.log(&format!(
            "{} particles{others} in {D}D, kernel {}, t_end = {t_end}, output in {}",
            self.parts.len(),
            self.scheme.kernel().name(),
            self.out_dir.display()
        ));
        if self.params.relaxation.duration > 0.0 && !self.relaxed && self.step == 0 {
            let r = self.relax()?;
            monitor.log(&format!(
                "relaxed for {} (damping time {}) in {} steps; rms speed {:.3e} zeroed",
                self.params.relaxation.duration,
                self.params.relaxation.damping_time,
                r.steps,
                r.final_rms_speed
            ));
        }
        let initial = match self.checkpoints.initial {
            Some(c) => c,
            None => {
                self.log_row(0.0)?;
                self.skip_snapshot_times_before_start();
                if self.next_snapshot_time() <= self.time + 1e-12 * self.time.abs() {
                    self.write_due_snapshot()?;
                }
                let c = self.conserved();
                self.checkpoints.initial = Some(c);
                // The set-up row: first forces, relaxation, first snapshot.
                self.timings
                    .write_row(self.step, self.time)
                    .map_err(io_err("cannot write timings.csv".into()))?;
                // A first checkpoint at the start, so that `--restart` works for a run killed
                // before its first regular one (a resubmitted batch job needs no special case).
                let out = &self.params.output;
                if out.checkpoint_interval > 0.0 || out.checkpoint_dt.is_some() {
                    self.write_checkpoint()?;
                }
                c
            }
        };
        let max_steps = self.params.simulation.max_steps;
        let block = self.params.time.block_levels > 1;
        while self.time < t_end {
            let updates_before = self.updates;
            if max_steps > 0 && self.step >= max_steps {
                return Err(self.runaway(format!(
                    "simulation.max_steps = {max_steps} steps taken at t = {:.6e} before \
                     t_end = {t_end}",
                    self.time
                )));
            }
            let to_end = t_end - self.time;
            let next_snap = self.next_snapshot_time();
            // A snapshot due within round-off of t_end is the final one.
            let snap_is_end = next_snap >= t_end * (1.0 - 1e-9);
            let to_snap = if snap_is_end {
                to_end
            } else {
                next_snap - self.time
            };
            let target = to_end.min(to_snap);
            if block {
                // Block timesteps: one sub-step; cycles end on output times.
                let r = self.block_step(target, to_end)?;
                self.after_step()?;
                if r.lands_on_end {
                    self.time = t_end;
                }
                if self.step % self.params.output.conserved_every == 0 {
                    self.log_row(r.dt)?;
                }
                monitor.step(&self.step_report(t_end, r.dt, updates_at_start));
                if r.synchronised
                    && !r.lands_on_end
                    && !snap_is_end
                    && self.time >= next_snap * (1.0 - 1e-12)
                {
                    self.write_due_snapshot()?;
                }
                self.timings_step_done(updates_before)?;
                if let Some(path) = self.checkpoint_if_due(monitor)? {
                    return Ok(self.summary(initial, Some(path)));
                }
                continue;
            }
            let dt = crate::time::land_on_output(self.timestep(), target);
            if !(dt > 1e-12 * to_end) {
                return Err(self.runaway(format!(
                    "timestep collapsed: dt = {dt:.3e} is below 1e-12 of the remaining time \
                     t_end - t = {to_end:.3e}"
                )));
            }
            let landing_on_end = dt == to_end;
            self.advance(dt)?;
            if landing_on_end {
                self.time = t_end;
            }
            if self.step % self.params.output.conserved_every == 0 {
                self.log_row(dt)?;
            }
            monitor.step(&self.step_report(t_end, dt, updates_at_start));
            if !landing_on_end && !snap_is_end && self.time >= next_snap * (1.0 - 1e-12) {
                self.write_due_snapshot()?;
            }
            self.timings_step_done(updates_before)?;
            if let Some(path) = self.checkpoint_if_due(monitor)? {
                return Ok(self.summary(initial, Some(path)));
            }
        }
        // The final state is always written (once: with t_end = 0 it is the t = 0 snapshot).
        // It stands for a regular snapshot due at t_end too, so that a run continued from
        // here (`set_t_end`) does not take that time as still to come.
        if self.last_snapshot_step != Some(self.step) {
            self.write_snapshot_now()?;
            self.pass_snapshot_times();
        }
        self.log
            .flush()
            .map_err(io_err("cannot write conserved.csv".into()))?;
        self.flush_module_logs(None)?;
        self.timings
            .write_row(self.step, self.time)
            .and_then(|()| self.timings.flush())
            .map_err(io_err("cannot write timings.csv".into()))?;
        for m in &self.modules {
            let report = m.report();
            if !report.is_empty() {
                monitor.log(&format!("{}: last evaluation: {report}", m.name()));
            }
        }
        monitor.finish();
        Ok(self.summary(initial, None))
    }

    /// The `timings.csv` bookkeeping at the end of a step that began with `updates_before`.
    fn timings_step_done(&mut self, updates_before: u64) -> Result<()> {
        self.timings
            .step_done(self.step, self.time, self.updates - updates_before)
            .map_err(io_err("cannot write timings.csv".into()))
    }

    fn summary(&self, initial: Conserved, stopped_at: Option<PathBuf>) -> RunSummary {
        RunSummary {
            steps: self.step,
            time: self.time,
            snapshots: self.snapshots.clone(),
            initial,
            last: self.conserved(),
            stopped_at,
        }
    }

    fn log_row(&mut self, dt: f64) -> Result<()> {
        let clock = Instant::now();
        let c = self.conserved();
        let mut res = self
            .log
            .row(self.time, self.step, dt, &c)
            .map_err(io_err("cannot write conserved.csv".into()));
        let mut rows = Vec::new();
        for (m, log) in self.modules.iter().zip(&mut self.module_logs) {
            let Some(log) = log else { continue };
            rows.clear();
            m.log_rows(self.time, self.step, &mut rows);
            for r in &rows {
                if res.is_ok() {
                    res = log
                        .row(r)
                        .map_err(io_err(format!("cannot write the {} log", m.name())));
                }
            }
        }
        self.timings.add(Phase::Io, clock);
        res
    }

    /// Creates the modules' CSV files, or with `resume` re-opens them cut back to the lengths
    /// the checkpoint recorded.
    pub(crate) fn open_module_logs(
        &mut self,
        resume: Option<&crate::io::checkpoint::Checkpoint>,
    ) -> Result<()> {
        use crate::io::rows::RowLog;
        self.module_logs.clear();
        for m in &self.modules {
            let Some((stem, header)) = m.log_columns() else {
                self.module_logs.push(None);
                continue;
            };
            let path = self.out_dir.join(format!("{stem}.csv"));
            let key = format!("{stem}_csv_len");
            let log = match resume {
                Some(ckpt) if ckpt.has(&key) => RowLog::resume(&path, ckpt.u64(&key)?),
                _ => RowLog::create(&path, header),
            }
            .map_err(io_err(format!("cannot open {}", path.display())))?;
            self.module_logs.push(Some(log));
        }
        Ok(())
    }

    /// Flushes the modules' CSV files; with `lengths`, records where each now ends.
    pub(crate) fn flush_module_logs(
        &mut self,
        mut lengths: Option<&mut Vec<(String, u64)>>,
    ) -> Result<()> {
        for (m, log) in self.modules.iter().zip(&mut self.module_logs) {
            let (Some(log), Some((stem, _))) = (log, m.log_columns()) else {
                continue;
            };
            let len = log
                .flushed_len()
                .map_err(io_err(format!("cannot write {stem}.csv")))?;
            if let Some(l) = lengths.as_deref_mut() {
                l.push((format!("{stem}_csv_len"), len));
            }
        }
        Ok(())
    }

    fn write_due_snapshot(&mut self) -> Result<()> {
        self.write_snapshot_now()?;
        self.pass_snapshot_times();
        Ok(())
    }

    /// Moves the next regular snapshot past the current time.
    fn pass_snapshot_times(&mut self) {
        while self.next_snapshot_time() <= self.time * (1.0 + 1e-12) {
            self.next_snapshot += 1;
        }
    }

    /// The time of the next regular snapshot: the next of `output.times` (infinity after the
    /// last), or the next multiple of `output.snapshot_dt` after the start.
    fn next_snapshot_time(&self) -> f64 {
        let k = self.next_snapshot;
        match &self.params.output.times {
            Some(times) => times.get(k as usize).copied().unwrap_or(f64::INFINITY),
            None => self.start_time + k as f64 * self.params.output.snapshot_dt,
        }
    }

    /// `output.times` before the start (an IC file's time, `simulation.t_begin`) are passed.
    fn skip_snapshot_times_before_start(&mut self) {
        if self.params.output.times.is_some() {
            while self.next_snapshot_time() < self.time - 1e-12 * self.time.abs() {
                self.next_snapshot += 1;
            }
        }
    }

    /// Writes the next numbered snapshot, and flushes `conserved.csv` with it (so the log on
    /// disk always reaches at least the newest snapshot).
    fn write_snapshot_now(&mut self) -> Result<()> {
        let clock = Instant::now();
        let path = snapshot_path(&self.out_dir, self.snapshots.len());
        self.write_snapshot_with(&path, self.params.output.layout())?;
        self.snapshots.push(path);
        self.last_snapshot_step = Some(self.step);
        self.log
            .flush()
            .map_err(io_err("cannot write conserved.csv".into()))?;
        self.flush_module_logs(None)?;
        self.timings
            .flush()
            .map_err(io_err("cannot write timings.csv".into()))?;
        self.timings.add(Phase::Io, clock);
        Ok(())
    }

    /// Writes the current state to `path` (atomically), every dataset at full precision (a
    /// diagnostic snapshot; the regular ones follow `output.fields` and `output.precision`).
    pub fn write_snapshot_to(&self, path: &Path) -> Result<()> {
        self.write_snapshot_with(path, Default::default())
    }

    /// Writes the current state to `path` (atomically) with `layout`.
    fn write_snapshot_with(&self, path: &Path, layout: crate::io::snapshot::Layout) -> Result<()> {
        let b = &self.boundary;
        let mut box_min = [0.0; 3];
        let mut box_max = [0.0; 3];
        let mut periodic = [false; 3];
        let (lo, hi) = if b.has_box() {
            (b.lo, b.hi)
        } else {
            let (mut lo, mut hi) = bounding_box(&self.parts);
            for (l, h) in self.modules.iter().filter_map(|m| m.extent()) {
                lo = lo.min(&l);
                hi = hi.max(&h);
            }
            (lo, hi)
        };
        for k in 0..D {
            box_min[k] = lo[k];
            box_max[k] = hi[k];
            periodic[k] = b.is_periodic(k);
        }
        let meta = SnapshotMeta {
            time: self.time,
            step: self.step,
            dimension: D,
            box_min,
            box_max,
            periodic,
            parameters: self.params.to_toml_table(),
            kind: if S::ACTIVE {
                crate::particles::ParticleKind::Gas
            } else {
                crate::particles::ParticleKind::Body
            },
            units: self.params.units.code_units(),
            kernel: self.params.hydro.kernel,
            h_is_support_radius: false,
            modules: self
                .modules
                .iter()
                .map(|m| (m.name().to_string(), m.snapshot_attributes()))
                .collect(),
            layout,
        };
        let groups: Vec<_> = self
            .modules
            .iter()
            .filter_map(|m| m.snapshot_group())
            .collect();
        write_snapshot_with_groups(path, &self.parts, &groups, &meta)?;
        Ok(())
    }
}

fn bounding_box<const D: usize>(
    p: &Particles<D>,
) -> (crate::math::Vector<D>, crate::math::Vector<D>) {
    let mut lo = crate::math::Vector::splat(f64::INFINITY);
    let mut hi = crate::math::Vector::splat(f64::NEG_INFINITY);
    for x in &p.pos {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    (lo, hi)
}

/// Creates the output folder and writes the resolved parameters into it.
/// The output folder with the resolved parameters written to it: for a fresh run checked and
/// cleared first (`io::output_dir`); a restart continues in it as it is.
pub(crate) fn prepare_output(params: &Parameters, fresh: bool) -> Result<PathBuf> {
    use crate::io::output_dir::{Refusal, prepare_fresh};
    let out_dir = PathBuf::from(&params.output.dir);
    if !fresh {
        std::fs::create_dir_all(&out_dir).map_err(io_err(format!(
            "cannot create output folder {}",
            out_dir.display()
        )))?;
        let resolved = out_dir.join("parameters.toml");
        write_atomically(&resolved, params.to_toml_string().as_bytes())?;
        return Ok(out_dir);
    }
    let ics_file = match &params.ics {
        crate::ics::Params::File(f) => Some(PathBuf::from(&f.path)),
        _ => None,
    };
    let prepared =
        prepare_fresh(&out_dir, params.output.overwrite, ics_file.as_deref()).map_err(io_err(
            format!("cannot prepare output folder {}", out_dir.display()),
        ))?;
    let refusal = |key: &str, message: String| {
        Error::Param(crate::config::ParamError {
            location: "parameters".into(),
            key: key.into(),
            message,
        })
    };
    match prepared {
        Ok(_) => {}
        Err(Refusal::Occupied { files, total }) => {
            return Err(refusal(
                "output.dir",
                format!(
                    "{} holds another run's output ({total} files: {}{}); continue it with \
                     `mithril run --restart {}`, replace it with `mithril run --overwrite` \
                     (output.overwrite = true), or choose another output.dir",
                    out_dir.display(),
                    files.join(", "),
                    if total > files.len() { ", ..." } else { "" },
                    out_dir.display()
                ),
            ));
        }
        Err(Refusal::WouldOverwriteIcs { path }) => {
            return Err(refusal(
                "ics.path",
                format!(
                    "{} is in output.dir and named like a file this run writes, which would \
                     overwrite it: move or rename it, or choose another output.dir",
                    path.display()
                ),
            ));
        }
    }
    let resolved = out_dir.join("parameters.toml");
    write_atomically(&resolved, params.to_toml_string().as_bytes())?;
    Ok(out_dir)
}

/// Writes `bytes` to `path` through a temporary file and a rename, so readers never see a
/// partial file.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(io_err(format!("cannot write {}", tmp.display())))?;
    std::fs::rename(&tmp, path).map_err(io_err(format!("cannot rename to {}", path.display())))
}
