//! Rheology against independent formulas: Eq. (3.2) by indices, the
//! simple-shear components of docs/model.md Sec. 4.3, and the steady inversion vs the pressure closure.

use nalgebra::Matrix3;
use orientation::SymTensor;
use rheology::*;
use std::f64::consts::FRAC_1_SQRT_2;

struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn orientation(&mut self) -> SymTensor {
        let m = Matrix3::from_fn(|_, _| self.uniform());
        let a = m * m.transpose();
        SymTensor::from_matrix(&(a / a.trace()))
    }
    /// A random traceless symmetric rate of deformation (incompressible flow).
    fn rate(&mut self) -> Matrix3<f64> {
        let m = Matrix3::from_fn(|_, _| self.uniform());
        let d = (m + m.transpose()) * 0.5;
        d - Matrix3::identity() * (d.trace() / 3.0)
    }
}

fn paper_rheology() -> ShearRheology {
    ShearRheology {
        friction: Friction::Power(PowerLaw {
            mu_s: 0.1,
            mu_1: 100.0,
            beta: 1.0,
        }),
        anisotropy: Anisotropy {
            phi: 1.0,
            eta: -0.9,
        },
        diameter: 1.9e-3,
        solid_density: 2500.0,
    }
}

#[test]
fn stress_matches_eq_3_2_written_by_indices() {
    let mut rng = Rng(21);
    for _ in 0..100 {
        let (a, d) = (rng.orientation(), rng.rate());
        let (p, mu) = (1.0 + rng.uniform().abs(), 0.3 + 0.2 * rng.uniform());
        let an = Anisotropy {
            phi: 1.2,
            eta: -0.9,
        };
        let s = stress(p, mu, &an, &d, &a);
        let am = a.to_matrix();
        let mag = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| d[(i, j)].powi(2))
            .sum::<f64>()
            .sqrt();
        let db = d / mag;
        let mut db_a = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                db_a += db[(i, j)] * am[(i, j)];
            }
        }
        let reference = Matrix3::from_fn(|i, j| {
            let delta = if i == j { 1.0 } else { 0.0 };
            let mut ad = 0.0;
            for k in 0..3 {
                ad += am[(i, k)] * db[(k, j)] + db[(i, k)] * am[(k, j)];
            }
            -p * delta + p * mu * an.phi * (db[(i, j)] + an.eta * (ad - 2.0 / 3.0 * db_a * delta))
        });
        assert!((s - reference).amax() < 1e-13);
        // For traceless D the anisotropic part is traceless: tr σ = −3p.
        assert!((s.trace() + 3.0 * p).abs() < 1e-12);
    }
}

#[test]
fn simple_shear_components_match_model_section_4() {
    let mut rng = Rng(22);
    let r = paper_rheology();
    for _ in 0..50 {
        let a = rng.orientation();
        let vp = 2.0;
        let mut d = Matrix3::zeros();
        d[(0, 1)] = vp / 2.0;
        d[(1, 0)] = vp / 2.0;
        let (p, mu) = (3.0, 0.4);
        let s = stress(p, mu, &r.anisotropy, &d, &a);
        let (phi, eta, dxy) = (1.0, -0.9, FRAC_1_SQRT_2);
        let sxy = p * mu * phi * dxy * (1.0 + eta * (a.get(0, 0) + a.get(1, 1)));
        let syy = -p + p * mu * phi * eta * dxy * (2.0 / 3.0) * a.get(0, 1);
        let szz = -p - p * mu * phi * eta * dxy * (4.0 / 3.0) * a.get(0, 1);
        assert!((s[(0, 1)] - sxy).abs() < 1e-14);
        assert!((s[(1, 1)] - syy).abs() < 1e-14 && (s[(0, 0)] - syy).abs() < 1e-14);
        assert!((s[(2, 2)] - szz).abs() < 1e-14);
        // The factors used by the solvers give the same components.
        let (sf, _) = r.shear_factor(dxy, &a);
        let (c, _) = r.normal_factor(dxy, &a);
        assert!((p * mu * sf - sxy).abs() < 1e-14);
        assert!((-p * (1.0 - mu * c) - syy).abs() < 1e-14);
    }
}

