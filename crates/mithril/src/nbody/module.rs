//! Stars as a driver module: the Hermite integrator on its own timeline, coupled to the gas by
//! the kick-drift-kick splitting of BRIDGE (Fujii et al. 2007). Over a gas step of length dt
//! the stars take half a kick from the gas's acceleration, are integrated through dt among
//! themselves by Hermite (with their own block steps), and take the closing half kick from the
//! gas's acceleration at the new positions, while the gas takes its leapfrog step with the
//! stars' gravity as part of its acceleration. Both halves use the same pair forces, so
//! momentum is exchanged exactly; the splitting is second order in dt, the star-star motion
//! fourth order in the Hermite steps.
//!
//! Star-gas gravity is softened with the gas's own kernel (Price & Monaghan 2007, as the gas's
//! self-gravity) at the length h = max(h_gas, `stars.softening`) of each pair, so that it is
//! exactly Newtonian beyond the kernel's support. It is computed as the gas's self-gravity is
//! (`gravity.method`): with `direct`, pair by pair (N_gas x N_stars, and the two directions
//! are exact mirror images, so momentum is exchanged to round-off); with `tree`, by walks
//! over trees with the multipoles and opening criterion of `[gravity]`
//! (`gravity::external_field`): the gas's tree at each star, a tree of the stars at each
//! gas particle, O((N_gas + N_stars) log N).

use rayon::prelude::*;

use super::hermite::{EvolveStats, Hermite, Scratch};
use super::params::Params;
use super::sinks::Params as SinkParams;
use super::stars::Stars;
use crate::error::{Error, Result};
use crate::gravity::external_field::{SourceTree, Work};
use crate::gravity::mac::Criterion;
use crate::gravity::softening::KernelGravity;
use crate::io::checkpoint::{Checkpoint, CheckpointWriter};
use crate::io::snapshot::ParticleGroup;
use crate::math::Vector;
use crate::module::{Attribute, ConservedTerms, ForceContext, PhysicsModule};
use crate::parallel::CHEAP_ITEMS;
use crate::particles::Particles;
use crate::particles::field::FieldSet;

/// GADGET's particle type of stars: the snapshot group `PartType4`.
pub const STAR_TYPE: usize = 4;
/// The type of sinks (`PartType5`, GADGET's black holes): a run with `[sinks]` writes its
/// stars there, sinks and stars alike (a star is a sink of radius 0).
pub const SINK_TYPE: usize = 5;

pub struct StarsModule<const D: usize> {
    pub stars: Stars<D>,
    hermite: Hermite,
    scratch: Scratch<D>,
    softening: f64,
    /// The gas kernel's softened gravity, for the star-gas pairs.
    kernel: KernelGravity,
    /// `[sinks]`, and the kernel's support in units of h (a new sink's default radius).
    sinks: SinkParams,
    support: f64,
    /// Time at the end of the current step, and its length (for the sinks' bookkeeping).
    step_end: f64,
    step_dt: f64,
    /// Work of the last `start_step`.
    pub stats: EvolveStats,
    /// Tree walks for the star-gas forces (`None`: pair by pair), and the gas as their
    /// sources (buffers kept between steps).
    tree_coupling: Option<Criterion>,
    gas_sources: SourceTree,
    /// Work of the last star-gas force evaluation (cells, pairs).
    pub coupling_work: Work,
}

/// Stars per leaf of the stars' own tree (the gas's walks over it).
const STAR_LEAF: usize = 8;

impl<const D: usize> StarsModule<D> {
    /// The stars of `params` (with G = `g`) at time `start`, their first acceleration and jerk
    /// evaluated; `kernel` softens their gravity with the gas. With `[sinks]` they accrete
    /// within `sinks.radius`.
    pub fn new(
        params: &Params,
        sinks: &SinkParams,
        gravity: &crate::gravity::Params,
        kernel: KernelGravity,
        start: f64,
    ) -> Result<Self> {
        let g = gravity.g();
        let mut stars = params.initial_stars::<D>(g)?;
        for i in 0..stars.len() {
            stars.formation_time[i] = start;
            if sinks.enabled {
                stars.radius[i] = sinks.radius.unwrap_or(0.0);
            }
        }
        let mut module = Self::with_stars(params, sinks, g, kernel, stars);
        if gravity.method != crate::gravity::Method::Direct {
            module.tree_coupling = Some(Criterion {
                mac: gravity.mac,
                order: gravity.multipole,
                theta2: gravity.theta * gravity.theta,
                tolerance: gravity.tolerance,
                g,
            });
        }
        Ok(module)
    }

