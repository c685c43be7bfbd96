//! The semi-discrete transient system `dy/dt = F(y)` on the vertex-centred
//! grid (MODEL.md Secs. 5–6), its analytic Jacobian and the Jacobian's
//! structural pattern.
//!
//! # Unknowns
//!
//! Per node `i`, in this order: the velocity `v_i` (m/s), then the
//! orientation unknowns of [`Components`]: the in-plane `[A_xx, A_yy, A_xy]`
//! wherever that is exact (no out-of-plane wall or start tensor), else all
//! six components `[xx, yy, zz, xy, xz, yz]`. Left out (they
//! are not unknowns): `v_0` under no slip (`ν_t = 0`, then `v_0 = 0`), the
//! top wall's `v_N` in a Couette cell driven at a speed, and the orientation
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
//! # Face quantities (MODEL.md Sec. 6)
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
//! Momentum in flux form at a velocity node `i ≥ 1` (MODEL.md Sec. 5):
//! `ρ vol_i dv_i/dt = σ_{i+1/2} − σ_{i−1/2} + ρ g sin γ vol_i`, with
//! `σ_{N+1/2} = τ` on top (0 at a free surface; the top wall's shear stress
//! in a Couette cell driven by a stress, where `g = 0`). With slip (`ν_t > 0`) node 0 is an
//! unknown too, with the bed traction of the slip law in place of the missing
//! left face: `ρ vol_0 dv_0/dt = σ_{1/2} − v_0/ν_t + ρ g sin γ vol_0`. Summing
//! the balances at steady state gives `σ_f = ρ g sin γ (h − y_f)` at every face
//! and `v_0 = ν_t ρ g sin γ h`, exactly what the steady solver assumes.
//!
//! Orientation, Eq. (2.6) in the flux form of
//! [`orientation::OrientationBalance`]: `dA_i/dt = R_i / vol_i`, with the face
//! shear `v'_f` and the face rate `D'_f = |D|_ε,f`.

use model::{Layer, LocatedDiagnosis, VelocityField};
use orientation::{NodeJacobian, Sym6, SymTensor, WallCondition, NCOMP};
use rheology::{FrictionLaw, ShearDiagnosis};
use std::cell::RefCell;

/// Unknowns per node when both velocity and orientation are free.
pub const FIELDS_PER_NODE: usize = 1 + NCOMP;

/// Which orientation components are unknowns.
///
/// In the layer's shear `L = v' i⊗j` the in-plane components
/// `(A_xx, A_yy, A_zz, A_xy)` never feel `A_xz, A_yz`, and the out-of-plane
/// ones obey a linear homogeneous law: from a start and walls without them
/// (`A_xz = A_yz = 0`, every named wall tensor and the isotropic start) they
/// stay exactly zero (MODEL.md Sec. 1). The trace is conserved, so
/// `A_zz = 1 − A_xx − A_yy`. [`Components::InPlane`] keeps only
/// `(A_xx, A_yy, A_xy)` as unknowns: the same solution, with the trace held
/// by construction and four unknowns per node instead of seven.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Components {
    /// All six components `[xx, yy, zz, xy, xz, yz]`.
    Full,
    /// `[xx, yy, xy]`; `A_zz = 1 − A_xx − A_yy`, `A_xz = A_yz = 0`.
    InPlane,
}

/// Positions in [`Sym6`] of the unknowns of [`Components::InPlane`].
const IN_PLANE: [usize; 3] = [0, 1, 3];
/// Positions in [`Sym6`] of the unknowns of [`Components::Full`].
const ALL: [usize; NCOMP] = [0, 1, 2, 3, 4, 5];

impl Components {
    /// The smallest set for a problem and a start: in-plane when no wall
    /// tensor and no starting tensor has an out-of-plane component.
    pub fn for_problem(problem: &Layer, start: &[SymTensor]) -> Self {
        let in_plane = |a: &SymTensor| a.0[4] == 0.0 && a.0[5] == 0.0;
        let walls = [&problem.orientation.bed, &problem.orientation.top];
        let walls_ok = walls.iter().all(|w| match w {
            WallCondition::Fixed(a) | WallCondition::Jump { wall: a, .. } => in_plane(a),
            WallCondition::ZeroFlux => true,
        });
        if walls_ok && start.iter().all(in_plane) {
            Components::InPlane
        } else {
            Components::Full
        }
    }