#[test]
fn friction_laws_invert_and_differentiate() {
    let laws = [
        Friction::Power(PowerLaw {
            mu_s: 0.1,
            mu_1: 100.0,
            beta: 1.0,
        }),
        Friction::Power(PowerLaw {
            mu_s: 0.38,
            mu_1: 0.6,
            beta: 0.7,
        }),
        Friction::Jop(JopLaw {
            mu_s: 0.38,
            mu_2: 0.64,
            i_0: 0.279,
        }),
    ];
    for law in laws {
        for i in [1e-4, 1e-2, 0.3, 2.0] {
            let mu = law.friction(i);
            let (back, di) = law.inertia_number(mu).expect("inside the window");
            assert!(
                (back - i).abs() < 1e-12 * i.max(1.0),
                "{law:?}: {back} vs {i}"
            );
            let h = 1e-4 * i;
            let fd = (law.friction(i + h) - law.friction(i - h)) / (2.0 * h);
            assert!(
                (law.friction_slope(i) - fd).abs() < 1e-6 * fd.abs(),
                "{law:?} at I = {i}"
            );
            assert!((di * law.friction_slope(i) - 1.0).abs() < 1e-9);
        }
        assert!(law.inertia_number(law.static_friction()).is_none());
    }
    let jop = Friction::Jop(JopLaw {
        mu_s: 0.38,
        mu_2: 0.64,
        i_0: 0.279,
    });
    assert!(jop.inertia_number(0.64).is_none());
}

/// The steady state at a height, fed back into the general stress, balances
/// the slope (σ_xy/−σ_yy = tan γ) and the overburden (−σ_yy = N); and the
/// transient's pressure closure returns the same pressure from the rate.
#[test]
fn steady_inversion_balances_the_slope_and_agrees_with_the_pressure_closure() {
    let mut rng = Rng(23);
    let laws = [
        Friction::Power(PowerLaw {
            mu_s: 0.1,
            mu_1: 100.0,
            beta: 1.0,
        }),
        Friction::Power(PowerLaw {
            mu_s: 0.1,
            mu_1: 2.0,
            beta: 1.5,
        }),
        Friction::Jop(JopLaw {
            mu_s: 0.1,
            mu_2: 3.0,
            i_0: 0.3,
        }),
    ];
    for friction in laws {
        // With η = −0.3 any admissible A demands μ ≤ tan 30°/(0.7/√2) = 1.17 < μ_2.
        let anisotropy = Anisotropy {
            phi: 1.0,
            eta: -0.3,
        };
        let r = ShearRheology {
            friction,
            anisotropy,
            ..paper_rheology()
        };
        for _ in 0..30 {
            let a = rng.orientation();
            let (tan, load) = (30f64.to_radians().tan(), 50.0 * (1.0 + rng.uniform()));
            let s = r.steady_shear(tan, load, &a).expect("flows at 30°");
            let mut d = Matrix3::zeros();
            d[(0, 1)] = s.rate / 2f64.sqrt();
            d[(1, 0)] = d[(0, 1)];
            let i = inertia_number(rate_magnitude(&d), r.diameter, s.pressure, r.solid_density);
            assert!((i - s.inertia_number).abs() < 1e-12 * i);
            let sigma = stress(s.pressure, friction.friction(i), &r.anisotropy, &d, &a);
            assert!((-sigma[(1, 1)] - load).abs() < 1e-10 * load);
            assert!((sigma[(0, 1)] / -sigma[(1, 1)] - tan).abs() < 1e-12);
            let (c, _) = r.normal_factor(FRAC_1_SQRT_2, &a);
            let closure = r
                .pressure_closure(load, s.rate, c)
                .expect("closure has a root");
            assert!(
                (closure.pressure - s.pressure).abs() < 1e-10 * s.pressure,
                "{friction:?}"
            );
        }
    }
}

#[test]
fn analytic_gradients_match_finite_differences() {
    let mut rng = Rng(24);
    let laws = [
        Friction::Power(PowerLaw {
            mu_s: 0.1,
            mu_1: 100.0,
            beta: 1.0,
        }),
        Friction::Power(PowerLaw {
            mu_s: 0.1,
            mu_1: 2.0,
            beta: 1.5,
        }),
    ];
    for friction in laws {
        let r = ShearRheology {
            friction,
            ..paper_rheology()
        };
        let a = rng.orientation();
        let (tan, load) = (0.577, 80.0);
        let s = r.steady_shear(tan, load, &a).unwrap();
        for k in [0usize, 1, 3] {
            let h = 1e-7;
            let mut ap = a;
            let mut am = a;
            ap.0[k] += h;
            am.0[k] -= h;
            let (sp, sm) = (
                r.steady_shear(tan, load, &ap).unwrap(),
                r.steady_shear(tan, load, &am).unwrap(),
            );
            let fd_rate = (sp.rate - sm.rate) / (2.0 * h);
            let fd_p = (sp.pressure - sm.pressure) / (2.0 * h);
            assert!((s.rate_gradient[k] - fd_rate).abs() < 1e-6 * s.rate.max(1.0));
            assert!((s.pressure_gradient[k] - fd_p).abs() < 1e-6 * s.pressure);
        }
        let c = -0.05;
        let cl = r.pressure_closure(load, s.rate, c).unwrap();
        let h = 1e-6;
        let dr = (r.pressure_closure(load, s.rate + h, c).unwrap().pressure
            - r.pressure_closure(load, s.rate - h, c).unwrap().pressure)
            / (2.0 * h);
        let dc = (r.pressure_closure(load, s.rate, c + h).unwrap().pressure
            - r.pressure_closure(load, s.rate, c - h).unwrap().pressure)
            / (2.0 * h);
        assert!(
            (cl.d_rate - dr).abs() < 1e-5 * dr.abs().max(1.0),
            "{} vs {dr}",
            cl.d_rate
        );
        assert!((cl.d_normal_factor - dc).abs() < 1e-5 * dc.abs().max(1.0));
    }
}

