//! Steady solver of the layer problem (docs/model.md Secs. 2–5), for the effects
//! the scene names ([`model::Physics`]).
//!
//! At steady state the velocity and pressure follow from the orientation
//! point by point (the steady inversion of [`rheology::ShearRheology`] at the
//! face's stress ratio, see [`model::Layer`]), so the coupled problem reduces
//! to the orientation BVP `0 = P(A, v'(A)) + ∂/∂y(α D'(A) ∂A/∂y)` with the
//! jump condition (2.18) at the walls. It is solved by Newton's method on all
//! six tensor components with the exact block-tridiagonal Jacobian (6×6
//! blocks), including the dependence of the rates on `A`; then `v` is
//! integrated from the face rates and `p` evaluated at the nodes.
//!
//! The simpler scenes cost less:
//!
//! - **isotropic rheology** (`η = 0`) or a **prescribed velocity**: the face
//!   rates do not depend on `A`; they are computed once and Newton runs on
//!   the orientation alone, without the chain-rule terms of the rates;
//! - **orientation off**: no Newton at all, the velocity is the isotropic
//!   inversion integrated over the faces.
//!
//! A Couette cell driven at a wall speed `U` has the wall's shear stress `τ`
//! as one more unknown. It is found by a secant iteration on `ln τ` for
//! `v(h) = U` (the top speed grows monotonically with `τ`), each iterate a
//! warm-started solve at a given `τ`.
//!
//! A chute (docs/model.md Sec. 12) has its top shear stress `τ` fixed by the
//! slip condition of its second wall, `v(W) = −ν_t τ`: a secant iteration on
//! `τ` from the symmetric value `−ρ g W/2` (exact, and then the first
//! iterate, when the two walls are alike). Its plug is a static zone
//! ([`model::StaticZone`]): zero shear at the static faces, and in place of
//! the degenerate balance of a node inside it (no production, no
//! diffusion), the rule of docs/model.md Eq. (12.8): `∂²A/∂y² = 0`, the
//! orientation linear between the plug's edge nodes. An annular cell's
//! outer zone beyond its yield radius (docs/model.md Sec. 13.6) is one too;
//! where a static zone reaches a wall with the jump condition it takes the
//! wall's tensor there (Eq. (13.10)), and a speed drive's secant is then
//! safeguarded by a bracket on `ln τ`.

#![warn(missing_docs)]

mod block;
pub mod sensitivity;

use block::BlockTridiagonal;
use model::{Geometry, Layer, LocatedDiagnosis, StaticZone, VelocityField};
use orientation::{
    homogeneous_equilibrium, unit_simple_shear, Jac6, NodeJacobian, Sym6, SymTensor,
};
use rheology::{FrictionLaw, ShearDiagnosis};
use std::f64::consts::{FRAC_1_SQRT_2, SQRT_2};

/// Newton settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonOptions {
    /// Converged when the largest update of any tensor component is below this.
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: usize,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_iterations: 60,
        }
    }
}

/// A steady solution on the problem's grid.
#[derive(Clone, Debug, PartialEq)]
pub struct SteadySolution {
    /// Orientation at the nodes (empty when the scene has no orientation).
    pub orientation: Vec<SymTensor>,
    /// Velocity at the nodes (m/s).
    pub velocity: Vec<f64>,
    /// Pressure at the nodes (Pa): the steady inversion's; with a prescribed
    /// velocity, the pressure closure's at the prescribed node rate.
    pub pressure: Vec<f64>,
    /// Shear rate `v'` at the faces (1/s).
    pub shear_rate: Vec<f64>,
    /// Inertia number at the faces.
    pub inertia_number: Vec<f64>,
    /// Shear stress on the top of the layer `τ` (Pa): 0 on an incline, the
    /// wall's in a Couette cell (solved for when the wall speed is given);
    /// `None` with a prescribed velocity (the momentum balance is not solved).
    pub top_shear_stress: Option<f64>,
    /// Newton iterations taken (summed over the secant iterates on `τ`).
    pub iterations: usize,
    /// The static zone (a chute's plug, an annular cell's outer zone; empty
    /// elsewhere): its faces have no shear, and its nodes' orientation
    /// follows docs/model.md Eqs. (12.8) and (13.10).
    pub static_zone: StaticZone,
    /// Largest update of the last iteration.
    pub last_update: f64,
}

