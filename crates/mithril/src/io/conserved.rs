//! `conserved.csv`: one row per step with the global conserved quantities, so energy and
//! momentum conservation can be checked (and plotted) after any run.

use std::path::Path;

use super::rows::RowLog;
use crate::math::Vector;
use crate::particles::Particles;

/// Global sums of a particle state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Conserved {
    pub kinetic: f64,
    pub thermal: f64,
    /// Energy held by the driver's modules: the gravitational potential energy.
    pub potential: f64,
    pub momentum: [f64; 3],
    pub angular_momentum: [f64; 3],
    pub mass: f64,
}

impl Conserved {
    pub fn total_energy(&self) -> f64 {
        self.kinetic + self.thermal + self.potential
    }

    /// The particles' mass, kinetic and thermal energy and momenta; `potential` is left at 0
    /// for the driver's modules to fill (`Simulation::conserved`).
    pub fn of<const D: usize>(p: &Particles<D>) -> Self {
        let mut c = Conserved::default();
        for i in 0..p.len() {
            let m = p.mass[i];
            c.mass += m;
            c.kinetic += 0.5 * m * p.vel[i].norm2();
            c.thermal += m * p.u[i];
            let mv: Vector<D> = p.vel[i] * m;
            let mv3 = mv.to_3d();
            let l = p.pos[i].cross_3d(&mv);
            for k in 0..3 {
                c.momentum[k] += mv3[k];
                c.angular_momentum[k] += l[k];
            }
        }
        c
    }
}

/// `conserved.csv`: one row per logged step (a `RowLog`, so whole rows only and cut back to
/// its checkpoint on a restart).
pub struct ConservedLog {
    out: RowLog,
}

impl ConservedLog {
    pub fn create(path: &Path) -> std::io::Result<Self> {
        Ok(Self {
            out: RowLog::create(
                path,
                "time,step,dt,kinetic,thermal,potential,total,px,py,pz,lx,ly,lz",
            )?,
        })
    }

    /// Appends one row.
    pub fn row(&mut self, time: f64, step: u64, dt: f64, c: &Conserved) -> std::io::Result<()> {
        let line = format!(
            "{time:.16e},{step},{dt:.16e},{:.16e},{:.16e},{:.16e},{:.16e},{:.16e},{:.16e},{:.16e},{:.16e},{:.16e},{:.16e}",
            c.kinetic,
            c.thermal,
            c.potential,
            c.total_energy(),
            c.momentum[0],
            c.momentum[1],
            c.momentum[2],
            c.angular_momentum[0],
            c.angular_momentum[1],
            c.angular_momentum[2],
        );
        self.out.row(&line)
    }

    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// Flushes and returns the file's length: the point a restart truncates back to.
    pub fn flushed_len(&mut self) -> std::io::Result<u64> {
        self.out.flushed_len()
    }

    /// Re-opens the log of an interrupted run, cut back to `len` bytes (the rows up to its
    /// checkpoint), for appending.
    pub fn resume(path: &Path, len: u64) -> std::io::Result<Self> {
        Ok(Self {
            out: RowLog::resume(path, len)?,
        })
    }
}
