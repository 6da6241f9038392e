//! `mithril.Simulation`: a run driven from Python through the library's one dispatch
//! (`simulation::build`), as `mithril run` drives it.

use std::path::{Path, PathBuf};

use mithril::config::Validated;
use mithril::error::Error;
use mithril::parameters::Parameters;
use mithril::simulation::{AnySimulation, Monitor, RunSummary, StepReport};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::{arrays, to_py};

/// `$body` with `$s` bound to the run's `DynSimulation<D>`, whatever D (the calls go through
/// the trait object: the engine is compiled once, in the library).
macro_rules! each {
    ($sim:expr, $s:ident => $body:expr) => {
        match $sim {
            AnySimulation::D1($s) => $body,
            AnySimulation::D2($s) => $body,
            AnySimulation::D3($s) => $body,
        }
    };
}

/// The monitor of a run from Python: log lines on stderr unless quiet, and Ctrl-C. The
/// interpreter's signal handlers run only while the GIL is held, so after every step it takes
/// the GIL to run them; a KeyboardInterrupt (or any exception they raise) makes the run write a
/// checkpoint and stop, and is raised once the run has returned.
struct PyMonitor {
    quiet: bool,
    interrupt: Option<PyErr>,
}

impl Monitor for PyMonitor {
    fn log(&mut self, message: &str) {
        if !self.quiet {
            eprintln!("mithril: {message}");
        }
    }
    fn step(&mut self, _: &StepReport) {}
    fn stop_requested(&mut self) -> bool {
        if self.interrupt.is_none()
            && let Err(e) = Python::attach(|py| py.check_signals())
        {
            self.interrupt = Some(e);
        }
        self.interrupt.is_some()
    }
}

/// Parameters from TOML text, as `mithril run` reads a file (`origin` names the source in
/// errors); `overrides` are `--set KEY=VALUE` strings.
fn parse(text: &str, origin: &str, overrides: &[String]) -> PyResult<Validated<Parameters>> {
    Parameters::from_toml_str(text, origin, overrides).map_err(|e| to_py(Error::Param(e)))
}

/// Checks parameters (TOML text) without running them and returns the resolved parameters as
/// TOML text, as `mithril check` prints them.
#[pyfunction]
#[pyo3(signature = (text, origin, overrides = Vec::new()))]
pub fn check_parameters(text: &str, origin: &str, overrides: Vec<String>) -> PyResult<String> {
    Ok(parse(text, origin, &overrides)?.to_toml_string())
}

/// A simulation: parameters in, state out.
#[pyclass(unsendable, module = "mithril._native")]
pub struct Simulation {
    sim: AnySimulation,
}

fn summary<'py>(py: Python<'py>, r: &RunSummary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("steps", r.steps)?;
    d.set_item("time", r.time)?;
    let snaps: Vec<String> = r
        .snapshots
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    d.set_item("snapshots", PyList::new(py, snaps)?)?;
    let (e0, e1) = (r.initial.total_energy(), r.last.total_energy());
    d.set_item("energy_initial", e0)?;
    d.set_item("energy_final", e1)?;
    d.set_item(
        "stopped_at",
        r.stopped_at.as_ref().map(|p| p.display().to_string()),
    )?;
    Ok(d)
}

#[pymethods]
impl Simulation {
    /// A run of the parameters in `text` (TOML; `origin` names it in errors) with the `--set`
    /// style `overrides`: the initial conditions are made, the output folder prepared and the
    /// first forces evaluated, as `mithril run` does before its first step.
    #[new]
    #[pyo3(signature = (text, origin, overrides = Vec::new()))]
    fn new(py: Python<'_>, text: &str, origin: &str, overrides: Vec<String>) -> PyResult<Self> {
        let params = parse(text, origin, &overrides)?;
        let sim = py.detach(|| AnySimulation::build(params)).map_err(to_py)?;
        Ok(Self { sim })
    }