/// Why the steady solve did not give a solution.
#[derive(Clone, Debug, PartialEq)]
pub enum SteadyError {
    /// No steady flowing state exists (static layer or runaway), at a height.
    Diagnosis(LocatedDiagnosis),
    /// The homogeneous equilibrium of the orientation law was not found.
    NoHomogeneousEquilibrium,
    /// A prescribed velocity does not shear a face: there the steady
    /// orientation is undetermined (no production, no diffusion).
    NoShear {
        /// Height of the first such face (m).
        height: f64,
    },
    /// Newton did not converge.
    NotConverged {
        /// Iterations taken.
        iterations: usize,
        /// Largest update of the last iteration.
        last_update: f64,
    },
    /// The wall's shear stress for the given wall speed was not found.
    WallStressNotFound {
        /// Secant iterations taken.
        iterations: usize,
        /// Last top speed reached (m/s).
        speed: f64,
    },
}

impl std::fmt::Display for SteadyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SteadyError::Diagnosis(d) => write!(f, "no steady flow {d}"),
            SteadyError::NoHomogeneousEquilibrium => {
                write!(
                    f,
                    "the homogeneous orientation law has no equilibrium in simple shear"
                )
            }
            SteadyError::NoShear { height } => write!(
                f,
                "the prescribed velocity does not shear the face at y = {height:.6e} m: the steady \
                 orientation is undetermined there (run the transient to follow it in time)"
            ),
            SteadyError::NotConverged {
                iterations,
                last_update,
            } => write!(
                f,
                "Newton did not converge in {iterations} iterations (last update {last_update:.3e})"
            ),
            SteadyError::WallStressNotFound { iterations, speed } => write!(
                f,
                "the wall shear stress for the wall speed was not found in {iterations} secant \
                 iterations (last top speed {speed:.6e} m/s)"
            ),
        }
    }
}

impl std::error::Error for SteadyError {}

/// The equilibrium of the homogeneous model in the layer's shear: the
/// steady orientation at every height when `α = 0`.
pub fn bulk_orientation(problem: &Layer) -> Result<SymTensor, SteadyError> {
    homogeneous_equilibrium(&unit_simple_shear(), &problem.orientation.shape)
        .ok_or(SteadyError::NoHomogeneousEquilibrium)
}

/// The starting orientation: the homogeneous equilibrium, fixed nodes at
/// their wall tensor; in a chute, the mirrored equilibrium where the
/// symmetric stress is negative (the shear there is `v' < 0`).
fn initial_orientation(problem: &Layer) -> Result<Vec<SymTensor>, SteadyError> {
    let bulk = bulk_orientation(problem)?;
    let tau = problem.symmetric_top_shear_stress();
    let g = problem.grid();
    Ok(g.nodes()
        .iter()
        .enumerate()
        .map(|(i, &y)| {
            problem.orientation.fixed_value(i).unwrap_or(match tau {
                Some(t) if problem.shear_stress(y, t) < 0.0 => bulk.reflected_y(),
                _ => bulk,
            })
        })
        .collect())
}

/// Solve the steady problem, starting from the homogeneous equilibrium.
pub fn solve(problem: &Layer, options: &NewtonOptions) -> Result<SteadySolution, SteadyError> {
    let a = if problem.physics.orientation {
        initial_orientation(problem)?
    } else {
        Vec::new()
    };
    solve_with(problem, a, options)
}