    /// Where the unknowns sit in [`Sym6`] (the rows kept of a full residual).
    pub fn positions(self) -> &'static [usize] {
        match self {
            Components::Full => &ALL,
            Components::InPlane => &IN_PLANE,
        }
    }

    /// Number of orientation unknowns per node.
    pub fn count(self) -> usize {
        self.positions().len()
    }

    /// The tensor of the unknowns `x` (its first [`Components::count`] entries).
    #[inline]
    pub fn expand(self, x: &[f64]) -> Sym6 {
        match self {
            Components::Full => Sym6::from_column_slice(&x[..NCOMP]),
            Components::InPlane => Sym6::new(x[0], x[1], 1.0 - x[0] - x[1], x[2], 0.0, 0.0),
        }
    }

    /// The unknowns of the tensor (or tensor rate) `x` into `out[..count]`,
    /// the inverse of [`Components::expand`] on admissible tensors.
    #[inline]
    pub fn restrict(self, x: &Sym6, out: &mut [f64]) {
        match self {
            Components::Full => out[..NCOMP].copy_from_slice(x.as_slice()),
            Components::InPlane => {
                for (o, &c) in out.iter_mut().zip(&IN_PLANE) {
                    *o = x[c];
                }
            }
        }
    }

    /// The tensor perturbation of the unknowns' perturbations `dx`.
    pub fn expand_linear(self, dx: &[f64]) -> Sym6 {
        match self {
            Components::Full => Sym6::from_column_slice(&dx[..NCOMP]),
            Components::InPlane => Sym6::new(dx[0], dx[1], -dx[0] - dx[1], dx[2], 0.0, 0.0),
        }
    }

    /// The change of the tensor per unit change of unknown `m`, `∂A/∂x_m`.
    pub fn direction(self, m: usize) -> Sym6 {
        let mut unit = [0.0; NCOMP];
        unit[m] = 1.0;
        self.expand_linear(&unit)
    }
}

/// Where each node's unknowns sit in the state vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Index of `v_i` in the state, `None` if `v_i` is prescribed.
    pub velocity: Vec<Option<usize>>,
    /// The velocity of each node that is not an unknown (m/s; 0 elsewhere).
    pub fixed_velocity: Vec<f64>,
    /// Index of the first orientation unknown of node `i`, `None` if fixed.
    pub orientation: Vec<Option<usize>>,
    /// Which components are unknowns.
    pub components: Components,
    /// The fixed orientation of each node, where there is one.
    pub fixed: Vec<Option<SymTensor>>,
    /// Length of the state vector.
    pub len: usize,
}

impl Layout {
    /// The layout of a problem started from rest: see the module documentation.
    pub fn new(problem: &Layer) -> Self {
        let rest = [SymTensor::isotropic()];
        Self::with_components(problem, Components::for_problem(problem, &rest))
    }

    /// The layout of a problem with the orientation unknowns `components`.
    pub fn with_components(problem: &Layer, components: Components) -> Self {
        let nc = components.count();
        let n = problem.grid().cells();
        let mut velocity = Vec::with_capacity(n + 1);
        let mut fixed_velocity = vec![0.0; n + 1];
        let mut orientation = Vec::with_capacity(n + 1);
        let mut fixed = Vec::with_capacity(n + 1);
        let mut len = 0;
        let prescribed = match &problem.physics.velocity {
            VelocityField::Prescribed(v) => Some(v),
            VelocityField::Momentum => None,
        };
        for i in 0..=n {
            let top_wall = if i == n { problem.top_speed() } else { None };
            match (prescribed, top_wall) {
                (Some(v), _) => {
                    velocity.push(None);
                    fixed_velocity[i] = v[i];
                }
                (None, Some(u)) => {
                    velocity.push(None);
                    fixed_velocity[i] = u;
                }
                (None, None) if i > 0 || problem.slip > 0.0 => {
                    velocity.push(Some(len));
                    len += 1;
                }
                (None, None) => velocity.push(None),
            }
            // Without orientation, the isotropic A stands in (η = 0: unused).
            let f = if problem.physics.orientation {
                problem.orientation.fixed_value(i)
            } else {
                Some(SymTensor::isotropic())
            };
            fixed.push(f);
            if f.is_none() {
                orientation.push(Some(len));
                len += nc;
            } else {
                orientation.push(None);
            }
        }
        Self {
            velocity,
            fixed_velocity,
            orientation,
            components,
            fixed,
            len,
        }
    }