    /// A module around given stars, with star-gas forces pair by pair.
    pub fn with_stars(
        params: &Params,
        sinks: &SinkParams,
        g: f64,
        kernel: KernelGravity,
        mut stars: Stars<D>,
    ) -> Self {
        let hermite = Hermite {
            eta: params.eta,
            g,
            eps2: params.softening * params.softening,
            corrections: params.corrections,
        };
        let mut scratch = Scratch::default();
        hermite.initialise(&mut stars, &mut scratch);
        Self {
            stars,
            hermite,
            scratch,
            softening: params.softening,
            support: kernel.support(),
            kernel,
            sinks: sinks.clone(),
            step_end: 0.0,
            step_dt: 0.0,
            stats: EvolveStats::default(),
            tree_coupling: None,
            gas_sources: SourceTree::default(),
            coupling_work: Work::default(),
        }
    }

    /// For a star-gas pair at separation `r` with gas smoothing length `h_gas`: (f, p) such
    /// that the acceleration of one by the other (of mass m) is G m f r_vec and the potential
    /// -G m p; the kernel-softened m(q) / (q^3 h^3) and Phi(q) / h at h = max(h_gas,
    /// `stars.softening`), 1/r^3 and 1/r beyond the support.
    #[inline]
    fn pair(&self, r2: f64, h_gas: f64) -> (f64, f64) {
        let h = self.softening.max(h_gas);
        if !(h > 0.0) {
            let inv = 1.0 / r2.sqrt();
            return (inv * inv * inv, inv);
        }
        let hinv = 1.0 / h;
        let s = self.kernel.at(r2.sqrt() * hinv);
        (s.force * hinv * hinv * hinv, s.potential * hinv)
    }

    /// Star-gas forces pair by pair: every star on the active gas, the gas on every star.
    fn forces_by_pairs(&mut self, parts: &mut Particles<D>, active: Option<&[bool]>) {
        let g = self.hermite.g;
        let n_stars = self.stars.len();
        let this = &*self;
        let stars = &this.stars;
        parts
            .acc
            .par_iter_mut()
            .zip(parts.pos.par_iter().zip(parts.h.par_iter()))
            .with_min_len(CHEAP_ITEMS)
            .enumerate()
            .for_each(|(i, (acc, (x, &h)))| {
                if active.is_some_and(|m| !m[i]) {
                    return;
                }
                for s in 0..n_stars {
                    let r = stars.pos[s] - *x;
                    let (f, _) = this.pair(r.norm2(), h);
                    *acc += r * (g * stars.mass[s] * f);
                }
            });
        let (pos, mass, h) = (&parts.pos, &parts.mass, &parts.h);
        let partial: Vec<Vec<(Vector<D>, f64)>> = (0..pos.len())
            .into_par_iter()
            .step_by(CHUNK)
            .map(|start| {
                let end = (start + CHUNK).min(pos.len());
                (0..n_stars)
                    .map(|s| {
                        let mut a = Vector::<D>::zero();
                        let mut phi = 0.0;
                        for j in start..end {
                            let r = pos[j] - stars.pos[s];
                            let (f, p) = this.pair(r.norm2(), h[j]);
                            a += r * (g * mass[j] * f);
                            phi -= g * mass[j] * p;
                        }
                        (a, phi)
                    })
                    .collect()
            })
            .collect();
        let targets = active.map_or(pos.len(), |m| m.iter().filter(|&&a| a).count());
        self.coupling_work = Work {
            cells: 0,
            pairs: ((targets + pos.len()) * n_stars) as u64,
        };
        for s in 0..n_stars {
            self.stars.gas_acc[s] = Vector::zero();
            self.stars.gas_potential[s] = 0.0;
            for chunk in &partial {
                self.stars.gas_acc[s] += chunk[s].0;
                self.stars.gas_potential[s] += chunk[s].1;
            }
        }
    }

