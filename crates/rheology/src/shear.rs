//! The anisotropic rheology in the simple shear `v = v(y) i` of the incline
//! (docs/model.md Secs. 4–5): the stress components, the steady inversion
//! `μ(tan γ, A)` and the pressure closure.
//!
//! With `D̄_xy` the shear direction (`1/√2` for `v' > 0`), Eq. (3.2) gives
//! `σ_xy = p μ S(A)`, `S = φ D̄_xy [1 + η (A_xx + A_yy)]`, and
//! `σ_yy = −p (1 − μ c(A))`, `c = φ η D̄_xy (2/3) A_xy`.

use crate::friction::{Friction, FrictionLaw};
use crate::stress::Anisotropy;
use orientation::{reflect_y, Sym6, SymTensor};
use std::f64::consts::{FRAC_1_SQRT_2, SQRT_2};

/// Why no steady flowing state exists at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShearDiagnosis {
    /// The friction the slope demands is at or below the static friction: the
    /// material does not flow there.
    Static {
        /// Friction demanded by the slope.
        friction: f64,
        /// Static friction `μ_s`.
        static_friction: f64,
    },
    /// The friction cannot balance gravity (the demanded friction is at or
    /// beyond what the law or the anisotropy can deliver): the layer accelerates.
    Runaway {
        /// The denominator or bound that failed, for the message.
        reason: RunawayReason,
    },
}

/// Which condition for a steady state failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RunawayReason {
    /// `S(A) + tan γ · c(A) ≤ 0`: no positive friction balances the slope.
    ShearDenominator(f64),
    /// `1 − μ c ≤ 0`: the normal stress cannot be carried by a positive pressure.
    NormalDenominator(f64),
    /// The demanded friction reaches the law's limiting friction.
    BeyondLimitingFriction {
        /// Demanded friction.
        friction: f64,
        /// Limiting friction of the law.
        limit: f64,
    },
}

impl std::fmt::Display for ShearDiagnosis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ShearDiagnosis::Static {
                friction,
                static_friction,
            } => write!(
                f,
                "the slope demands friction {friction:.6} but the static friction is \
                 {static_friction:.6}: the layer is static there"
            ),
            ShearDiagnosis::Runaway { reason } => match reason {
                RunawayReason::ShearDenominator(d) => write!(
                    f,
                    "no friction balances gravity (S + tan γ·c = {d:.3e} ≤ 0): \
                     the layer accelerates, no steady state exists"
                ),
                RunawayReason::NormalDenominator(d) => write!(
                    f,
                    "the normal stress needs a negative pressure (1 − μc = {d:.3e} ≤ 0): \
                     no steady state exists"
                ),
                RunawayReason::BeyondLimitingFriction { friction, limit } => write!(
                    f,
                    "the slope demands friction {friction:.6}, beyond the law's limit \
                     {limit:.6}: the layer accelerates, no steady state exists"
                ),
            },
        }
    }
}

impl std::error::Error for ShearDiagnosis {}

/// The steady shear at one height: docs/model.md Sec. 5.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyShear {
    /// Friction `μ` demanded by the slope.
    pub friction: f64,
    /// Inertia number `I`.
    pub inertia_number: f64,
    /// Pressure `p` (Pa).
    pub pressure: f64,
    /// `|D| = D'` (1/s); the shear rate is `v' = √2 |D|`.
    pub rate: f64,
    /// `∂|D|/∂A` over the six components.
    pub rate_gradient: Sym6,
    /// `∂p/∂A` over the six components.
    pub pressure_gradient: Sym6,
    /// The shear direction, the sign of `v'` and of the stress ratio: `+1`
    /// or `−1` (docs/model.md Sec. 12.3, the reflection `y → −y`).
    pub direction: f64,
}

impl SteadyShear {
    /// The signed shear rate `v' = ±√2 |D|` (1/s).
    pub fn shear_rate(&self) -> f64 {
        self.direction * SQRT_2 * self.rate
    }
}

