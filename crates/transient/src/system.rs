//! The semi-discrete transient system `dy/dt = F(y)` on the vertex-centred
//! grid (docs/model.md Secs. 5–6), its analytic Jacobian and the Jacobian's
//! structural pattern.
//!
//! # Unknowns
//!
//! Per node `i`, in this order: the velocity `v_i` (m/s), then the
//! orientation unknowns of [`Components`]: the in-plane `[A_xx, A_yy, A_xy]`
//! wherever that is exact (no out-of-plane wall or start tensor), else all
//! six components `[xx, yy, zz, xy, xz, yz]`. Left out (they
//! are not unknowns): `v_0` under no slip (`ν_t = 0`, then `v_0 = 0`), the
//! top wall's `v_N` in a Couette cell driven at a speed (and a chute's
//! second wall without slip, `v_N = 0`), and the orientation
//! of a node with a fixed (Dirichlet, `ν = 0`) wall condition.
//!
//! # Only the effects the scene names ([`model::Physics`])
//!
//! - **Prescribed velocity**: no velocity unknowns; the face rates are
//!   computed once, and no rheology is evaluated at all (the stresses are
//!   not needed).
//! - **Orientation off**: no orientation unknowns, no orientation balance;
//!   the (isotropic) rheology sees `A = I/3`, which it does not depend on.
//! - **Isotropic rheology** (`η = 0`): the stress does not depend on `A`, so
//!   the velocity rows have no orientation columns in the Jacobian.
//! - **No diffusion** (`α = 0`): no coupling of `A` between nodes.
//!
//! Each part that is off is left out of the loops as a whole, not skipped
//! node by node.
//!
//! # Face quantities (docs/model.md Sec. 6)
//!
//! At face `f` between nodes `f` and `f + 1`: the shear rate
//! `v'_f = (v_{f+1} − v_f)/Δ_f`, the regularised rate
//! `|D|_ε = sqrt(v'^2/2 + ε^2)`, the direction `D̄_xy = (v'/2)/|D|_ε`, the face
//! orientation `A_f = (A_f + A_{f+1})/2`, the pressure from the closure
//! `p [1 − μ(I) c] = ρ g cos γ (h − y_f)` with `c = φ η D̄_xy (2/3) A_xy` and
//! `I = |D|_ε d / sqrt(p/ρ_s)` (the *regularised* rate is used in `I`; this
//! changes the end state at `O(ε²)` only; in a Couette cell the load is
//! `P + ρ g cos γ (h − y)` with `g = 0`, see [`model::Layer::normal_load`]), and the stress
//! `σ_xy,f = p μ S(A_f)`, `S = φ D̄_xy [1 + η (A_xx + A_yy)]` (Eq. 3.2).
//!
//! # Balances
//!
//! Momentum in flux form at a velocity node `i ≥ 1` (docs/model.md Sec. 5):
//! `ρ vol_i dv_i/dt = σ_{i+1/2} − σ_{i−1/2} + ρ g sin γ vol_i`, with
//! `σ_{N+1/2} = τ` on top (0 at a free surface; the top wall's shear stress
//! in a Couette cell driven by a stress, where `g = 0`). With slip (`ν_t > 0`) node 0 is an
//! unknown too, with the bed traction of the slip law in place of the missing
//! left face: `ρ vol_0 dv_0/dt = σ_{1/2} − v_0/ν_t + ρ g sin γ vol_0`. Summing
//! the balances at steady state gives `σ_f = ρ g sin γ (h − y_f)` at every face
//! and `v_0 = ν_t ρ g sin γ h`, exactly what the steady solver assumes.
//! A chute's second wall (docs/model.md Eq. (12.3)) with slip makes `v_N` an
//! unknown with the wall's traction `σ_{N+1/2} = −v_N/ν_t`; without slip
//! `v_N = 0` is not an unknown.
//!
//! Orientation, Eq. (2.6) in the flux form of
//! [`orientation::OrientationBalance`]: `dA_i/dt = R_i / vol_i`, with the face
//! shear `v'_f` and the face rate `D'_f = |D|_ε,f`.

mod annulus;
mod faces;
mod jacobian;
mod layout;