    /// The largest number of unknowns of one node.
    pub fn node_unknowns(&self) -> usize {
        (0..self.velocity.len())
            .map(|i| {
                usize::from(self.velocity[i].is_some())
                    + self.orientation[i].map_or(0, |_| self.components.count())
            })
            .max()
            .unwrap_or(0)
    }

    /// The velocity of node `i` (m/s) in state `y`.
    pub fn velocity_of(&self, i: usize, y: &[f64]) -> f64 {
        self.velocity[i].map_or(self.fixed_velocity[i], |k| y[k])
    }

    /// Node fields from a state vector (prescribed values filled in).
    pub fn unpack(&self, y: &[f64], v: &mut [f64], a: &mut [SymTensor]) {
        // The component set chosen once, not at every node.
        match self.components {
            Components::Full => self.unpack_with(Components::Full, y, v, a),
            Components::InPlane => self.unpack_with(Components::InPlane, y, v, a),
        }
    }

    /// [`Layout::unpack`] with the component set as a constant after inlining.
    #[inline(always)]
    fn unpack_with(&self, components: Components, y: &[f64], v: &mut [f64], a: &mut [SymTensor]) {
        for i in 0..self.velocity.len() {
            v[i] = self.velocity_of(i, y);
            a[i] = match self.orientation[i] {
                Some(k) => SymTensor(components.expand(&y[k..])),
                None => self.fixed[i].expect("a node is either free or fixed"),
            };
        }
    }

    /// The state vector of node fields (prescribed entries are dropped).
    pub fn pack(&self, v: &[f64], a: &[SymTensor]) -> Vec<f64> {
        let mut y = vec![0.0; self.len];
        for i in 0..self.velocity.len() {
            if let Some(k) = self.velocity[i] {
                y[k] = v[i];
            }
            if let Some(k) = self.orientation[i] {
                self.components.restrict(&a[i].0, &mut y[k..]);
            }
        }
        y
    }
}

/// MODEL.md Sec. 6: the regularised rate `|D|_ε = sqrt(v'²/2 + ε²)` and the
/// direction `D̄_xy = v'/(2 |D|_ε)` of a face with shear `v'` (`eps2 = ε²`).
#[inline(always)]
fn rate_and_direction(shear: f64, eps2: f64) -> (f64, f64) {
    let rate = regularised_rate(shear, eps2);
    (rate, 0.5 * shear / rate)
}

/// `|D|_ε = sqrt(v'²/2 + ε²)` of a face with shear `v'` (`eps2 = ε²`).
#[inline(always)]
fn regularised_rate(shear: f64, eps2: f64) -> f64 {
    (0.5 * shear * shear + eps2).sqrt()
}

/// Values at one face.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Face {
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