/// The solution of the pressure closure at one height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureClosure {
    /// Pressure `p` (Pa).
    pub pressure: f64,
    /// Friction `μ(I(p))`.
    pub friction: f64,
    /// `∂p/∂|D|` (Pa·s); NaN from
    /// [`ShearRheology::pressure_closure_values_of_inertia_rate`].
    pub d_rate: f64,
    /// `∂p/∂c` (Pa); NaN from
    /// [`ShearRheology::pressure_closure_values_of_inertia_rate`].
    pub d_normal_factor: f64,
    /// `sqrt(p)` (Pa^½), the closure's own unknown.
    pub sqrt_pressure: f64,
    /// The inertia number at the root, `I = |D| d sqrt(ρ_s/p)` (∞ at `p = 0`).
    pub inertia_number: f64,
}

/// The rheology of a grain assembly in simple shear.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearRheology {
    /// The friction law.
    pub friction: Friction,
    /// Anisotropy coefficients.
    pub anisotropy: Anisotropy,
    /// Grain diameter `d` (m).
    pub diameter: f64,
    /// Solid density `ρ_s` (kg/m³).
    pub solid_density: f64,
}

const XX: usize = 0;
const YY: usize = 1;
const XY: usize = 3;

impl ShearRheology {
    /// `S(A) = φ D̄_xy [1 + η (A_xx + A_yy)]` and its gradient, so that `σ_xy = p μ S`.
    #[inline]
    pub fn shear_factor(&self, dbar_xy: f64, a: &SymTensor) -> (f64, Sym6) {
        let Anisotropy { phi, eta } = self.anisotropy;
        let s = phi * dbar_xy * (1.0 + eta * (a.0[XX] + a.0[YY]));
        let mut g = Sym6::zeros();
        g[XX] = phi * dbar_xy * eta;
        g[YY] = g[XX];
        (s, g)
    }

    /// `c(A) = φ η D̄_xy (2/3) A_xy` and its gradient, so that `σ_yy = −p (1 − μ c)`.
    #[inline]
    pub fn normal_factor(&self, dbar_xy: f64, a: &SymTensor) -> (f64, Sym6) {
        let Anisotropy { phi, eta } = self.anisotropy;
        let k = phi * eta * dbar_xy * (2.0 / 3.0);
        let mut g = Sym6::zeros();
        g[XY] = k;
        (k * a.0[XY], g)
    }

    /// The stress ratio `|σ_xy|/(−σ_yy)` at which the friction demanded at
    /// orientation `a` (for `v' > 0`) is the static friction, the edge of a
    /// static zone (docs/model.md Eq. (12.7)): from `μ_s = t/(S + t c)`,
    /// `t_c = μ_s S/(1 − μ_s c)`; `None` if no positive ratio yields there.
    pub fn yield_stress_ratio(&self, a: &SymTensor) -> Option<f64> {
        let (s, _) = self.shear_factor(FRAC_1_SQRT_2, a);
        let (c, _) = self.normal_factor(FRAC_1_SQRT_2, a);
        let mu_s = self.friction.static_friction();
        let t = mu_s * s / (1.0 - mu_s * c);
        (t > 0.0 && t.is_finite() && 1.0 - mu_s * c > 0.0).then_some(t)
    }

    /// Steady inversion (docs/model.md Sec. 5): the friction that balances the slope,
    /// `μ = tan γ / (S + tan γ · c)` with `D̄_xy = 1/√2`, and `∂μ/∂A`;
    /// also `c` and `∂c/∂A`. A diagnosis where no flowing steady state exists.
    pub fn steady_friction(
        &self,
        tan_slope: f64,
        a: &SymTensor,
    ) -> Result<(f64, Sym6, f64, Sym6), ShearDiagnosis> {
        let (s, ds) = self.shear_factor(FRAC_1_SQRT_2, a);
        let (c, dc) = self.normal_factor(FRAC_1_SQRT_2, a);
        let den = s + tan_slope * c;
        if den <= 0.0 || den.is_nan() {
            return Err(ShearDiagnosis::Runaway {
                reason: RunawayReason::ShearDenominator(den),
            });
        }
        let mu = tan_slope / den;
        let dmu = -(ds + dc * tan_slope) * (mu / den);
        let mu_s = self.friction.static_friction();
        if mu <= mu_s {
            return Err(ShearDiagnosis::Static {
                friction: mu,
                static_friction: mu_s,
            });
        }
        let limit = self.friction.limiting_friction();
        if mu >= limit {
            return Err(ShearDiagnosis::Runaway {
                reason: RunawayReason::BeyondLimitingFriction {
                    friction: mu,
                    limit,
                },
            });
        }
        let normal_den = 1.0 - mu * c;
        if normal_den <= 0.0 || normal_den.is_nan() {
            return Err(ShearDiagnosis::Runaway {
                reason: RunawayReason::NormalDenominator(normal_den),
            });
        }
        Ok((mu, dmu, c, dc))
    }