    /// Star-gas forces by tree walks (`gravity::external_field`): the gas's tree, with the
    /// driver's nodes, at every star, and a tree of the stars at every active gas particle.
    fn forces_by_tree(
        &mut self,
        tree: &crate::tree::Tree<D>,
        parts: &mut Particles<D>,
        active: Option<&[bool]>,
        crit: &Criterion,
    ) {
        let g = self.hermite.g;
        let (support, soft) = (self.support, self.softening);
        let n_stars = self.stars.len();
        let mut gas = std::mem::take(&mut self.gas_sources);
        gas.stock(tree, &parts.pos, &parts.mass, &parts.h, support, crit.order);
        let this = &*self;
        let pad = |x: &Vector<D>| Vector::<3>(x.to_3d());
        let previous = |a: f64| (a > 0.0 && a.is_finite()).then_some(a);
        let at_stars: Vec<(Vector<3>, f64, Work)> = (0..n_stars)
            .into_par_iter()
            .map(|s| {
                let a_old = previous(this.stars.gas_acc[s].norm());
                gas.field_at(
                    &pad(&this.stars.pos[s]),
                    support * soft,
                    crit,
                    a_old,
                    |r2, h| this.pair(r2, h),
                )
            })
            .collect();
        let h_stars = vec![soft; n_stars];
        let stars = SourceTree::build(
            &this.stars.pos,
            &this.stars.mass,
            &h_stars,
            support,
            STAR_LEAF,
            crit.order,
        );
        let mut work = parts
            .acc
            .par_iter_mut()
            .zip(parts.pos.par_iter().zip(parts.h.par_iter()))
            .zip(parts.gravity.gravity_accel.par_iter())
            .with_min_len(CHEAP_ITEMS)
            .enumerate()
            .map(|(i, ((acc, (x, &h)), &a_old))| {
                if active.is_some_and(|m| !m[i]) {
                    return Work::default();
                }
                let (a, _, w) =
                    stars.field_at(&pad(x), support * h, crit, previous(a_old), |r2, _| {
                        this.pair(r2, h)
                    });
                for k in 0..D {
                    acc[k] += g * a[k];
                }
                w
            })
            .reduce(Work::default, |mut a, b| {
                a += b;
                a
            });
        for (s, (a, phi, w)) in at_stars.into_iter().enumerate() {
            self.stars.gas_acc[s] = Vector::from_fn(|k| g * a[k]);
            self.stars.gas_potential[s] = g * phi;
            work += w;
        }
        self.coupling_work = work;
        self.gas_sources = gas;
    }

    fn kick(&mut self, dt: f64) {
        for i in 0..self.stars.len() {
            let a = self.stars.gas_acc[i];
            self.stars.vel[i] += a * dt;
        }
    }
}

/// Gas particles per chunk of the star-gas sums: partial sums are added in chunk order, so the
/// result does not depend on the thread count.
const CHUNK: usize = 4096;