    /// Runs to `simulation.t_end` (or to `t_end`, which moves it), writing snapshots, logs and
    /// checkpoints as `mithril run` does, with the GIL released. Ctrl-C writes a checkpoint,
    /// stops the run and raises KeyboardInterrupt. Returns a summary dict.
    #[pyo3(signature = (t_end = None, quiet = true))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        t_end: Option<f64>,
        quiet: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        if let Some(t) = t_end {
            each!(&mut self.sim, s => s.set_t_end(t)).map_err(to_py)?;
        }
        let mut monitor = PyMonitor {
            quiet,
            interrupt: None,
        };
        let sim = &mut self.sim;
        let result = py.detach(|| each!(sim, s => s.run(&mut monitor)));
        if let Some(e) = monitor.interrupt {
            return Err(e);
        }
        summary(py, &result.map_err(to_py)?)
    }

    /// One global timestep (the driver's timestep rule, clipped so as not to pass
    /// `simulation.t_end`), without output; returns the step's dt. Block timesteps are run by
    /// `run`, not step by step.
    fn step(&mut self, py: Python<'_>) -> PyResult<f64> {
        let sim = &mut self.sim;
        py.detach(|| {
            each!(sim, s => {
                if s.params().time.block_levels > 1 {
                    return Err(crate::MithrilError::new_err(
                        "step() takes global timesteps; with time.block_levels > 1 use run()",
                    ));
                }
                let to_end = s.params().simulation.t_end - s.time();
                let dt = s.timestep().min(to_end.max(0.0));
                if !(dt > 0.0) {
                    return Err(crate::MithrilError::new_err(format!(
                        "no step to take: t = {} has reached simulation.t_end = {}",
                        s.time(),
                        s.params().simulation.t_end
                    )));
                }
                s.advance(dt).map_err(to_py)?;
                Ok(dt)
            })
        })
    }

    /// Simulated time.
    #[getter]
    fn time(&self) -> f64 {
        each!(&self.sim, s => s.time())
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        each!(&self.sim, s => s.step_count())
    }

    /// 1, 2 or 3.
    #[getter]
    fn dimensions(&self) -> usize {
        self.sim.dimensions()
    }

    /// The output folder.
    #[getter]
    fn output_dir(&self) -> String {
        each!(&self.sim, s => s.out_dir().display().to_string())
    }

    /// The resolved parameters as TOML text.
    #[getter]
    fn parameters(&self) -> String {
        each!(&self.sim, s => s.params().to_toml_string())
    }

    /// The gas (or bodies): a dict of numpy arrays, copies of the run's fields at this moment
    /// (id, pos, vel, acc, mass, h, rho, u, pressure, sound_speed, du_dt; vectors as (N, D)).
    /// The slots are in the run's own (space-filling-curve) order; sort by `id` to compare.
    #[getter]
    fn particles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        each!(&self.sim, s => arrays::particles_dict(py, s.parts()))
    }

    /// Total mass, momentum, angular momentum and energies (the `conserved.csv` row).
    fn conserved<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = each!(&self.sim, s => s.conserved());
        let d = PyDict::new(py);
        d.set_item("mass", c.mass)?;
        d.set_item("momentum", c.momentum.to_vec())?;
        d.set_item("angular_momentum", c.angular_momentum.to_vec())?;
        d.set_item("kinetic", c.kinetic)?;
        d.set_item("thermal", c.thermal)?;
        d.set_item("potential", c.potential)?;
        d.set_item("total_energy", c.total_energy())?;
        Ok(d)
    }

    /// Writes the current state as a snapshot at `path` (atomically).
    fn write_snapshot(&mut self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        // `&mut`: the run is `Send` but not `Sync`, and the write runs without the GIL.
        let sim = &mut self.sim;
        py.detach(|| each!(sim, s => s.write_snapshot_to(Path::new(&path))))
            .map_err(to_py)
    }
}