    /// The steady shear at a height where the overburden is `normal_load =
    /// ρ g cos γ (h − y)` (Pa) and the stress ratio `σ_xy/(−σ_yy)` is
    /// `tan_slope`: `p = N/(1 − μc)`, `I = μ⁻¹(μ)`, `|D| = I sqrt(p/ρ_s)/d`,
    /// with gradients in `A`.
    ///
    /// A negative stress ratio (the upper half of a chute, docs/model.md
    /// Sec. 12.3) is the mirror image of a positive one under `y → −y`, which
    /// maps `(σ_xy, A_xy, v') → (−σ_xy, −A_xy, −v')`: the inversion runs at
    /// `−tan_slope` with the reflected `A`, and the answer is reflected back
    /// (`|D|`, `p`, `μ`, `I` unchanged, the gradients' `xy` and `yz`
    /// components and the direction negated). This is the one place the
    /// steady inversion meets a sign.
    pub fn steady_shear(
        &self,
        tan_slope: f64,
        normal_load: f64,
        a: &SymTensor,
    ) -> Result<SteadyShear, ShearDiagnosis> {
        if tan_slope < 0.0 {
            let mirror = self.positive_steady_shear(-tan_slope, normal_load, &a.reflected_y())?;
            return Ok(SteadyShear {
                rate_gradient: reflect_y(&mirror.rate_gradient),
                pressure_gradient: reflect_y(&mirror.pressure_gradient),
                direction: -1.0,
                ..mirror
            });
        }
        self.positive_steady_shear(tan_slope, normal_load, a)
    }

    /// [`ShearRheology::steady_shear`] for a stress ratio `≥ 0`.
    fn positive_steady_shear(
        &self,
        tan_slope: f64,
        normal_load: f64,
        a: &SymTensor,
    ) -> Result<SteadyShear, ShearDiagnosis> {
        let (mu, dmu, c, dc) = self.steady_friction(tan_slope, a)?;
        let (i, di_dmu) = self
            .friction
            .inertia_number(mu)
            .expect("μ checked to lie inside the law's window");
        let nd = 1.0 - mu * c;
        let p = normal_load / nd;
        let dp = (dmu * c + dc * mu) * (normal_load / (nd * nd));
        let root = (p / self.solid_density).sqrt();
        let rate = i * root / self.diameter;
        let rate_gradient = if p > 0.0 {
            dmu * (di_dmu * root / self.diameter)
                + dp * (i / (2.0 * self.diameter * (p * self.solid_density).sqrt()))
        } else {
            Sym6::zeros()
        };
        Ok(SteadyShear {
            friction: mu,
            inertia_number: i,
            pressure: p,
            rate,
            rate_gradient,
            pressure_gradient: dp,
            direction: 1.0,
        })
    }

    /// The pressure closure (docs/model.md Sec. 5): the positive root of
    /// `p [1 − μ(I(p)) c] = N` with `I = |D| d/sqrt(p/ρ_s)`, for the overburden
    /// `N` (Pa), the rate `|D|` (1/s) and the normal factor `c`. In `q = sqrt(p)`
    /// it is a quadratic for the power law with `β = 1` (solved in closed
    /// form); otherwise a scalar Newton iteration.
    #[inline]
    pub fn pressure_closure(
        &self,
        normal_load: f64,
        rate: f64,
        c: f64,
    ) -> Result<PressureClosure, ShearDiagnosis> {
        self.pressure_closure_of_inertia_rate(normal_load, rate * self.inertia_scale(), c)
    }