/// Solve the steady problem from a given initial orientation field (ignored
/// when the scene has no orientation; feature `testing`).
#[cfg(feature = "testing")]
pub fn solve_from(
    problem: &Layer,
    a: Vec<SymTensor>,
    options: &NewtonOptions,
) -> Result<SteadySolution, SteadyError> {
    solve_with(problem, a, options)
}

/// Solve the steady problem from the initial orientation field `a`.
fn solve_with(
    problem: &Layer,
    a: Vec<SymTensor>,
    options: &NewtonOptions,
) -> Result<SteadySolution, SteadyError> {
    if let VelocityField::Prescribed(v) = &problem.physics.velocity {
        return solve_prescribed(problem, v, a, options);
    }
    if let Geometry::Chute { .. } = problem.geometry {
        return solve_chute(problem, a, options);
    }
    match (problem.top_shear_stress(), problem.top_speed()) {
        (Some(tau), _) => solve_at_stress(problem, a, tau, options),
        (None, Some(speed)) => solve_at_speed(problem, a, speed, options),
        (None, None) => unreachable!("a layer has either a top stress or a top speed"),
    }
}

/// The steady state for a given top shear stress `τ`.
fn solve_at_stress(
    problem: &Layer,
    a: Vec<SymTensor>,
    tau: f64,
    options: &NewtonOptions,
) -> Result<SteadySolution, SteadyError> {
    if !problem.physics.orientation {
        return finish(problem, a, tau, 0, 0.0);
    }
    let rates = rates_at_stress(problem, tau)?;
    let (a, iterations, last_update) = newton(problem, a, rates, options)?;
    finish(problem, a, tau, iterations, last_update)
}

/// The face rates of the orientation balance at top shear stress `tau`:
/// coupled to `A`, or (η = 0) the isotropic inversion's, whatever `A` is.
fn rates_at_stress(problem: &Layer, tau: f64) -> Result<FaceRates, SteadyError> {
    if problem.feedback() {
        return Ok(FaceRates::Coupled { tau });
    }
    let iso = vec![SymTensor::isotropic(); problem.grid().cells() + 1];
    let faces = problem
        .steady_face_shear(&iso, tau)
        .map_err(SteadyError::Diagnosis)?;
    Ok(FaceRates::fixed(
        faces
            .iter()
            .map(rheology::SteadyShear::shear_rate)
            .collect(),
    ))
}

/// The steady state with a prescribed velocity: Newton on the orientation
/// at the prescribed face rates.
fn solve_prescribed(
    problem: &Layer,
    v: &[f64],
    a: Vec<SymTensor>,
    options: &NewtonOptions,
) -> Result<SteadySolution, SteadyError> {
    let shear = problem.shear_from_velocity(v);
    if let Some(f) = shear.iter().position(|&s| s == 0.0) {
        return Err(SteadyError::NoShear {
            height: problem.grid().faces()[f],
        });
    }
    let rates = FaceRates::fixed(shear.clone());
    let (a, iterations, last_update) = newton(problem, a, rates, options)?;
    // The closure's pressure at the prescribed node rate, with D̄_xy = ±1/√2.
    let g = problem.grid();
    let node_shear = g.face_to_nodes(&shear);
    let mut pressure = Vec::with_capacity(a.len());
    let mut inertia_number = Vec::with_capacity(shear.len());
    let rheo = &problem.rheology;
    let closure = |y: f64, s: f64, ai: &SymTensor| {
        let (c, _) = rheo.normal_factor(s.signum() * FRAC_1_SQRT_2, ai);
        rheo.pressure_closure(problem.normal_load(y), s.abs() / SQRT_2, c)
            .map_err(|diagnosis| {
                SteadyError::Diagnosis(LocatedDiagnosis {
                    height: y,
                    diagnosis,
                })
            })
    };
    for ((&y, &s), ai) in g.nodes().iter().zip(&node_shear).zip(&a) {
        pressure.push(closure(y, s, ai)?.pressure);
    }
    for (f, (&y, &s)) in g.faces().iter().zip(&shear).enumerate() {
        let af = SymTensor((a[f].0 + a[f + 1].0) * 0.5);
        let p = closure(y, s, &af)?.pressure;
        inertia_number.push(if p > 0.0 {
            s.abs() / SQRT_2 * rheo.diameter / (p / rheo.solid_density).sqrt()
        } else {
            f64::INFINITY
        });
    }
    Ok(SteadySolution {
        orientation: a,
        velocity: v.to_vec(),
        pressure,
        shear_rate: shear,
        inertia_number,
        top_shear_stress: None,
        iterations,
        static_zone: StaticZone::none(problem.grid().cells()),
        last_update,
    })
}