pub use layout::{Components, Layout};

use annulus::Annulus;
use faces::{regularised_rate, Face};
use jacobian::JacCache;
use model::schedule::Piece;
use model::{Layer, LocatedDiagnosis};
use orientation::{NodeJacobian, Sym6, SymTensor};
use std::cell::{Cell, RefCell};

/// Scratch storage of one evaluation.
#[derive(Clone, Debug)]
struct Work {
    v: Vec<f64>,
    a: Vec<SymTensor>,
    faces: Vec<Face>,
    shear: Vec<f64>,
    rate: Vec<f64>,
    /// `D̄_xy` of each face.
    dbar: Vec<f64>,
    residual: Vec<Sym6>,
    node_jac: Vec<NodeJacobian>,
}

/// What one evaluation of the right-hand side also reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Monitor {
    /// Steady measure: `max(|dv/dt|/a, |dA/dt|/D'_node)` (dimensionless), with
    /// `a` the acceleration scale [`model::Layer::acceleration_scale`].
    pub residual: f64,
    /// Velocity of the top node (m/s).
    pub surface_velocity: f64,
    /// Largest face inertia number.
    pub max_inertia: f64,
}

/// The loads of one time (docs/model.md Sec. 6.1): fixed without a drive,
/// else those of the drive's value they were computed for.
#[derive(Clone, Debug)]
struct Loads {
    /// The drive's value they are for (NaN without a drive).
    value: f64,
    /// `−σ_yy` at each face (Pa), the load of the pressure closure.
    face_load: Vec<f64>,
    /// `−σ_yy` at each node (Pa).
    node_load: Vec<f64>,
    /// Body force along the layer, `g sin γ` (m/s²).
    g_sin: f64,
    /// Shear stress on the top face (Pa), where `v_N` is an unknown.
    top_stress: f64,
    /// Acceleration scale of the steady measure (m/s²).
    accel: f64,
}

impl Loads {
    /// The loads of `problem` under `geometry` (its loads at some time).
    fn of(problem: &Layer, geometry: &model::Geometry, value: f64) -> Self {
        let g = problem.grid();
        let load = |y: &f64| problem.normal_load_under(geometry, *y);
        Self {
            value,
            face_load: g.faces().iter().map(load).collect(),
            node_load: g.nodes().iter().map(load).collect(),
            g_sin: geometry.body_force().0,
            top_stress: geometry.top_shear_stress().unwrap_or(0.0),
            accel: problem.acceleration_scale_under(geometry),
        }
    }
}

/// The discretised transient problem.
pub struct System<'p> {
    problem: &'p Layer,
    epsilon: f64,
    layout: Layout,
    /// The loads at the time of the last [`System::set_time`].
    loads: RefCell<Loads>,
    /// The drive's piece in force, and the last time set (s).
    drive: Cell<Option<(Piece, f64)>>,
    /// `1/ρ` (m³/kg).
    inverse_density: f64,
    /// A chute's second wall with slip: `ν_t` (m/(Pa·s)), the top traction
    /// `−v_N/ν_t` in place of the loads' `top_stress`.
    top_slip: Option<f64>,
    /// `d sqrt(ρ_s)`: the inertia number is `I = |D| d sqrt(ρ_s) / sqrt(p)`.
    k_rate: f64,
    /// Whether the velocity is solved (else the faces are fixed, set once).
    momentum: bool,
    /// Whether the orientation is solved.
    evolve: bool,
    /// Whether the stress depends on `A` (the Jacobian's velocity rows have
    /// orientation columns).
    feedback: bool,
    /// The weights of an annular cell (docs/model.md Sec. 13.7); `None`
    /// on a plane grid, whose arithmetic is the one without weights.
    annulus: Option<Annulus>,
    work: RefCell<Work>,
    cache: RefCell<JacCache>,
    failure: RefCell<Option<LocatedDiagnosis>>,
}

impl<'p> System<'p> {
    /// The system of `problem` started from rest, with the regularisation
    /// `ε` (1/s, `> 0`).
    pub fn new(problem: &'p Layer, epsilon: f64) -> Self {
        Self::with_layout(problem, epsilon, Layout::new(problem))
    }