/// The Jacobian data at the state it was computed for, reused by every
/// Jacobian-vector product at the same state (diffsol builds the sparse
/// Jacobian from one product per colour, all at the same state).
#[derive(Clone, Debug)]
struct JacCache {
    state: Vec<f64>,
    valid: bool,
    faces: Vec<Face>,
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

/// The discretised transient problem.
pub struct System<'p> {
    problem: &'p Layer,
    epsilon: f64,
    layout: Layout,
    face_load: Vec<f64>,
    node_load: Vec<f64>,
    /// Body force along the layer, `g sin γ` (m/s²).
    g_sin: f64,
    /// `1/ρ` (m³/kg).
    inverse_density: f64,
    /// Shear stress on the top face (Pa), where `v_N` is an unknown.
    top_stress: f64,
    /// Acceleration scale of the steady measure (m/s²).
    accel: f64,
    /// `d sqrt(ρ_s)`: the inertia number is `I = |D| d sqrt(ρ_s) / sqrt(p)`.
    k_rate: f64,
    /// Whether the velocity is solved (else the faces are fixed, set once).
    momentum: bool,
    /// Whether the orientation is solved.
    evolve: bool,
    /// Whether the stress depends on `A` (the Jacobian's velocity rows have
    /// orientation columns).
    feedback: bool,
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
            face_load: g.faces().iter().map(|&y| problem.normal_load(y)).collect(),
            node_load: g.nodes().iter().map(|&y| problem.normal_load(y)).collect(),
            g_sin: problem.body_force().0,
            inverse_density: 1.0 / problem.bulk_density,
            top_stress: problem.top_shear_stress().unwrap_or(0.0),
            accel: problem.acceleration_scale(),
            k_rate: problem.rheology.inertia_scale(),
            momentum: problem.solves_momentum(),
            evolve: problem.physics.orientation,
            feedback: problem.feedback(),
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

    /// The face's shear `v'`, regularised rate `|D|_ε` and direction `D̄_xy`.
    fn kinematics(&self, f: usize, v: &[f64]) -> Face {
        let s = (v[f + 1] - v[f]) * self.problem.grid().inverse_widths()[f];
        let (rate, dbar) = rate_and_direction(s, self.epsilon * self.epsilon);
        Face {
            shear: s,
            rate,
            dbar,
            ..Face::default()
        }
    }