/// Most secant iterations on the wall stress.
const MAX_SECANT: usize = 60;

/// A Couette cell at wall speed `U`: secant on `ln τ` for `v(h) = U`.
fn solve_at_speed(
    problem: &Layer,
    mut a: Vec<SymTensor>,
    speed: f64,
    options: &NewtonOptions,
) -> Result<SteadySolution, SteadyError> {
    // Exact for the isotropic law without slip: uniform rate U/h, D̄_xy = 1/√2, p = P.
    let rheo = &problem.rheology;
    let p_top = problem.top_normal_stress();
    let rate = speed / (SQRT_2 * problem.height());
    let inertia = rate * rheo.diameter / (p_top / rheo.solid_density).sqrt();
    let phi = rheo.anisotropy.phi;
    let mut tau = p_top * rheo.friction.friction(inertia) * phi * FRAC_1_SQRT_2;
    if let Some(c) = problem.grid().cylinder() {
        // An annular cell: that stress at mid-gap, where σ_xy = τ_i R_i²/r² (13.7).
        let mid = 0.5 * (c.inner_radius() + c.outer_radius());
        tau *= (mid / c.inner_radius()).powi(2);
    }
    let mut iterations = 0;
    let mut previous: Option<(f64, f64)> = None;
    let mut last_speed = f64::NAN;
    // The last static iterate, and the slowest flowing speed: a plane cell
    // flows only above a speed, and a slower wall leaves the secant
    // bouncing off the static diagnosis.
    let mut last_static = None;
    let mut slowest = f64::INFINITY;
    // Where the gap may be partly static (an annular cell, docs/model.md
    // Sec. 13.6) the speed falls steeply to 0 as τ_i nears the inner wall's
    // yield stress: the secant is safeguarded by the bracket `[below,
    // above]` on ln τ (too slow or all static; too fast or runaway), and
    // bisects where it would leave it or where an iterate does not converge.
    let safeguarded = problem.admits_static_zone();
    let (mut below, mut above) = (f64::NEG_INFINITY, f64::INFINITY);
    let bracketed = |x: f64, below: f64, above: f64| {
        if !(safeguarded && below.is_finite() && above.is_finite()) || (below < x && x < above) {
            x
        } else {
            0.5 * (below + above)
        }
    };
    for _ in 0..MAX_SECANT {
        let mut trial = solve_at_stress(problem, a.clone(), tau, options);
        if safeguarded && problem.physics.orientation && trial.is_err() {
            // The warm start carries the last iterate's static zone; a
            // failure from it is retried once from the homogeneous start.
            if let Ok(cold) = initial_orientation(problem) {
                if let Ok(sol) = solve_at_stress(problem, cold, tau, options) {
                    trial = Ok(sol);
                }
            }
        }
        let log_tau = tau.ln();
        let next = match trial {
            Ok(sol) => {
                iterations += sol.iterations;
                let top = *sol.velocity.last().expect("nodes");
                last_speed = top;
                slowest = slowest.min(top);
                let miss = (top / speed).ln();
                if miss.abs() < 1e-11 {
                    return Ok(SteadySolution { iterations, ..sol });
                }
                if problem.physics.orientation {
                    a.clone_from(&sol.orientation);
                }
                if miss < 0.0 {
                    below = below.max(log_tau);
                } else {
                    above = above.min(log_tau);
                }
                let next = match previous {
                    Some((lt, m)) if m != miss && miss.is_finite() && m.is_finite() => {
                        log_tau - miss * (log_tau - lt) / (miss - m)
                    }
                    // First step: the speed grows about like τ^(1/slope) with a steep law;
                    // a small step gives the secant its slope.
                    _ => log_tau - miss.signum() * 1e-3,
                };
                previous = Some((log_tau, miss));
                bracketed(next, below, above)
            }
            // Below yield somewhere (everywhere, where a static zone is
            // admitted): more stress; runaway: less.
            Err(SteadyError::Diagnosis(
                located @ LocatedDiagnosis {
                    diagnosis: ShearDiagnosis::Static { .. },
                    ..
                },
            )) => {
                last_static = Some(located);
                below = below.max(log_tau);
                bracketed(log_tau + 0.1, below, above)
            }
            Err(SteadyError::Diagnosis(_)) if !safeguarded => log_tau - 0.1,
            // With a static zone, an iterate whose Newton did not settle (a
            // face at the yield point of the zone's edge, docs/model.md
            // Sec. 12.4) or whose line search met a runaway state on the
            // way says nothing of the side the speed is on: back halfway to
            // the last iterate that converged.
            Err(e @ (SteadyError::NotConverged { .. } | SteadyError::Diagnosis(_))) => {
                match previous {
                    Some((lt, _)) if safeguarded && (lt - log_tau).abs() > 1e-9 => {
                        0.5 * (lt + log_tau)
                    }
                    _ => return Err(e),
                }
            }
            Err(e) => return Err(e),
        };
        tau = next.exp();
    }
    if let (Some(located), true) = (last_static, slowest > speed && !safeguarded) {
        // Every flowing iterate was faster than the wall: the speed is
        // below the slowest flow across the whole gap, static somewhere.
        return Err(SteadyError::Diagnosis(located));
    }
    Err(SteadyError::WallStressNotFound {
        iterations: MAX_SECANT,
        speed: last_speed,
    })
}