#[test]
fn gentle_slopes_are_static_and_steep_slopes_run_away() {
    let r = paper_rheology();
    let a = SymTensor::isotropic();
    // Isotropic grains with η = −0.9 demand μ = tan γ / (0.4/√2): static below
    // tan γ = 0.1 · 0.4/√2, i.e. γ < 1.62°.
    let threshold = (0.1f64 * 0.4 / 2f64.sqrt()).atan().to_degrees();
    assert!(r
        .steady_friction((threshold + 0.01).to_radians().tan(), &a)
        .is_ok());
    assert!(matches!(
        r.steady_friction((threshold - 0.01).to_radians().tan(), &a),
        Err(ShearDiagnosis::Static { .. })
    ));
    // With η = −0.9 the shear factor at A_xx + A_yy > 1/0.9 is non-positive.
    let aligned = SymTensor::from_components([0.7, 0.45, -0.15, 0.0, 0.0, 0.0]);
    assert!(matches!(
        r.steady_friction(0.5, &aligned),
        Err(ShearDiagnosis::Runaway {
            reason: RunawayReason::ShearDenominator(_)
        })
    ));
    let jop = ShearRheology {
        friction: Friction::Jop(JopLaw {
            mu_s: 0.1,
            mu_2: 0.5,
            i_0: 0.3,
        }),
        ..r
    };
    assert!(matches!(
        jop.steady_friction(60f64.to_radians().tan(), &a),
        Err(ShearDiagnosis::Runaway {
            reason: RunawayReason::BeyondLimitingFriction { .. }
        })
    ));
}

/// The closed-form closure of the linear law (β = 1) solves its defining
/// equation `q²(1 − μ(I) c) = N`, `I = K/q`, to round-off for either sign of
/// `b = μ_1 K c`, also where `|b| ≫ sqrt(N)` (thin overburden at a fast
/// face), where the textbook root `(b + sqrt(b² + 4aN))/2a` loses digits
/// for `b < 0` to cancellation.
#[test]
fn linear_law_closure_solves_its_equation_for_either_sign_of_c() {
    let r = paper_rheology();
    let k_per_rate = r.diameter * r.solid_density.sqrt();
    for c in [-0.3, -0.05, -1e-6, 0.0, 1e-6, 0.05, 0.3] {
        for load in [1e-9, 1e-3, 1.0, 80.0] {
            for rate in [1e-5, 1.0, 100.0] {
                let cl = r.pressure_closure(load, rate, c).expect("a root");
                let q = cl.sqrt_pressure;
                let k = rate * k_per_rate;
                let di = (cl.inertia_number - k / q).abs() / (k / q);
                assert!(
                    di <= 1e-15,
                    "c {c}, N {load}, rate {rate}: I off K/q by {di:e}"
                );
                let mu = r.friction.friction(cl.inertia_number);
                assert!((cl.friction - mu).abs() <= 1e-16 * mu);
                // The terms of the equation, not just its value, set the scale.
                let residual = q * q * (1.0 - mu * c) - load;
                let scale = q * q * (1.0 + (mu * c).abs()) + load;
                assert!(
                    residual.abs() <= 4e-16 * scale,
                    "c {c}, N {load}, rate {rate}: residual {residual:e} of {scale:e}"
                );
                assert!((cl.pressure - q * q).abs() <= 2e-16 * q * q);
            }
        }
    }
}