    /// `d sqrt(ρ_s)` (kg^½ m^-½): the inertia number is `I = K/sqrt(p)` with
    /// `K = |D| d sqrt(ρ_s)`.
    #[inline]
    pub fn inertia_scale(&self) -> f64 {
        self.diameter * self.solid_density.sqrt()
    }

    /// [`ShearRheology::pressure_closure`] for `K = |D|` ×
    /// [`ShearRheology::inertia_scale`] (Pa^½) instead of the rate, so that
    /// grid code with the scale at hand spares a square root per face.
    /// `d_rate` is still `∂p/∂|D|`.
    #[inline]
    pub fn pressure_closure_of_inertia_rate(
        &self,
        normal_load: f64,
        k: f64,
        c: f64,
    ) -> Result<PressureClosure, ShearDiagnosis> {
        self.pressure_closure_with::<true>(normal_load, k, c)
    }

    /// [`ShearRheology::pressure_closure_of_inertia_rate`] without the
    /// derivatives (their two divisions and a square root, which a
    /// right-hand side does not need): `d_rate` and `d_normal_factor` are
    /// NaN, the other fields the same numbers.
    #[inline(always)]
    pub fn pressure_closure_values_of_inertia_rate(
        &self,
        normal_load: f64,
        k: f64,
        c: f64,
    ) -> Result<PressureClosure, ShearDiagnosis> {
        self.pressure_closure_with::<false>(normal_load, k, c)
    }

    /// The closure, with its derivatives if `DERIVATIVES`.
    #[inline(always)]
    fn pressure_closure_with<const DERIVATIVES: bool>(
        &self,
        normal_load: f64,
        k: f64,
        c: f64,
    ) -> Result<PressureClosure, ShearDiagnosis> {
        let mu_s = self.friction.static_friction();
        if 1.0 - mu_s * c <= 0.0 || c.is_nan() {
            return Err(ShearDiagnosis::Runaway {
                reason: RunawayReason::NormalDenominator(1.0 - mu_s * c),
            });
        }
        if normal_load <= 0.0 {
            let d = if DERIVATIVES { 0.0 } else { f64::NAN };
            return Ok(PressureClosure {
                pressure: 0.0,
                friction: mu_s,
                d_rate: d,
                d_normal_factor: d,
                sqrt_pressure: 0.0,
                inertia_number: f64::INFINITY,
            });
        }
        // g(q) = q²(1 − μ(I) c) − N with I = K/q (given, where it is known
        // without the division), ∂g/∂q and μ(I).
        let g = |q: f64, i: f64| {
            let mu = self.friction.friction(i);
            let val = q * q * (1.0 - mu * c) - normal_load;
            let dq = 2.0 * q * (1.0 - mu * c) + k * self.friction.friction_slope(i) * c;
            (val, dq, mu)
        };
        // The root q = sqrt(p) and I = K/q.
        let (q, i) = match self.friction {
            Friction::Power(law) if law.beta == 1.0 => {
                closed_form_root(mu_s, law.mu_1, normal_load, k, c)
            }
            _ => {
                // Newton from the rate-independent root; g is increasing in q
                // where a steady root exists.
                let mut q = (normal_load / (1.0 - mu_s * c)).sqrt();
                let mut converged = false;
                for _ in 0..100 {
                    let (val, dq, _) = g(q, k / q);
                    if dq <= 0.0 || dq.is_nan() {
                        break;
                    }
                    let step = val / dq;
                    q = (q - step).max(0.5 * q);
                    if step.abs() <= 1e-14 * q {
                        converged = true;
                        break;
                    }
                }
                if !converged {
                    return Err(ShearDiagnosis::Runaway {
                        reason: RunawayReason::NormalDenominator(
                            1.0 - self.friction.friction(k / q) * c,
                        ),
                    });
                }
                (q, k / q)
            }
        };
        let (_, dgdq, mu) = g(q, i);
        let nd = 1.0 - mu * c;
        if nd <= 0.0 || dgdq <= 0.0 || nd.is_nan() || dgdq.is_nan() {
            return Err(ShearDiagnosis::Runaway {
                reason: RunawayReason::NormalDenominator(nd),
            });
        }
        // Implicit derivatives of g(q; K, c) = q²(1 − μ c) − N = 0.
        let (d_rate, d_normal_factor) = if DERIVATIVES {
            let dg_dk = -q * self.friction.friction_slope(i) * c;
            let dg_dc = -q * q * mu;
            (
                -2.0 * q * dg_dk / dgdq * self.inertia_scale(),
                -2.0 * q * dg_dc / dgdq,
            )
        } else {
            (f64::NAN, f64::NAN)
        };
        Ok(PressureClosure {
            pressure: q * q,
            friction: mu,
            d_rate,
            d_normal_factor,
            sqrt_pressure: q,
            inertia_number: i,
        })
    }
}