/// A chute: secant on `τ` for the second wall's slip condition
/// `v(W) = −ν_t τ` (docs/model.md Eq. (12.3)), from the symmetric `τ = −ρ g W/2`.
/// The miss `v(W) + ν_t τ` grows with `τ` (every face stress does).
fn solve_chute(
    problem: &Layer,
    mut a: Vec<SymTensor>,
    options: &NewtonOptions,
) -> Result<SteadySolution, SteadyError> {
    let mut tau = problem
        .symmetric_top_shear_stress()
        .expect("a chute has a symmetric stress");
    let mut iterations = 0;
    let mut previous: Option<(f64, f64)> = None;
    let mut last_speed = f64::NAN;
    for _ in 0..MAX_SECANT {
        let sol = solve_at_stress(problem, a.clone(), tau, options)?;
        iterations += sol.iterations;
        let top = *sol.velocity.last().expect("nodes");
        last_speed = top;
        let miss = top + problem.slip * tau;
        // The speed scale: the fastest node (round-off of the face sums).
        let scale = sol.velocity.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        if miss.abs() <= 1e-11 * scale {
            return Ok(SteadySolution { iterations, ..sol });
        }
        if problem.physics.orientation {
            a.clone_from(&sol.orientation);
        }
        let next = match previous {
            Some((t, m)) if m != miss => tau - miss * (tau - t) / (miss - m),
            // First step: a small one gives the secant its slope.
            _ => tau - miss.signum() * 1e-3 * tau.abs(),
        };
        previous = Some((tau, miss));
        tau = next;
    }
    Err(SteadyError::WallStressNotFound {
        iterations: MAX_SECANT,
        speed: last_speed,
    })
}