/// The reflection `y → −y` (docs/model.md Sec. 12.3): at a negative stress
/// ratio the steady inversion is the reflected problem's, and its answer
/// satisfies the full stress (3.2) with the shear reversed: for a
/// reflected-and-negated problem `(−tan, R A)` the rate, pressure, friction
/// and inertia number are those of `(tan, A)`, `v'` changes sign, and the
/// gradients are the reflected ones (checked against finite differences at
/// the negative ratio, and against the tensor stress of Eq. (3.2) built with
/// `D = v'/2 (e_x e_y + e_y e_x)`, which knows nothing of the reflection).
#[test]
fn a_negative_stress_ratio_is_the_reflected_problem() {
    let mut rng = Rng(77);
    let r = paper_rheology();
    for _ in 0..20 {
        let a = rng.orientation();
        let (tan, load) = (0.3 + 0.3 * rng.uniform(), 50.0 * (1.0 + rng.uniform()));
        let pos = r.steady_shear(tan, load, &a).expect("flows");
        let neg = r.steady_shear(-tan, load, &a.reflected_y()).expect("flows");
        assert_eq!(pos.direction, 1.0);
        assert_eq!(neg.direction, -1.0);
        assert_eq!(neg.rate, pos.rate);
        assert_eq!(neg.pressure, pos.pressure);
        assert_eq!(neg.friction, pos.friction);
        assert_eq!(neg.shear_rate(), -pos.shear_rate());
        // The tensor stress of the reversed shear at the reflected A.
        let ar = a.reflected_y();
        let mut d = Matrix3::zeros();
        d[(0, 1)] = 0.5 * neg.shear_rate();
        d[(1, 0)] = d[(0, 1)];
        let sigma = stress(neg.pressure, neg.friction, &r.anisotropy, &d, &ar);
        assert!((-sigma[(1, 1)] - load).abs() < 1e-10 * load);
        assert!((sigma[(0, 1)] / -sigma[(1, 1)] + tan).abs() < 1e-12);
        // Gradients at the negative ratio by central differences.
        for k in 0..6 {
            let h = 1e-7;
            let (mut ap, mut am) = (ar, ar);
            ap.0[k] += h;
            am.0[k] -= h;
            let (sp, sm) = (
                r.steady_shear(-tan, load, &ap).unwrap(),
                r.steady_shear(-tan, load, &am).unwrap(),
            );
            let fd_rate = (sp.rate - sm.rate) / (2.0 * h);
            let fd_p = (sp.pressure - sm.pressure) / (2.0 * h);
            assert!((neg.rate_gradient[k] - fd_rate).abs() < 1e-6 * neg.rate.max(1.0));
            assert!((neg.pressure_gradient[k] - fd_p).abs() < 1e-6 * neg.pressure);
        }
    }
}

#[test]
fn the_closure_without_derivatives_gives_the_same_values() {
    // A right-hand side takes the closure without its derivatives: the same
    // pressure, friction, root and inertia number, bit for bit, for every
    // law (the closed form of β = 1 and the Newton iteration of the others),
    // for both signs of c and at zero load; the derivatives are NaN.
    let laws = [
        paper_rheology().friction,
        Friction::Power(PowerLaw {
            mu_s: 0.3,
            mu_1: 0.8,
            beta: 0.5,
        }),
        Friction::Jop(JopLaw {
            mu_s: 0.38,
            mu_2: 0.64,
            i_0: 0.28,
        }),
    ];
    let mut rng = Rng(23);
    for friction in laws {
        let r = ShearRheology {
            friction,
            ..paper_rheology()
        };
        for _ in 0..200 {
            let load = 100.0 * (1.0 + rng.uniform());
            let k = 0.05 * (1.0 + rng.uniform());
            let c = 0.5 * rng.uniform();
            let full = r.pressure_closure_of_inertia_rate(load, k, c).unwrap();
            let values = r
                .pressure_closure_values_of_inertia_rate(load, k, c)
                .unwrap();
            for (x, y) in [
                (full.pressure, values.pressure),
                (full.friction, values.friction),
                (full.sqrt_pressure, values.sqrt_pressure),
                (full.inertia_number, values.inertia_number),
            ] {
                assert_eq!(
                    x.to_bits(),
                    y.to_bits(),
                    "{friction:?}, N {load}, K {k}, c {c}"
                );
            }
            assert!(full.d_rate.is_finite() && values.d_rate.is_nan());
            assert!(values.d_normal_factor.is_nan());
        }
        let zero = r
            .pressure_closure_values_of_inertia_rate(0.0, 0.01, 0.1)
            .unwrap();
        assert_eq!(zero.pressure, 0.0);
        assert!(zero.d_rate.is_nan() && zero.d_normal_factor.is_nan());
        let zero = r.pressure_closure_of_inertia_rate(0.0, 0.01, 0.1).unwrap();
        assert_eq!((zero.d_rate, zero.d_normal_factor), (0.0, 0.0));
    }
}
