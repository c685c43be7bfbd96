//! The face rheology: the kinematics of a face (`v'`, `|D|_ε`, `D̄_xy`),
//! its pressure closure and stress, and the stress derivatives of the
//! Jacobian (docs/model.md Sec. 6).

use super::{System, Work};
use model::LocatedDiagnosis;
use orientation::{Sym6, SymTensor};
use rheology::{FrictionLaw, ShearDiagnosis};

/// docs/model.md Sec. 6: the regularised rate `|D|_ε = sqrt(v'²/2 + ε²)` and the
/// direction `D̄_xy = v'/(2 |D|_ε)` of a face with shear `v'` (`eps2 = ε²`).
#[inline(always)]
fn rate_and_direction(shear: f64, eps2: f64) -> (f64, f64) {
    let rate = regularised_rate(shear, eps2);
    (rate, 0.5 * shear / rate)
}

/// `|D|_ε = sqrt(v'²/2 + ε²)` of a face with shear `v'` (`eps2 = ε²`).
#[inline(always)]
pub(super) fn regularised_rate(shear: f64, eps2: f64) -> f64 {
    (0.5 * shear * shear + eps2).sqrt()
}

/// Values at one face.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Face {
    /// `v'` (1/s).
    pub shear: f64,
    /// `|D|_ε` (1/s).
    pub rate: f64,
    /// `D̄_xy`.
    pub dbar: f64,
    /// `σ_xy` (Pa).
    pub stress: f64,
    /// Inertia number.
    pub inertia: f64,
    /// `∂σ/∂v'` (Pa·s).
    pub dstress_dshear: f64,
    /// `∂σ/∂A_f` (Pa).
    pub dstress_da: Sym6,
}

impl System<'_> {
    /// The face's shear `v'`, regularised rate `|D|_ε` and direction `D̄_xy`.
    pub(super) fn kinematics(&self, f: usize, v: &[f64]) -> Face {
        let s = match &self.annulus {
            Some(an) => an.shear(f, v[f], v[f + 1]),
            None => (v[f + 1] - v[f]) * self.problem.grid().inverse_widths()[f],
        };
        let (rate, dbar) = rate_and_direction(s, self.epsilon * self.epsilon);
        Face {
            shear: s,
            rate,
            dbar,
            ..Face::default()
        }
    }

    /// Face values (and, with `derivatives`, the stress derivatives).
    fn face(
        &self,
        f: usize,
        kinematics: (f64, f64, f64),
        a: &[SymTensor],
        load: f64,
        derivatives: bool,
    ) -> Result<Face, ShearDiagnosis> {
        let p = self.problem;
        let rheo = &p.rheology;
        let eps2 = self.epsilon * self.epsilon;
        let (s, r, dbar) = kinematics;
        let af = SymTensor((a[f].0 + a[f + 1].0) * 0.5);
        // S and c are linear in D̄_xy: evaluate at unit direction, scale after.
        let (s_unit, ds_unit) = rheo.shear_factor(1.0, &af);
        let (c_unit, dc_unit) = rheo.normal_factor(1.0, &af);
        let c = dbar * c_unit;
        let k_rate = self.k_rate;
        let big_k = r * k_rate;
        let closure = if derivatives {
            rheo.pressure_closure_of_inertia_rate(load, big_k, c)?
        } else {
            rheo.pressure_closure_values_of_inertia_rate(load, big_k, c)?
        };
        let (pr, mu) = (closure.pressure, closure.friction);
        let shear_factor = dbar * s_unit;
        let stress = pr * mu * shear_factor;
        let q = closure.sqrt_pressure;
        let inertia = closure.inertia_number;
        let mut face = Face {
            shear: s,
            rate: r,
            dbar,
            stress,
            inertia,
            dstress_dshear: 0.0,
            dstress_da: Sym6::zeros(),
        };
        if derivatives {
            // μ = μ(I), I = K/q, K = |D|_ε d sqrt(ρ_s), q = sqrt(p(|D|_ε, c)).
            let slope = rheo.friction.friction_slope(inertia);
            let dq_dr = closure.d_rate / (2.0 * q);
            let dq_dc = closure.d_normal_factor / (2.0 * q);
            let mu_r = slope * (k_rate / q - big_k / (q * q) * dq_dr);
            let mu_c = slope * (-big_k / (q * q) * dq_dc);
            let ds_r = (closure.d_rate * mu + pr * mu_r) * shear_factor;
            let ds_c = (closure.d_normal_factor * mu + pr * mu_c) * shear_factor;
            let ds_dbar = ds_c * c_unit + pr * mu * s_unit;
            // d|D|_ε/dv' = D̄_xy; dD̄_xy/dv' = ε²/(2 |D|_ε³).
            face.dstress_dshear = ds_r * dbar + ds_dbar * eps2 / (2.0 * r * r * r);
            face.dstress_da = dc_unit * (ds_c * dbar) + ds_unit * (pr * mu * dbar);
        }
        Ok(face)
    }

    /// Unpack `y` and evaluate all faces into `w` (not the orientation balance).
    pub(super) fn evaluate_faces(
        &self,
        y: &[f64],
        w: &mut Work,
        derivatives: bool,
    ) -> Result<(), LocatedDiagnosis> {
        let n = self.problem.grid().cells();
        self.layout.unpack(y, &mut w.v, &mut w.a);
        if !self.momentum {
            // Fixed faces, set at construction.
            return Ok(());
        }
        // The kinematics of every face first: a short loop of independent
        // divisions and square roots (vectorised), which the closure's
        // chain of them would otherwise hold up face after face.
        let eps2 = self.epsilon * self.epsilon;
        let inverse_widths = self.problem.grid().inverse_widths();
        for ((((pair, inv_w), shear), rate), dbar) in
            w.v.windows(2)
                .zip(inverse_widths)
                .zip(&mut w.shear)
                .zip(&mut w.rate)
                .zip(&mut w.dbar)
        {
            let s = (pair[1] - pair[0]) * inv_w;
            *shear = s;
            (*rate, *dbar) = rate_and_direction(s, eps2);
        }
        if let Some(an) = &self.annulus {
            // An annulus: v'_s = r_f (ω_{f+1} − ω_f)/Δ_f (Eq. 13.2) instead.
            for (f, pair) in w.v.windows(2).enumerate() {
                let s = an.shear(f, pair[0], pair[1]);
                w.shear[f] = s;
                (w.rate[f], w.dbar[f]) = rate_and_direction(s, eps2);
            }
        }
        let loads = self.loads.borrow();
        for f in 0..n {
            let kinematics = (w.shear[f], w.rate[f], w.dbar[f]);
            w.faces[f] = self
                .face(f, kinematics, &w.a, loads.face_load[f], derivatives)
                .map_err(|diagnosis| LocatedDiagnosis {
                    height: self.problem.grid().faces()[f],
                    diagnosis,
                })?;
        }
        Ok(())
    }
}