/// Newton on the orientation at face rates `rates`; returns the orientation,
/// the iterations and the last update.
fn newton(
    problem: &Layer,
    mut a: Vec<SymTensor>,
    rates: FaceRates,
    options: &NewtonOptions,
) -> Result<(Vec<SymTensor>, usize, f64), SteadyError> {
    let mut system = Assembly::new(problem, rates);
    let mut residual_norm = system
        .assemble(problem, &a)
        .map_err(SteadyError::Diagnosis)?;
    let mut last_update = f64::INFINITY;
    for iteration in 1..=options.max_iterations {
        let step = system.newton_step();
        let full = step.iter().map(|s| s.amax()).fold(0.0, f64::max);
        if !step.iter().all(|s| s.iter().all(|x| x.is_finite())) {
            // A singular Jacobian: not a physical diagnosis.
            return Err(SteadyError::NotConverged {
                iterations: iteration,
                last_update: f64::NAN,
            });
        }
        // Backtrack while the trial state has no steady flow or a larger residual.
        let mut t = 1.0;
        let mut last_failure = None;
        loop {
            let trial: Vec<SymTensor> = a
                .iter()
                .zip(&step)
                .map(|(ai, si)| SymTensor(ai.0 + si * t))
                .collect();
            match system.assemble(problem, &trial) {
                Ok(norm)
                    if norm <= residual_norm * (1.0 - 1e-4 * t) || full * t < options.tolerance =>
                {
                    a = trial;
                    residual_norm = norm;
                    break;
                }
                Ok(_) => {}
                Err(d) => last_failure = Some(d),
            }
            t *= 0.5;
            if t < 1e-4 {
                return Err(match last_failure {
                    Some(d) => SteadyError::Diagnosis(d),
                    None => SteadyError::NotConverged {
                        iterations: iteration,
                        last_update: full,
                    },
                });
            }
        }
        last_update = full * t;
        // Converged when the Newton step itself is small (a step cut short
        // by the line search is small without the state being near a root)
        // and, in a layer with a static zone, stays small at the new state:
        // where a face turns static the rows change (docs/model.md
        // Eq. (12.8)), and the new ones must hold too.
        if full < options.tolerance {
            if !problem.admits_static_zone() {
                return Ok((a, iteration, last_update));
            }
            let again = system.newton_step();
            if again.iter().map(|s| s.amax()).fold(0.0, f64::max) < options.tolerance {
                return Ok((a, iteration, last_update));
            }
        }
    }
    Err(SteadyError::NotConverged {
        iterations: options.max_iterations,
        last_update,
    })
}

/// The solution's fields from the converged orientation (the isotropic
/// orientation stands in when the scene has none: `η = 0` then).
fn finish(
    problem: &Layer,
    a: Vec<SymTensor>,
    tau: f64,
    iterations: usize,
    last_update: f64,
) -> Result<SteadySolution, SteadyError> {
    let iso;
    let a_used = if a.is_empty() {
        iso = vec![SymTensor::isotropic(); problem.grid().cells() + 1];
        &iso
    } else {
        &a
    };
    let model::SteadyFaces {
        shear: faces,
        static_zone,
    } = problem
        .steady_faces(a_used, tau)
        .map_err(SteadyError::Diagnosis)?;
    let shear_rate: Vec<f64> = faces
        .iter()
        .map(rheology::SteadyShear::shear_rate)
        .collect();
    let bed_stress = problem.shear_stress(0.0, tau);
    let velocity = problem.velocity_from_shear(problem.bed_velocity(bed_stress), &shear_rate);
    let pressure = problem
        .steady_node_pressure(a_used, tau)
        .map_err(SteadyError::Diagnosis)?;
    Ok(SteadySolution {
        inertia_number: faces.iter().map(|f| f.inertia_number).collect(),
        orientation: a,
        velocity,
        pressure,
        shear_rate,
        top_shear_stress: Some(tau),
        iterations,
        static_zone,
        last_update,
    })
}

