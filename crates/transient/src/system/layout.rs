//! Where the unknowns sit: which orientation components are unknowns
//! ([`Components`]) and the place of each node's unknowns in the state
//! vector ([`Layout`]), with the packing and unpacking of node fields.

use model::{Layer, VelocityField};
use orientation::{Sym6, SymTensor, WallCondition, NCOMP};
use std::cell::Cell;

/// Which orientation components are unknowns.
///
/// In the layer's shear `L = v' i⊗j` the in-plane components
/// `(A_xx, A_yy, A_zz, A_xy)` never feel `A_xz, A_yz`, and the out-of-plane
/// ones obey a linear homogeneous law: from a start and walls without them
/// (`A_xz = A_yz = 0`, every named wall tensor and the isotropic start) they
/// stay exactly zero (docs/model.md Sec. 1). The trace is conserved, so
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
    pub(crate) fn for_problem(problem: &Layer, start: &[SymTensor]) -> Self {
        let walls = [&problem.orientation.bed, &problem.orientation.top];
        let walls_ok = walls.iter().all(|w| match w {
            WallCondition::Fixed(a) | WallCondition::Jump { wall: a, .. } => a.is_in_plane(),
            WallCondition::ZeroFlux => true,
        });
        if walls_ok && start.iter().all(SymTensor::is_in_plane) {
            Components::InPlane
        } else {
            Components::Full
        }
    }

    /// Where the unknowns sit in [`Sym6`] (the rows kept of a full residual).
    pub(crate) fn positions(self) -> &'static [usize] {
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
    pub(crate) fn expand(self, x: &[f64]) -> Sym6 {
        match self {
            Components::Full => Sym6::from_column_slice(&x[..NCOMP]),
            Components::InPlane => Sym6::new(x[0], x[1], 1.0 - x[0] - x[1], x[2], 0.0, 0.0),
        }
    }

    /// The unknowns of the tensor (or tensor rate) `x` into `out[..count]`,
    /// the inverse of [`Components::expand`] on admissible tensors.
    #[inline]
    pub(crate) fn restrict(self, x: &Sym6, out: &mut [f64]) {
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
    pub(crate) fn expand_linear(self, dx: &[f64]) -> Sym6 {
        match self {
            Components::Full => Sym6::from_column_slice(&dx[..NCOMP]),
            Components::InPlane => Sym6::new(dx[0], dx[1], -dx[0] - dx[1], dx[2], 0.0, 0.0),
        }
    }

    /// The change of the tensor per unit change of unknown `m`, `∂A/∂x_m`.
    pub(crate) fn direction(self, m: usize) -> Sym6 {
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
    /// The velocity of each node that is not an unknown (m/s; 0 elsewhere),
    /// at `t = 0`.
    pub fixed_velocity: Vec<f64>,
    /// The top wall's speed now (m/s), where it is prescribed: a drive
    /// changes it in time ([`Layout::set_top_speed`]).
    top_speed: Cell<f64>,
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
    pub(crate) fn with_components(problem: &Layer, components: Components) -> Self {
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
            let top_wall = if i == n {
                match problem.top_boundary() {
                    // At t = 0: a drive may scale the speed in time.
                    model::TopBoundary::Speed(_) => problem.geometry_at(0.0).top_speed(),
                    // A chute's second wall without slip holds the grains at rest.
                    model::TopBoundary::WallAtRest { slip: 0.0 } => Some(0.0),
                    _ => None,
                }
            } else {
                None
            };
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
        let top_speed = Cell::new(fixed_velocity[n]);
        Self {
            velocity,
            fixed_velocity,
            top_speed,
            orientation,
            components,
            fixed,
            len,
        }
    }

    /// The largest number of unknowns of one node.
    pub(crate) fn node_unknowns(&self) -> usize {
        (0..self.velocity.len())
            .map(|i| {
                usize::from(self.velocity[i].is_some())
                    + self.orientation[i].map_or(0, |_| self.components.count())
            })
            .max()
            .unwrap_or(0)
    }

    /// The velocity of node `i` (m/s) in state `y`.
    #[inline(always)]
    pub(crate) fn velocity_of(&self, i: usize, y: &[f64]) -> f64 {
        match self.velocity[i] {
            Some(k) => y[k],
            None if i + 1 == self.velocity.len() => self.top_speed.get(),
            None => self.fixed_velocity[i],
        }
    }

    /// Move the top wall at `speed` (m/s) from now on (a drive's value); only
    /// where the top wall's speed is prescribed.
    pub(crate) fn set_top_speed(&self, speed: f64) {
        if self.velocity.last().is_some_and(Option::is_none) {
            self.top_speed.set(speed);
        }
    }

    /// Node fields from a state vector (prescribed values filled in).
    pub(crate) fn unpack(&self, y: &[f64], v: &mut [f64], a: &mut [SymTensor]) {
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
