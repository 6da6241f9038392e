//! `viscosity.switch`: how each particle's alpha is set. The per-particle hooks a scheme calls
//! from `finish_density` and `evolve_switch`; the formulas live one per file
//! (`balsara`, `morris_monaghan`, `cullen_dehnen`).

use serde::{Deserialize, Serialize};

use super::{Params, balsara, cullen_dehnen, morris_monaghan, velocity_gradient};
use crate::hydro::DensitySums;
use crate::particles::Particles;

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum SwitchKind {
    /// Constant alpha = `viscosity.alpha` for every particle.
    #[default]
    None,
    /// alpha_i = `viscosity.alpha` f_i with the Balsara (1995) factor f_i.
    Balsara,
    /// Time-dependent alpha in [alpha_min, alpha_max] (Morris & Monaghan 1997, source of
    /// Rosswog et al. 2000).
    MorrisMonaghan,
    /// Time-dependent alpha driven by -d(div v)/dt (Cullen & Dehnen 2010).
    CullenDehnen,
}

/// The switch of a run with its constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Switch {
    pub kind: SwitchKind,
    pub alpha: f64,
    pub alpha_min: f64,
    pub alpha_max: f64,
    /// l of tau = h / (l c) (Morris & Monaghan).
    pub mm_decay: f64,
    /// l of tau = h / (2 l v_sig) (Cullen & Dehnen).
    pub cd_decay: f64,
}

impl Switch {
    pub fn new(p: &Params) -> Self {
        Self {
            kind: p.switch,
            alpha: p.alpha,
            alpha_min: p.alpha_min,
            alpha_max: p.alpha_max,
            mm_decay: p.mm_decay,
            cd_decay: p.cd_decay,
        }
    }

    /// Whether the switch needs the corrected velocity gradient from the density loop.
    pub fn needs_gradient(&self) -> bool {
        matches!(self.kind, SwitchKind::Balsara | SwitchKind::CullenDehnen)
    }

    /// After the density loop: stores |curl v| and the corrected div v (when the gradient is
    /// computed), sets the Balsara alpha, and the Cullen & Dehnen limiter.
    pub fn finish_density<const D: usize>(
        &self,
        p: &mut Particles<D>,
        i: usize,
        s: &DensitySums<D>,
    ) {
        if !self.needs_gradient() {
            return;
        }
        let Some(g) = velocity_gradient::gradient(s) else {
            // Too few neighbours to invert the correction matrix: keep the plain div v,
            // count the curl as zero.
            p.visc.curl_v[i] = 0.0;
            if self.kind == SwitchKind::Balsara {
                p.visc.alpha[i] = self.alpha;
            }
            return;
        };
        let k = velocity_gradient::kinematics(&g);
        p.div_v[i] = k.div;
        p.visc.curl_v[i] = k.curl;
        match self.kind {
            SwitchKind::Balsara => {
                p.visc.alpha[i] =
                    self.alpha * balsara::factor(k.div, k.curl, p.sound_speed[i], s.h);
            }
            SwitchKind::CullenDehnen => {
                let r = s.sign_div_rho / s.rho;
                p.visc.shock_limiter[i] = cullen_dehnen::limiter(k.div, r, k.shear2);
            }
            _ => {}
        }
    }

    /// After particle `i`'s step `dt` (forces, div v and signal velocities at the step's end);
    /// `support` is the kernel's support radius in units of h.
    pub fn evolve<const D: usize>(&self, p: &mut Particles<D>, i: usize, dt: f64, support: f64) {
        match self.kind {
            SwitchKind::None | SwitchKind::Balsara => {}
            SwitchKind::MorrisMonaghan => {
                p.visc.alpha[i] = morris_monaghan::step(
                    p.visc.alpha[i],
                    p.div_v[i],
                    p.h[i],
                    p.sound_speed[i],
                    dt,
                    self.mm_decay,
                    self.alpha_min,
                    self.alpha_max,
                );
            }
            SwitchKind::CullenDehnen => {
                let prev = p.visc.div_v_prev[i];
                let rate = if prev.is_finite() && dt > 0.0 {
                    (p.div_v[i] - prev) / dt
                } else {
                    0.0
                };
                p.visc.div_v_dt[i] = rate;
                p.visc.div_v_prev[i] = p.div_v[i];
                let a = p.visc.shock_limiter[i] * (-rate).max(0.0);
                // Before the first force loop there is no signal velocity yet: c_i.
                let v_sig = if p.v_signal[i] > 0.0 {
                    0.5 * p.v_signal[i]
                } else {
                    p.sound_speed[i]
                };
                // CD10's h is the kernel's support radius.
                let radius = support * p.h[i];
                let loc = cullen_dehnen::alpha_loc(self.alpha_max, radius, a, v_sig);
                p.visc.alpha[i] = cullen_dehnen::step(
                    p.visc.alpha[i],
                    loc,
                    radius,
                    v_sig,
                    dt,
                    self.cd_decay,
                    self.alpha_min,
                );
            }
        }
    }
}