/// The wall tensor `A_s` that a static zone takes at wall node `i` (of `n`
/// cells), docs/model.md Eq. (13.10): where the zone reaches a wall with
/// the jump condition (2.18), `A − A_s = −ν D' ∂A/∂n` at a vanishing rate
/// `D'` leaves `A = A_s`. `None` inside the grid, at a wall without
/// diffusion (`α = 0`: no jump condition) and at a zero-flux wall (where the
/// zone keeps a zero gradient, Eq. (12.8)).
fn static_wall_tensor(problem: &Layer, i: usize, n: usize) -> Option<SymTensor> {
    let balance = &problem.orientation;
    if balance.alpha == 0.0 {
        return None;
    }
    let wall = match i {
        0 => &balance.bed,
        _ if i == n => &balance.top,
        _ => return None,
    };
    match wall {
        orientation::WallCondition::Jump { wall, .. } => Some(*wall),
        _ => None,
    }
}

/// Where the face rates of the orientation balance come from.
enum FaceRates {
    /// The steady inversion at the face orientation, for top shear stress `tau`.
    Coupled {
        /// Top shear stress (Pa).
        tau: f64,
    },
    /// Given face shear rates `v'` (1/s) and rates `D' = |v'|/√2`.
    Fixed {
        /// `v'` (1/s).
        shear: Vec<f64>,
        /// `D'` (1/s).
        rate: Vec<f64>,
    },
}

impl FaceRates {
    fn fixed(shear: Vec<f64>) -> Self {
        let rate = shear.iter().map(|s| s.abs() / SQRT_2).collect();
        FaceRates::Fixed { shear, rate }
    }
}

/// Residual and Jacobian storage, reused across iterations.
struct Assembly {
    residual: Vec<Sym6>,
    node_jac: Vec<NodeJacobian>,
    shear: Vec<f64>,
    rate: Vec<f64>,
    rate_gradient: Vec<Sym6>,
    /// The sign of `v'` at each face.
    direction: Vec<f64>,
    fixed: Vec<Option<SymTensor>>,
    /// Whether the layer may have a static zone (docs/model.md Sec. 12.4).
    static_zones: bool,
    matrix: BlockTridiagonal,
    /// The top shear stress when the rates follow `A`; `None` when they are fixed.
    coupled: Option<f64>,
}

impl Assembly {
    fn new(problem: &Layer, rates: FaceRates) -> Self {
        let n = problem.grid().cells();
        let (shear, rate, coupled) = match rates {
            FaceRates::Coupled { tau } => (vec![0.0; n], vec![0.0; n], Some(tau)),
            FaceRates::Fixed { shear, rate } => (shear, rate, None),
        };
        Self {
            residual: vec![Sym6::zeros(); n + 1],
            node_jac: vec![NodeJacobian::default(); n + 1],
            shear,
            rate,
            coupled,
            rate_gradient: vec![Sym6::zeros(); n],
            direction: vec![1.0; n],
            static_zones: problem.admits_static_zone(),
            fixed: (0..=n)
                .map(|i| problem.orientation.fixed_value(i))
                .collect(),
            matrix: BlockTridiagonal::new(n + 1),
        }
    }