    /// The system of `problem` with the orientation unknowns `components`.
    pub fn with_components(problem: &'p Layer, epsilon: f64, components: Components) -> Self {
        Self::with_layout(
            problem,
            epsilon,
            Layout::with_components(problem, components),
        )
    }

    fn with_layout(problem: &'p Layer, epsilon: f64, layout: Layout) -> Self {
        let g = problem.grid();
        let n = g.cells();
        let work = Work {
            v: vec![0.0; n + 1],
            a: vec![SymTensor::isotropic(); n + 1],
            faces: vec![Face::default(); n],
            shear: vec![0.0; n],
            rate: vec![0.0; n],
            dbar: vec![0.0; n],
            residual: vec![Sym6::zeros(); n + 1],
            node_jac: vec![NodeJacobian::default(); n + 1],
        };
        let mut sys = Self {
            problem,
            epsilon,
            cache: RefCell::new(JacCache {
                state: vec![0.0; layout.len],
                valid: false,
                faces: work.faces.clone(),
                node_jac: work.node_jac.clone(),
            }),
            layout,
            loads: RefCell::new(Loads::of(problem, &problem.geometry, f64::NAN)),
            drive: Cell::new(None),
            inverse_density: 1.0 / problem.bulk_density,
            top_slip: match problem.top_boundary() {
                model::TopBoundary::WallAtRest { slip } if slip > 0.0 => Some(slip),
                _ => None,
            },
            k_rate: problem.rheology.inertia_scale(),
            momentum: problem.solves_momentum(),
            evolve: problem.physics.orientation,
            feedback: problem.feedback(),
            annulus: Annulus::of(g, problem.bulk_density),
            work: RefCell::new(work),
            failure: RefCell::new(None),
        };
        if !sys.momentum {
            sys.set_prescribed_faces();
        }
        sys
    }

    /// With a prescribed velocity the face kinematics are constant: set them
    /// once (no stress: the rheology is not solved).
    fn set_prescribed_faces(&mut self) {
        let n = self.problem.grid().cells();
        let v = self.layout.fixed_velocity.clone();
        let faces: Vec<Face> = (0..n).map(|f| self.kinematics(f, &v)).collect();
        let w = self.work.get_mut();
        w.v.copy_from_slice(&v);
        for (f, face) in faces.iter().enumerate() {
            w.faces[f] = *face;
            w.shear[f] = face.shear;
            w.rate[f] = face.rate;
        }
        self.cache.get_mut().faces = faces;
    }

    /// Follow the layer's drive (docs/model.md Sec. 6.1) on the piece of its
    /// table that holds from `t` (s) on, up to its next time: the driver
    /// calls this at the start and at every time of the table. Without a
    /// drive, nothing.
    pub fn start_piece(&self, t: f64) {
        if let Some(drive) = &self.problem.drive {
            self.drive.set(Some((drive.table.piece_after(t), f64::NAN)));
            self.set_time(t);
        }
    }

    /// The loads at time `t` (s), on the piece set by [`System::start_piece`]:
    /// every evaluation of the integrator sets its time first. The loads are
    /// recomputed only when the drive's value changes, and then the
    /// Jacobian data are stale.
    pub fn set_time(&self, t: f64) {
        let (Some(drive), Some((piece, last))) = (&self.problem.drive, self.drive.get()) else {
            return;
        };
        if t == last {
            return;
        }
        self.drive.set(Some((piece, t)));
        let value = piece.at(t);
        if value == self.loads.borrow().value {
            return;
        }
        let geometry = drive.geometry_with(&self.problem.geometry, value);
        *self.loads.borrow_mut() = Loads::of(self.problem, &geometry, value);
        if let Some(u) = geometry.top_speed() {
            self.layout.set_top_speed(u);
        }
        self.cache.borrow_mut().valid = false;
    }