impl<const D: usize> PhysicsModule<D> for StarsModule<D> {
    fn name(&self) -> &'static str {
        "stars"
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }

    /// The stars' gravity on the active gas particles, and the gas's on every star.
    fn forces(&mut self, ctx: ForceContext<'_, D>) -> Result<()> {
        if ctx.parts.is_empty() || self.stars.is_empty() {
            return Ok(());
        }
        match self.tree_coupling {
            Some(crit) => self.forces_by_tree(ctx.tree, ctx.parts, ctx.active, &crit),
            None => self.forces_by_pairs(ctx.parts, ctx.active),
        }
        Ok(())
    }

    /// The first half kick from the gas, then the stars' own Hermite integration through dt.
    fn start_step(&mut self, parts: &Particles<D>, time: f64, step: u64, dt: f64) -> Result<()> {
        self.step_end = time + dt;
        self.step_dt = dt;
        let coupled = !parts.is_empty();
        if coupled {
            self.kick(0.5 * dt);
            // The kick changed the velocities, and with them the jerk.
            self.hermite.initialise(&mut self.stars, &mut self.scratch);
        }
        self.stats = self
            .hermite
            .evolve(&mut self.stars, dt, &mut self.scratch)
            .map_err(|c| Error::Physics {
                message: format!(
                    "a star's Hermite step collapsed: the Aarseth criterion asks for dt = \
                     {:.3e}, below 2^-{} of the step dt = {dt:.3e} (a close encounter of \
                     unsoftened stars? set stars.softening, or a smaller time.dt_max)",
                    c.dt,
                    super::hermite::MAX_LEVEL
                ),
                id: c.id,
                step,
                time: time + c.at,
                snapshot: String::new(),
            })?;
        Ok(())
    }

    /// The closing half kick, with the gas's acceleration at the new positions.
    fn finish_step(&mut self, parts: &Particles<D>, dt: f64) {
        if !parts.is_empty() {
            self.kick(0.5 * dt);
        }
    }

    /// Sink formation and accretion (`nbody::sinks`); gas taken in makes the driver rebuild
    /// its tree.
    fn after_step(&mut self, parts: &mut Particles<D>, removed: &mut Vec<usize>) -> Result<bool> {
        if !self.sinks.enabled {
            return Ok(false);
        }
        let gravity = super::sinks::GasGravity {
            g: self.hermite.g,
            kernel: &self.kernel,
            support: self.support,
        };
        let changes = super::sinks::form_and_accrete(
            &self.sinks,
            &mut self.stars,
            parts,
            &gravity,
            self.step_end,
            self.step_dt,
            removed,
        );
        if changes.formed > 0 {
            // New stars need their acceleration and jerk before their first Hermite step.
            self.hermite.initialise(&mut self.stars, &mut self.scratch);
        }
        Ok(changes.any())
    }

    /// The stars' kinetic energy, the star-star and star-gas potential energy (each pair
    /// once), their mass and momenta.
    fn conserved(&self, _parts: &Particles<D>) -> ConservedTerms {
        let s = &self.stars;
        let star_gas: f64 = (0..s.len()).map(|i| s.mass[i] * s.gas_potential[i]).sum();
        ConservedTerms {
            kinetic: s.kinetic_energy(),
            energy: s.potential_energy() + star_gas,
            mass: s.total_mass(),
            momentum: s.momentum(),
            angular_momentum: s.angular_momentum(),
        }
    }

    /// `sinks.csv` (with `[sinks]`) or `stars.csv`: one row per star and `conserved.csv` row.
    fn log_columns(&self) -> Option<(&'static str, &'static str)> {
        let stem = if self.sinks.enabled { "sinks" } else { "stars" };
        Some((
            stem,
            "time,step,id,mass,x,y,z,vx,vy,vz,spin_x,spin_y,spin_z,radius,formation_time,\
             accreted_mass,accretion_rate",
        ))
    }

    fn log_rows(&self, time: f64, step: u64, out: &mut Vec<String>) {
        let s = &self.stars;
        for i in 0..s.len() {
            let (x, v, l) = (s.pos[i].to_3d(), s.vel[i].to_3d(), s.spin[i].to_3d());
            out.push(format!(
                "{time:.16e},{step},{},{:.16e},{:.16e},{:.16e},{:.16e},{:.16e},{:.16e},{:.16e},\
                 {:.16e},{:.16e},{:.16e},{:.16e},{:.16e},{:.16e},{:.16e}",
                s.id[i],
                s.mass[i],
                x[0],
                x[1],
                x[2],
                v[0],
                v[1],
                v[2],
                l[0],
                l[1],
                l[2],
                s.radius[i],
                s.formation_time[i],
                s.accreted_mass[i],
                s.accretion_rate[i]
            ));
        }
    }

    fn snapshot_group(&self) -> Option<ParticleGroup<'_, D>> {
        Some(ParticleGroup {
            gadget_type: if self.sinks.enabled {
                SINK_TYPE
            } else {
                STAR_TYPE
            },
            set: &self.stars,
        })
    }

    fn extent(&self) -> Option<(Vector<D>, Vector<D>)> {
        let mut lo = Vector::splat(f64::INFINITY);
        let mut hi = Vector::splat(f64::NEG_INFINITY);
        for x in &self.stars.pos {
            lo = lo.min(x);
            hi = hi.max(x);
        }
        (!self.stars.is_empty()).then_some((lo, hi))
    }

    fn snapshot_attributes(&self) -> Vec<(&'static str, Attribute)> {
        vec![
            (
                "Integrator",
                Attribute::Text("Hermite-4, block steps".into()),
            ),
            ("AarsethEta", Attribute::Real(self.hermite.eta)),
            (
                "Corrections",
                Attribute::Real(self.hermite.corrections as f64),
            ),
            ("SofteningLength", Attribute::Real(self.softening)),
            ("GravitationalConstant", Attribute::Real(self.hermite.g)),
        ]
    }

    fn checkpoint(&self, w: &mut CheckpointWriter) -> Result<()> {
        w.u64("stars.count", self.stars.len() as u64)?;
        w.field_set("stars", &self.stars)?;
        Ok(())
    }

    fn restore(&mut self, ckpt: &Checkpoint) -> Result<()> {
        let n = ckpt.u64("stars.count")? as usize;
        ckpt.field_set("stars", n, &mut self.stars)?;
        Ok(())
    }

    fn report(&self) -> String {
        let s = &self.stats;
        format!(
            "{} stars; last step: {} block steps, {} star steps, finest level {}; star-gas \
             forces {}: {} cells, {} pairs",
            FieldSet::<D>::len(&self.stars),
            s.block_steps,
            s.star_steps,
            s.finest_level,
            if self.tree_coupling.is_some() {
                "by tree"
            } else {
                "pair by pair"
            },
            self.coupling_work.cells,
            self.coupling_work.pairs
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::Boundary;
    use crate::gravity::{Mac, Order};
    use crate::kernel::{Kernel, M4};

    /// The stars' pull on each gas particle and the gas's on each star, pair by pair and by
    /// tree walks, with the gas of one run and a scratch copy of its accelerations.
    fn coupling(
        parts: &mut Particles<3>,
        tree: &crate::tree::Tree<3>,
        module: &mut StarsModule<3>,
    ) -> (Vec<Vector<3>>, Vec<Vector<3>>, Vec<f64>) {
        parts.acc.iter_mut().for_each(|a| *a = Vector::zero());
        module
            .forces(ForceContext {
                tree,
                parts,
                boundary: &Boundary::open(),
                active: None,
            })
            .unwrap();
        (
            parts.acc.clone(),
            module.stars.gas_acc.clone(),
            module.stars.gas_potential.clone(),
        )
    }

    /// A 1000-star Plummer cluster (softening 0.005, scale 0.3) inside a 20000-particle gas
    /// Plummer sphere (scale 1): the tree walks give the star-gas forces of direct summation
    /// to the self-gravity walk's standard (`tests/gravity_accuracy.rs`: p99 <= 2e-3 at
    /// quadrupole, geometric, theta = 0.5), measured on the gas against the stars' pull and
    /// on the stars against their whole acceleration (stars and gas; the gas's pull alone
    /// vanishes at the centre where they sit); the error falls with theta and order; momentum
    /// is exchanged to the same accuracy; and far fewer interactions are evaluated than the
    /// 4e7 pairs.
    #[test]
    fn tree_coupling_matches_pair_sums() {
        let gas = crate::ics::plummer::Params {
            particles: 20000,
            mass: 1.0,
            scale_radius: 1.0,
            r_max: 20.0,
            seed: 11,
        };
        let mut parts = crate::ics::plummer::generate::<3>(&gas, 1.2).unwrap();
        let (mut tree, perm) = crate::tree::build(crate::tree::TreeKind::Kd, &parts.pos, 32);
        parts.permute(&perm);
        let support: Vec<f64> = parts.h.iter().map(|h| M4::SUPPORT * h).collect();
        tree.restock(&parts.pos, &support);
        let params = Params {
            softening: 0.005,
            ..Params::default()
        };
        let stars = super::super::ics::plummer(1000, 0.2, 0.3, 5).unwrap();
        let kernel = KernelGravity::new::<M4>();
        let sinks = SinkParams::default();
        let mut direct = StarsModule::with_stars(&params, &sinks, 1.0, kernel.clone(), stars);
        let clock = std::time::Instant::now();
        let (gas_d, star_d, phi_d) = coupling(&mut parts, &tree, &mut direct);
        let seconds_direct = clock.elapsed().as_secs_f64();
        let star_total: Vec<Vector<3>> = star_d
            .iter()
            .zip(&direct.stars.acc)
            .map(|(a, b)| *a + *b)
            .collect();
        // Quantile q of |a - b| / |scale|.
        let quantile = |a: &[Vector<3>], b: &[Vector<3>], scale: &[Vector<3>], q: f64| {
            let mut e: Vec<f64> = (0..a.len())
                .map(|k| (a[k] - b[k]).norm() / scale[k].norm())
                .collect();
            e.sort_by(f64::total_cmp);
            e[((e.len() - 1) as f64 * q) as usize]
        };
        // Net force of the coupling (zero for exact mirror pairs) against its scale.
        let gas_mass = parts.mass.clone();
        let net = |gas: &[Vector<3>], star: &[Vector<3>]| {
            let mut f = Vector::<3>::zero();
            let mut scale = 0.0;
            for (a, m) in gas.iter().zip(&gas_mass) {
                f += *a * *m;
                scale += a.norm() * m;
            }
            for (a, m) in star.iter().zip(&direct.stars.mass) {
                f += *a * *m;
                scale += a.norm() * m;
            }
            f.norm() / scale
        };
        assert!(net(&gas_d, &star_d) < 1e-13);
        let mut p99s = Vec::new();
        for (order, theta) in [
            (Order::Quadrupole, 0.5),
            (Order::Quadrupole, 0.3),
            (Order::Octupole, 0.5),
        ] {
            let mut walked = StarsModule::with_stars(
                &params,
                &sinks,
                1.0,
                direct.kernel.clone(),
                direct.stars.clone(),
            );
            walked.tree_coupling = Some(Criterion {
                mac: Mac::Geometric,
                order,
                theta2: theta * theta,
                tolerance: 0.0,
                g: 1.0,
            });
            let clock = std::time::Instant::now();
            let (gas_t, star_t, phi_t) = coupling(&mut parts, &tree, &mut walked);
            let seconds = clock.elapsed().as_secs_f64();
            let gas_p99 = quantile(&gas_d, &gas_t, &gas_d, 0.99);
            let star_p99 = quantile(&star_d, &star_t, &star_total, 0.99);
            let star_own = quantile(&star_d, &star_t, &star_d, 0.99);
            let phi_err = phi_d
                .iter()
                .zip(&phi_t)
                .map(|(a, b)| ((a - b) / a).abs())
                .fold(0.0, f64::max);
            let w = walked.coupling_work;
            let net_t = net(&gas_t, &star_t);
            println!(
                "star-gas by tree, {order:?} theta {theta}: p99 gas {gas_p99:.2e}, stars \
                 {star_p99:.2e} (of the gas's pull alone {star_own:.2e}), potential at stars \
                 {phi_err:.2e}; net force {net_t:.2e}; {} cells + {} pairs in {seconds:.3} s \
                 against {} pairs in {seconds_direct:.3} s",
                w.cells, w.pairs, direct.coupling_work.pairs
            );
            assert!(phi_err < 1e-3, "{phi_err:.3e}");
            assert!(net_t < 1e-3, "{net_t:.3e}");
            p99s.push((gas_p99, star_p99, w));
        }
        // Pairs inside the gas's kernels stay pairs (the gas's supports at the cluster's
        // centre hold about 100 stars), so the gain at 20000 gas particles is modest.
        let w = p99s[0].2;
        assert!(
            (w.cells + w.pairs) * 5 < direct.coupling_work.pairs * 2,
            "{w:?} against {}",
            direct.coupling_work.pairs
        );
        let (gas, star, _) = p99s[0];
        assert!(
            gas <= 2e-3 && star <= 2e-3,
            "theta 0.5: {gas:.3e} {star:.3e}"
        );
        for (gas, star, _) in &p99s[1..] {
            assert!(
                *gas < 0.5 * p99s[0].0 && *star < 0.5 * p99s[0].1,
                "{p99s:?}"
            );
        }
    }
}