    /// Residual and Jacobian at `a`; returns the residual's max norm.
    fn assemble(&mut self, problem: &Layer, a: &[SymTensor]) -> Result<f64, LocatedDiagnosis> {
        if let Some(tau) = self.coupled {
            let faces = problem.steady_face_shear(a, tau)?;
            for (f, s) in faces.iter().enumerate() {
                self.rate[f] = s.rate;
                self.shear[f] = s.shear_rate();
                self.rate_gradient[f] = s.rate_gradient;
                self.direction[f] = s.direction;
            }
        }
        problem.orientation.evaluate(
            a,
            &self.shear,
            &self.rate,
            &mut self.residual,
            Some(&mut self.node_jac),
        );
        let n = a.len() - 1;
        for (i, ai) in a.iter().enumerate() {
            if let Some(fixed) = self.fixed[i] {
                self.residual[i] = ai.0 - fixed.0;
                self.matrix
                    .set_row(i, Jac6::zeros(), Jac6::identity(), Jac6::zeros());
                continue;
            }
            if self.static_zones && self.in_static_zone(i) {
                self.plug_row(problem, a, i);
                continue;
            }
            let nj = &self.node_jac[i];
            let mut diag = nj.diag;
            let mut lower = Jac6::identity() * nj.lower;
            let mut upper = Jac6::identity() * nj.upper;
            if self.coupled.is_none() {
                self.matrix.set_row(i, lower, diag, upper);
                continue;
            }
            // The face rates depend on A_f = (A_i + A_{i+1})/2: chain rule,
            // with v' = √2 D' at steady state.
            if i > 0 {
                let dr = nj.d_shear[0] * (SQRT_2 * self.direction[i - 1]) + nj.d_rate[0];
                let outer = dr * self.rate_gradient[i - 1].transpose() * 0.5;
                lower += outer;
                diag += outer;
            }
            if i < n {
                let dr = nj.d_shear[1] * (SQRT_2 * self.direction[i]) + nj.d_rate[1];
                let outer = dr * self.rate_gradient[i].transpose() * 0.5;
                upper += outer;
                diag += outer;
            }
            self.matrix.set_row(i, lower, diag, upper);
        }
        Ok(self.residual_norm(problem))
    }

    /// Whether node `i` lies inside a static zone: every face next to it
    /// has no shear (the faces [`Layer::steady_faces`] finds static).
    fn in_static_zone(&self, i: usize) -> bool {
        let n = self.rate.len();
        (i == 0 || self.rate[i - 1] == 0.0) && (i == n || self.rate[i] == 0.0)
    }

    /// The row of a node inside a static zone, docs/model.md Eq. (12.8): the
    /// flux-form `∂²A/∂y² = 0`, `(A_{i+1} − A_i)/Δ_{i+1/2} − (A_i − A_{i−1})/Δ_{i−1/2}`
    /// (a zero gradient at an end of the grid), in place of the balance
    /// that has no production and no diffusion there.
    fn plug_row(&mut self, problem: &Layer, a: &[SymTensor], i: usize) {
        let n = a.len() - 1;
        if let Some(wall) = static_wall_tensor(problem, i, n) {
            // A static zone that reaches a wall with the jump condition:
            // Eq. (13.10), A = A_s there.
            self.residual[i] = a[i].0 - wall.0;
            self.matrix
                .set_row(i, Jac6::zeros(), Jac6::identity(), Jac6::zeros());
            return;
        }
        let inv = problem.grid().inverse_widths();
        let (mut r, mut lower, mut upper) = (Sym6::zeros(), 0.0, 0.0);
        if i < n {
            upper = inv[i];
            r += (a[i + 1].0 - a[i].0) * upper;
        }
        if i > 0 {
            lower = inv[i - 1];
            r -= (a[i].0 - a[i - 1].0) * lower;
        }
        self.residual[i] = r;
        self.matrix.set_row(
            i,
            Jac6::identity() * lower,
            Jac6::identity() * -(lower + upper),
            Jac6::identity() * upper,
        );
    }

    /// Residual norm in units of a rate of change of `A` (1/s) per node, so
    /// that fine and coarse cells weigh alike.
    fn residual_norm(&self, problem: &Layer) -> f64 {
        let g = problem.grid();
        let vols = g.cylinder().map_or(g.volumes(), |c| c.volumes());
        self.residual
            .iter()
            .enumerate()
            .map(|(i, r)| {
                if self.fixed[i].is_some() {
                    r.amax()
                } else {
                    r.amax() / vols[i]
                }
            })
            .fold(0.0, f64::max)
    }

    /// Solve `J δ = −R` for the Newton update.
    fn newton_step(&mut self) -> Vec<Sym6> {
        let rhs: Vec<Sym6> = self.residual.iter().map(|r| -r).collect();
        self.matrix.solve(rhs)
    }
}