/// The root `(q, I)` of the pressure closure for the power law with `β = 1`
/// (`μ = μ_s + μ_1 I`), where `1 − μ_s c > 0` and `N > 0`:
/// `q²(1 − μ_s c) − μ_1 K c q − N = 0` for `q = sqrt(p)`, and `I = K/q`.
///
/// In the form without cancellation for either sign of `b = μ_1 K c`, with
/// one division for both `q` and `I` (grid code evaluates this at every
/// face, and divisions are the costly part). With `a₂ = 1 − μ_s c` and
/// `t = sqrt(b² + 4 a₂ N) + |b|`: `q = t/(2 a₂)` and `I = 2 a₂ K/t` for
/// `b ≥ 0`, `q = 2N/t` and `I = K t/(2N)` for `b < 0`.
#[inline(always)]
fn closed_form_root(mu_s: f64, mu_1: f64, normal_load: f64, k: f64, c: f64) -> (f64, f64) {
    let a2 = 1.0 - mu_s * c;
    let b = mu_1 * k * c;
    let root = (b * b + 4.0 * a2 * normal_load).sqrt();
    let t = root + b.abs();
    let forward = b >= 0.0;
    let u = 1.0 / (t * if forward { a2 } else { normal_load });
    if forward {
        (0.5 * t * t * u, 2.0 * k * a2 * a2 * u)
    } else {
        (2.0 * normal_load * normal_load * u, 0.5 * k * t * t * u)
    }
}

#[cfg(test)]
mod tests {
    use super::closed_form_root;

    /// The two-branch form `closed_form_root` replaced (one division in
    /// each branch), written out again.
    fn two_branches(mu_s: f64, mu_1: f64, n: f64, k: f64, c: f64) -> (f64, f64) {
        let a2 = 1.0 - mu_s * c;
        let b = mu_1 * k * c;
        let root = (b * b + 4.0 * a2 * n).sqrt();
        if b >= 0.0 {
            let t = b + root;
            let u = 1.0 / (t * a2);
            (0.5 * t * t * u, 2.0 * k * a2 * a2 * u)
        } else {
            let t = root - b;
            let u = 1.0 / (t * n);
            (2.0 * n * n * u, 0.5 * k * t * t * u)
        }
    }

    #[test]
    fn the_closed_form_root_is_the_two_branch_form_to_the_bit() {
        // Both signs of b = μ_1 K c, b = +0 (K = 0), b = −0 (K = 0, c < 0),
        // and a root that solves the quadratic.
        for (k, c) in [
            (0.03, 0.2),
            (0.03, -0.2),
            (0.0, 0.2),
            (0.0, -0.2),
            (2.0, -0.4),
        ] {
            let (mu_s, mu_1, n) = (0.1, 100.0, 80.0);
            let (q, i) = closed_form_root(mu_s, mu_1, n, k, c);
            let (q0, i0) = two_branches(mu_s, mu_1, n, k, c);
            assert_eq!(
                (q.to_bits(), i.to_bits()),
                (q0.to_bits(), i0.to_bits()),
                "K {k}, c {c}"
            );
            let g = q * q * (1.0 - mu_s * c) - mu_1 * k * c * q - n;
            assert!(g.abs() < 1e-12 * n, "K {k}, c {c}: g = {g}");
        }
    }
}