    /// The number of structural non-zeros of the Jacobian.
    pub fn jacobian_nonzeros(&self) -> usize {
        let mut k = 0;
        self.visit_jacobian(None, |_, _, _| k += 1);
        k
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
    pub fn failure(&self) -> Option<LocatedDiagnosis> {
        *self.failure.borrow()
    }

    /// Forget a recorded failure.
    pub fn clear_failure(&self) {
        *self.failure.borrow_mut() = None;
    }

    /// Face values (and, with `derivatives`, the stress derivatives).
    fn face(
        &self,
        f: usize,
        kinematics: (f64, f64, f64),
        a: &[SymTensor],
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
        let closure = rheo.pressure_closure_of_inertia_rate(self.face_load[f], big_k, c)?;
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

    /// Unpack `y` and evaluate all faces into `w` (not the orientation balance).
    fn evaluate_faces(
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
        for f in 0..n {
            let kinematics = (w.shear[f], w.rate[f], w.dbar[f]);
            w.faces[f] = self
                .face(f, kinematics, &w.a, derivatives)
                .map_err(|diagnosis| LocatedDiagnosis {
                    height: self.problem.grid().faces()[f],
                    diagnosis,
                })?;
        }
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
    pub fn rhs_values(&self, y: &[f64], out: &mut [f64]) -> bool {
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
                    } else {
                        self.top_stress
                    };
                    let left = if i > 0 {
                        w.faces[i - 1].stress
                    } else {
                        // Slip law v_0 = ν_t σ_bed: the bed traction (only reached for ν_t > 0).
                        w.v[0] / p.slip
                    };
                    let dv = (right - left) * inv_vols[i] * self.inverse_density + self.g_sin;
                    out[k] = dv;
                    if MONITOR {
                        monitor.residual = monitor.residual.max(dv.abs() / self.accel);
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
                    let da = w.residual[i] * inv_vols[i];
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
    pub fn scaled_rate(&self, y: &[f64], dydt: &[f64]) -> f64 {
        let g = self.problem.grid();
        let n = g.cells();
        let lay = &self.layout;
        let eps2 = self.epsilon * self.epsilon;
        let inverse_widths = g.inverse_widths();
        let inverse_accel = 1.0 / self.accel;
        let count = lay.components.count();
        // Face rates in one pass, each face once.
        let mut v_prev = lay.velocity_of(0, y);
        let mut rate_left = 0.0;
        let mut r: f64 = 0.0;
        #[allow(clippy::needless_range_loop)] // i indexes nodes, face i and the layout
        for i in 0..=n {
            let rate_right = if i < n {
                let v_next = lay.velocity_of(i + 1, y);
                let s = (v_next - v_prev) * inverse_widths[i];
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

    /// Fill the Jacobian cache at `y` if it is not already for `y`.
    fn ensure_jacobian(&self, y: &[f64]) -> bool {
        let mut cache = self.cache.borrow_mut();
        if cache.valid && cache.state.as_slice() == y {
            return true;
        }
        let mut w = self.work.borrow_mut();
        let w = &mut *w;
        match self.evaluate(y, w, true) {
            Ok(()) => {
                cache.state.copy_from_slice(y);
                cache.faces.copy_from_slice(&w.faces);
                cache.node_jac.copy_from_slice(&w.node_jac);
                cache.valid = true;
                true
            }
            Err(d) => {
                *self.failure.borrow_mut() = Some(d);
                cache.valid = false;
                false
            }
        }
    }

    /// The Jacobian-vector product `J(y) δ` into `out`, from the analytic
    /// derivatives. Every structural dependence enters as a product (no
    /// branch on values), so a NaN in `δ` reaches every entry of `out` that
    /// structurally depends on it: this is how diffsol detects the pattern.
    pub fn jac_mul(&self, y: &[f64], delta: &[f64], out: &mut [f64]) {
        if !self.ensure_jacobian(y) {
            out.fill(f64::NAN);
            return;
        }
        let cache = self.cache.borrow();
        let p = self.problem;
        let g = p.grid();
        let n = g.cells();
        let vols = g.volumes();
        let widths = g.widths();
        let lay = &self.layout;
        let dv = |i: usize| lay.velocity[i].map_or(0.0, |k| delta[k]);
        let da = |i: usize| {
            lay.orientation[i].map_or(Sym6::zeros(), |k| lay.components.expand_linear(&delta[k..]))
        };
        // Face perturbations: δv'_f, δ|D|_ε,f = D̄_xy δv'_f, δσ_f.
        let mut d_shear = vec![0.0; n];
        let mut d_stress = vec![0.0; n];
        let mut dv_prev = dv(0);
        let mut da_prev = da(0);
        for f in 0..n {
            let dv_next = dv(f + 1);
            let da_next = da(f + 1);
            let face = &cache.faces[f];
            let ds = (dv_next - dv_prev) / widths[f];
            d_shear[f] = ds;
            d_stress[f] = face.dstress_dshear * ds;
            if self.feedback {
                d_stress[f] += face.dstress_da.dot(&((da_prev + da_next) * 0.5));
            }
            dv_prev = dv_next;
            da_prev = da_next;
        }
        let diffusion = p.orientation.alpha > 0.0;
        #[allow(clippy::needless_range_loop)] // i indexes nodes, faces i−1 and i, and the layout
        for i in 0..=n {
            if let Some(k) = lay.velocity[i] {
                // The top stress τ is given: no perturbation.
                let right = if i < n { d_stress[i] } else { 0.0 };
                let left = if i > 0 {
                    d_stress[i - 1]
                } else {
                    dv(0) / p.slip
                };
                out[k] = (right - left) / (p.bulk_density * vols[i]);
            }
            if let Some(k) = lay.orientation[i] {
                let nj = &cache.node_jac[i];
                let mut r: Sym6 = nj.diag * da(i);
                if i > 0 {
                    let ds = d_shear[i - 1];
                    r += nj.d_shear[0] * ds + nj.d_rate[0] * (cache.faces[i - 1].dbar * ds);
                    if diffusion {
                        r += da(i - 1) * nj.lower;
                    }
                }
                if i < n {
                    let ds = d_shear[i];
                    r += nj.d_shear[1] * ds + nj.d_rate[1] * (cache.faces[i].dbar * ds);
                    if diffusion {
                        r += da(i + 1) * nj.upper;
                    }
                }
                lay.components.restrict(&(r / vols[i]), &mut out[k..]);
            }
        }
    }

    /// The analytic structural pattern of the Jacobian, as (row, column)
    /// pairs sorted by column then row (the order of a CSC matrix): velocity
    /// rows couple the unknowns of nodes `i−1..=i+1` (all of `v` and `A`);
    /// orientation rows couple `v` of nodes `i−1..=i+1` (through the two
    /// adjacent face rates), all of `A_i` (dense 6×6) and, when `α > 0`, the
    /// same component of `A_{i±1}`.
    pub fn pattern(&self) -> Vec<(usize, usize)> {
        let mut nz = Vec::new();
        self.visit_jacobian(None, |row, col, _| nz.push((row, col)));
        nz
    }

    /// The Jacobian `∂F/∂y` at `y` as the values of the CSC matrix with the
    /// pattern [`System::pattern`], in that order, assembled directly from the
    /// analytic derivatives (the same ones [`System::jac_mul`] applies). On a
    /// failure of the pressure closure the values are NaN (so the Newton
    /// iteration fails and the step is retried smaller) and `false` is
    /// returned.
    pub fn jacobian_values(&self, y: &[f64], values: &mut [f64]) -> bool {
        if !self.ensure_jacobian(y) {
            values.fill(f64::NAN);
            return false;
        }
        let cache = self.cache.borrow();
        let mut k = 0;
        self.visit_jacobian(Some(&cache), |_, _, value| {
            values[k] = value;
            k += 1;
        });
        debug_assert_eq!(k, values.len(), "the values fill the pattern");
        true
    }

    /// Visit the structural entries of the Jacobian column by column, the
    /// rows of a column ascending (CSC order), with their values from `cache`
    /// (zero without one). One routine gives both the pattern and the values,
    /// so that the two cannot disagree.
    ///
    /// The unknowns of node `j` enter the residuals of nodes `j−1..=j+1` only:
    /// `v_j` through the shear rates of faces `j−1` and `j`, which carry the
    /// stresses of those faces (velocity rows) and the production terms of
    /// the nodes on either side (orientation rows); `A_j` through the face
    /// orientations of the same faces (velocity rows), the local balance of
    /// node `j` (dense 6×6) and the diffusion of the neighbours.
    fn visit_jacobian(&self, cache: Option<&JacCache>, mut emit: impl FnMut(usize, usize, f64)) {
        let p = self.problem;
        let g = p.grid();
        let n = g.cells();
        let vols = g.volumes();
        let widths = g.widths();
        let lay = &self.layout;
        let rows = lay.components.positions();
        let diffusion = p.orientation.alpha > 0.0;
        let rho = p.bulk_density;
        // ∂v'_f/∂v_j.
        let dshear = |f: usize, j: usize| {
            if j == f + 1 {
                1.0 / widths[f]
            } else if j == f {
                -1.0 / widths[f]
            } else {
                0.0
            }
        };
        // The velocity residual of node i from the face-stress derivatives
        // `dsig(f)` (faces i−1 and i) and the bed traction's `bed`.
        let vel_row = |i: usize, dsig: &dyn Fn(usize) -> f64, bed: f64| {
            let right = if i < n { dsig(i) } else { 0.0 };
            let left = if i > 0 { dsig(i - 1) } else { bed };
            (right - left) / (rho * vols[i])
        };
        for j in 0..=n {
            let near = j.saturating_sub(1)..=(j + 1).min(n);
            if let Some(col) = lay.velocity[j] {
                let dsig =
                    |f: usize| cache.map_or(0.0, |c| c.faces[f].dstress_dshear * dshear(f, j));
                for i in near.clone() {
                    if let Some(row) = lay.velocity[i] {
                        // Slip law: the bed traction v_0/ν_t (v_0 is an unknown only for ν_t > 0).
                        let bed = if i == 0 && j == 0 { 1.0 / p.slip } else { 0.0 };
                        emit(row, col, cache.map_or(0.0, |_| vel_row(i, &dsig, bed)));
                    }
                    if let Some(row) = lay.orientation[i] {
                        let r = cache.map_or(Sym6::zeros(), |c| {
                            let nj = &c.node_jac[i];
                            let mut r = Sym6::zeros();
                            if i > 0 {
                                r += (nj.d_shear[0] + nj.d_rate[0] * c.faces[i - 1].dbar)
                                    * dshear(i - 1, j);
                            }
                            if i < n {
                                r +=
                                    (nj.d_shear[1] + nj.d_rate[1] * c.faces[i].dbar) * dshear(i, j);
                            }
                            r / vols[i]
                        });
                        for (m, &c) in rows.iter().enumerate() {
                            emit(row + m, col, r[c]);
                        }
                    }
                }
            }
            if let Some(col0) = lay.orientation[j] {
                for m in 0..rows.len() {
                    let col = col0 + m;
                    let dir = lay.components.direction(m);
                    // The face orientation is the mean of the two nodes.
                    let dsig = |f: usize| {
                        cache.map_or(0.0, |c| {
                            if j == f || j == f + 1 {
                                0.5 * c.faces[f].dstress_da.dot(&dir)
                            } else {
                                0.0
                            }
                        })
                    };
                    for i in near.clone() {
                        if let Some(row) = lay.velocity[i].filter(|_| self.feedback) {
                            emit(row, col, cache.map_or(0.0, |_| vel_row(i, &dsig, 0.0)));
                        }
                        if let Some(row) = lay.orientation[i] {
                            if i == j {
                                let d = cache
                                    .map_or(Sym6::zeros(), |c| c.node_jac[i].diag * dir / vols[i]);
                                for (l, &r) in rows.iter().enumerate() {
                                    emit(row + l, col, d[r]);
                                }
                            } else if diffusion {
                                let value = cache.map_or(0.0, |c| {
                                    let nj = &c.node_jac[i];
                                    (if j < i { nj.lower } else { nj.upper }) / vols[i]
                                });
                                emit(row + m, col, value);
                            }
                        }
                    }
                }
            }
        }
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
        (0..=n)
            .map(|i| {
                let (c, _) = self.problem.rheology.normal_factor(dbar[i], &w.a[i]);
                self.problem
                    .rheology
                    .pressure_closure(self.node_load[i], rate[i], c)
                    .map(|cl| cl.pressure)
                    .map_err(|diagnosis| LocatedDiagnosis {
                        height: g.nodes()[i],
                        diagnosis,
                    })
            })
            .collect()
    }

    /// The steady solver's diagnosis for the orientation of `y`: `Some` if no
    /// steady flowing state exists for it (see [`model::Layer::steady_face_shear`]).
    /// The top shear stress is the given one, or, for a Couette cell driven
    /// at a speed, the mean face stress of `y` (uniform at steady state).
    /// `None` with a prescribed velocity, where the rheology is not solved.
    pub fn steady_diagnosis(&self, y: &[f64]) -> Option<LocatedDiagnosis> {
        if !self.momentum {
            return None;
        }
        let tau = match self.problem.top_shear_stress() {
            Some(t) => t,
            None => match self.face_stress(y) {
                Ok(s) => s.iter().sum::<f64>() / s.len() as f64,
                Err(d) => return Some(d),
            },
        };
        let n = self.problem.grid().cells();
        let mut v = vec![0.0; n + 1];
        let mut a = vec![SymTensor::isotropic(); n + 1];
        self.layout.unpack(y, &mut v, &mut a);
        self.problem.steady_face_shear(&a, tau).err()
    }

    /// Face shear stresses (Pa) at `y`.
    pub fn face_stress(&self, y: &[f64]) -> Result<Vec<f64>, LocatedDiagnosis> {
        let mut w = self.work.borrow_mut();
        let w = &mut *w;
        self.evaluate_faces(y, w, false)?;
        Ok(w.faces.iter().map(|f| f.stress).collect())
    }
}