    /// The layer with the loads of the time last set: what a steady check
    /// of the current state sees.
    fn current_problem(&self) -> std::borrow::Cow<'p, Layer> {
        match (&self.problem.drive, self.drive.get()) {
            (Some(drive), Some((piece, t))) if t.is_finite() => {
                let mut layer = self.problem.at_time(t);
                layer.geometry = drive.geometry_with(&self.problem.geometry, piece.at(t));
                std::borrow::Cow::Owned(layer)
            }
            _ => std::borrow::Cow::Borrowed(self.problem),
        }
    }

    /// The absolute tolerance of each unknown (docs/model.md Sec. 11.4):
    /// `atol` for the orientation, and for the velocity of node `i` at most
    /// `ε Δ_i` (m/s), with `Δ_i` the width of the cell below the node
    /// (above it for the bed node).
    ///
    /// Why: from rest the velocity next to a fixed bed grows as `ε Δ_0`,
    /// the regularised rate times the first cell's width. On a fine grid
    /// that falls below `atol`: the integrator then cannot see the velocity
    /// it must resolve (the face rate at the regularisation's kink) and
    /// creeps at its smallest step. The velocity next to a moving wall keeps
    /// `atol`: the wall node of a cell driven by a stress, and the node
    /// below a wall driven at a speed, which starts at the wall's whole
    /// shear and is never near rest.
    pub fn absolute_tolerances(&self, atol: f64) -> Vec<f64> {
        let mut tol = vec![atol; self.layout.len];
        let widths = self.problem.grid().widths();
        let n = self.problem.grid().cells();
        let moving_wall_neighbour = match self.problem.geometry {
            model::Geometry::Couette { drive, .. } | model::Geometry::Annular { drive, .. } => {
                match drive {
                    model::CouetteDrive::ShearStress(_) => Some(n),
                    model::CouetteDrive::Speed(_) => Some(n - 1),
                }
            }
            model::Geometry::Incline { .. } | model::Geometry::Chute { .. } => None,
        };
        for (i, k) in self.layout.velocity.iter().enumerate() {
            let Some(k) = *k else { continue };
            if Some(i) == moving_wall_neighbour {
                continue;
            }
            let width = widths[i.saturating_sub(1).min(n - 1)];
            tol[k] = atol.min(self.epsilon * width);
        }
        tol
    }

    /// The state layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Number of unknowns.
    pub fn len(&self) -> usize {
        self.layout.len
    }

    /// Whether there are no unknowns (never, for a valid grid).
    pub fn is_empty(&self) -> bool {
        self.layout.len == 0
    }

    /// The last failure of the pressure closure met by an evaluation, if any;
    /// cleared by [`System::clear_failure`].
    pub(crate) fn failure(&self) -> Option<LocatedDiagnosis> {
        *self.failure.borrow()
    }

    /// Forget a recorded failure.
    pub(crate) fn clear_failure(&self) {
        *self.failure.borrow_mut() = None;
    }

    /// Evaluate all faces and the orientation balance at `y` into `w`.
    fn evaluate(&self, y: &[f64], w: &mut Work, derivatives: bool) -> Result<(), LocatedDiagnosis> {
        self.evaluate_faces(y, w, derivatives)?;
        if !self.evolve {
            return Ok(());
        }
        self.problem.orientation.evaluate(
            &w.a,
            &w.shear,
            &w.rate,
            &mut w.residual,
            derivatives.then_some(&mut w.node_jac[..]),
        );
        Ok(())
    }

    /// `F(y)` into `out`. On a failure of the pressure closure the output is
    /// NaN (so the step is rejected) and the diagnosis is recorded.
    pub fn rhs(&self, y: &[f64], out: &mut [f64]) -> Option<Monitor> {
        self.rhs_into::<true>(y, out)
    }

    /// [`System::rhs`] without the [`Monitor`] (its maxima and the scales of
    /// the steady measure): the integrator's evaluations; `false` on a
    /// failure of the pressure closure.
    pub(crate) fn rhs_values(&self, y: &[f64], out: &mut [f64]) -> bool {
        self.rhs_into::<false>(y, out).is_some()
    }

    /// `F(y)` into `out`, with the monitor if `MONITOR` (else a default one).
    fn rhs_into<const MONITOR: bool>(&self, y: &[f64], out: &mut [f64]) -> Option<Monitor> {
        let mut w = self.work.borrow_mut();
        let w = &mut *w;
        if let Err(d) = self.evaluate(y, w, false) {
            *self.failure.borrow_mut() = Some(d);
            out.fill(f64::NAN);
            return None;
        }
        let p = self.problem;
        let g = p.grid();
        let n = g.cells();
        let inv_vols = g.inverse_volumes();
        let loads = self.loads.borrow();
        let orientation_inv_vols = self
            .annulus
            .as_ref()
            .map_or(inv_vols, |an| &an.inverse_volumes[..]);
        let mut monitor = Monitor {
            surface_velocity: w.v[n],
            ..Default::default()
        };
        if MONITOR {
            for f in &w.faces {
                monitor.max_inertia = monitor.max_inertia.max(f.inertia);
            }
        }
        if self.momentum {
            #[allow(clippy::needless_range_loop)]
            // i indexes nodes, faces i−1 and i, and the layout
            for i in 0..=n {
                if let Some(k) = self.layout.velocity[i] {
                    let right = if i < n {
                        w.faces[i].stress
                    } else if let Some(slip) = self.top_slip {
                        // A chute's second wall: v_N = −ν_t σ_top.
                        -w.v[n] / slip
                    } else {
                        loads.top_stress
                    };
                    let left = if i > 0 {
                        w.faces[i - 1].stress
                    } else {
                        // Slip law v_0 = ν_t σ_bed: the bed traction (only reached for ν_t > 0).
                        w.v[0] / p.slip
                    };
                    let dv = match &self.annulus {
                        // Eq. (13.6): the torque balance of the node's annulus.
                        Some(an) => {
                            let right = right
                                * if i < n {
                                    an.face_weight[i]
                                } else {
                                    an.top_weight
                                };
                            let left = left
                                * if i > 0 {
                                    an.face_weight[i - 1]
                                } else {
                                    an.bed_weight
                                };
                            (right - left) * an.inverse_mass[i]
                        }
                        None => (right - left) * inv_vols[i] * self.inverse_density + loads.g_sin,
                    };
                    out[k] = dv;
                    if MONITOR {
                        monitor.residual = monitor.residual.max(dv.abs() / loads.accel);
                    }
                }
            }
        }
        if self.evolve {
            let components = self.layout.components;
            #[allow(clippy::needless_range_loop)]
            // i indexes nodes, faces i−1 and i, and the layout
            for i in 0..=n {
                if let Some(k) = self.layout.orientation[i] {
                    let da = w.residual[i] * orientation_inv_vols[i];
                    components.restrict(&da, &mut out[k..]);
                    if MONITOR {
                        // Relaxation rate of the node: D' (volume-weighted face rates, ≥ ε).
                        let (wl, wr) = g.node_weights(i);
                        let rl = if i > 0 { w.rate[i - 1] } else { 0.0 };
                        let rr = if i < n { w.rate[i] } else { 0.0 };
                        let node_rate = (wl * rl + wr * rr).max(self.epsilon);
                        monitor.residual = monitor.residual.max(da.amax() / node_rate);
                    }
                }
            }
        }
        Some(monitor)
    }

    /// The steady measure of [`Monitor::residual`] for a given time
    /// derivative `dydt` at `y` (e.g. the integrator's own estimate), without
    /// evaluating the rheology: only the face rates are needed for the scales.
    pub(crate) fn scaled_rate(&self, y: &[f64], dydt: &[f64]) -> f64 {
        let g = self.problem.grid();
        let n = g.cells();
        let lay = &self.layout;
        let eps2 = self.epsilon * self.epsilon;
        let inverse_widths = g.inverse_widths();
        let inverse_accel = 1.0 / self.loads.borrow().accel;
        let count = lay.components.count();
        // Face rates in one pass, each face once.
        let mut v_prev = lay.velocity_of(0, y);
        let mut rate_left = 0.0;
        let mut r: f64 = 0.0;
        #[allow(clippy::needless_range_loop)] // i indexes nodes, face i and the layout
        for i in 0..=n {
            let rate_right = if i < n {
                let v_next = lay.velocity_of(i + 1, y);
                let s = match &self.annulus {
                    Some(an) => an.shear(i, v_prev, v_next),
                    None => (v_next - v_prev) * inverse_widths[i],
                };
                v_prev = v_next;
                regularised_rate(s, eps2)
            } else {
                0.0
            };
            if let Some(k) = lay.velocity[i] {
                r = r.max(dydt[k].abs() * inverse_accel);
            }
            if let Some(k) = lay.orientation[i] {
                let (wl, wr) = g.node_weights(i);
                let node_rate = (wl * rate_left + wr * rate_right).max(self.epsilon);
                let da = dydt[k..k + count]
                    .iter()
                    .fold(0.0f64, |m, x| m.max(x.abs()));
                // r = max(r, da/D'), dividing only where the maximum moves.
                if da > r * node_rate {
                    r = da / node_rate;
                }
            }
            rate_left = rate_right;
        }
        r
    }

    /// Node pressures (Pa) at `y`: the closure at the node height with the
    /// node rate and direction (volume-weighted averages of the adjacent
    /// faces, as the orientation balance does) and the node orientation;
    /// `p = 0` at the free surface.
    pub fn node_pressure(&self, y: &[f64]) -> Result<Vec<f64>, LocatedDiagnosis> {
        let mut w = self.work.borrow_mut();
        let w = &mut *w;
        self.evaluate_faces(y, w, false)?;
        let g = self.problem.grid();
        let n = g.cells();
        let rate = g.face_to_nodes(&w.rate);
        let dbar: Vec<f64> = w.faces.iter().map(|f| f.dbar).collect();
        let dbar = g.face_to_nodes(&dbar);
        let loads = self.loads.borrow();
        (0..=n)
            .map(|i| {
                let (c, _) = self.problem.rheology.normal_factor(dbar[i], &w.a[i]);
                self.problem
                    .rheology
                    .pressure_closure(loads.node_load[i], rate[i], c)
                    .map(|cl| cl.pressure)
                    .map_err(|diagnosis| LocatedDiagnosis {
                        height: g.nodes()[i],
                        diagnosis,
                    })
            })
            .collect()
    }

    /// The steady solver's diagnosis for the orientation of `y`: `Some` if no
    /// steady flowing state exists for it (see [`model::Layer::steady_face_shear`])
    /// under the loads of the time last set. The top shear stress is the
    /// given one, or, for a Couette cell driven at a speed and a chute, the
    /// mean over the faces of `y` of `σ_f − ρ g sin γ (h − y_f)` (uniform,
    /// `τ`, at steady state); a negative one (a reversed wall, a chute) is
    /// the mirror image of a positive one, which the steady inversion
    /// handles. `None` with a prescribed velocity, where the rheology is not
    /// solved.
    pub fn steady_diagnosis(&self, y: &[f64]) -> Option<LocatedDiagnosis> {
        if !self.momentum {
            return None;
        }
        let problem = self.current_problem();
        let tau = match problem.top_shear_stress() {
            Some(t) => t,
            None => match self.face_stresses(y) {
                Ok(s) => match &self.annulus {
                    Some(an) => an.wall_stress(&s),
                    None => {
                        let faces = problem.grid().faces();
                        let weight = problem.bulk_density * problem.body_force().0;
                        let h = problem.height();
                        s.iter()
                            .zip(faces)
                            .map(|(s, y)| s - weight * (h - y))
                            .sum::<f64>()
                            / s.len() as f64
                    }
                },
                Err(d) => return Some(d),
            },
        };
        let n = problem.grid().cells();
        let mut v = vec![0.0; n + 1];
        let mut a = vec![SymTensor::isotropic(); n + 1];
        self.layout.unpack(y, &mut v, &mut a);
        problem.steady_face_shear(&a, tau).err()
    }

    /// Face shear stresses (Pa) at `y` (feature `testing`).
    #[cfg(feature = "testing")]
    pub fn face_stress(&self, y: &[f64]) -> Result<Vec<f64>, LocatedDiagnosis> {
        self.face_stresses(y)
    }

    /// Face shear stresses (Pa) at `y`.
    fn face_stresses(&self, y: &[f64]) -> Result<Vec<f64>, LocatedDiagnosis> {
        let mut w = self.work.borrow_mut();
        let w = &mut *w;
        self.evaluate_faces(y, w, false)?;
        Ok(w.faces.iter().map(|f| f.stress).collect())
    }
}
