//! The transient system as diffsol [`OdeEquations`] with a declared sparsity
//! pattern and a directly assembled Jacobian.
//!
//! diffsol's closure builder (`OdeBuilder::rhs_implicit`) only knows a
//! Jacobian-vector product: it finds the pattern by pushing NaN through one
//! product per unknown and assembles every Jacobian from one product per
//! colour. Both are exact but cost far more than writing the entries from the
//! analytic derivatives, which [`System::jacobian_values`] does in the CSC
//! order of [`System::pattern`].

use crate::block::{SharedJacobian, MARKER};
use crate::system::System;
use diffsol::{
    op::OpStatistics, ConstantOp, FaerContext, FaerSparseMat, FaerVec, Matrix, NonLinearOp,
    NonLinearOpJacobian, OdeEquations, OdeEquationsRef, Op, ParameterisedOp, UnitCallable, Vector,
    VectorCommon,
};
use faer::sparse::SymbolicSparseColMat;
use std::cell::RefCell;
use std::rc::Rc;

/// The matrix type of the integrator.
pub(crate) type Mat = FaerSparseMat<f64>;

/// The equations `dy/dt = F(y)`, `y(t0) = y0` of a [`System`].
pub(crate) struct Equations<'s, 'p> {
    sys: &'s System<'p>,
    y0: Vec<f64>,
    /// The Jacobian sparsity declared to diffsol: the full pattern, or with
    /// a shared Jacobian only the marker.
    sparsity: SymbolicSparseColMat<usize>,
    shared: Option<Rc<SharedJacobian>>,
    ctx: FaerContext,
    stats: RefCell<OpStatistics>,
}

impl<'s, 'p> Equations<'s, 'p> {
    /// The equations of `sys` starting from `y0`. With `share`, the Jacobian
    /// goes to a [`SharedJacobian`] (see [`Equations::shared_jacobian`]) and
    /// diffsol sees only the marker; without, diffsol gets the full Jacobian.
    pub(crate) fn new(sys: &'s System<'p>, y0: Vec<f64>, share: bool) -> Self {
        let n = sys.len();
        let (col_ptr, row_idx) = sys.csc_pattern();
        let (m_row, m_col) = MARKER;
        let (sparsity, shared) = if share && n > m_row.max(m_col) {
            let marker_ptr = (0..=n).map(|c| usize::from(c > m_col)).collect();
            let marker = SymbolicSparseColMat::new_checked(n, n, marker_ptr, None, vec![m_row]);
            let values = RefCell::new(vec![0.0; row_idx.len()]);
            let shared = SharedJacobian {
                col_ptr,
                row_idx,
                values,
            };
            (marker, Some(Rc::new(shared)))
        } else {
            let full = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
            (full, None)
        };
        Self {
            sys,
            y0,
            sparsity,
            shared,
            ctx: FaerContext::default(),
            stats: RefCell::new(OpStatistics::default()),
        }
    }
}

impl Equations<'_, '_> {
    /// The shared Jacobian, if the equations were built with one.
    pub(crate) fn shared_jacobian(&self) -> Option<Rc<SharedJacobian>> {
        self.shared.clone()
    }
}

impl Op for Equations<'_, '_> {
    type T = f64;
    type V = FaerVec<f64>;
    type M = Mat;
    type C = FaerContext;
    fn nstates(&self) -> usize {
        self.sys.len()
    }
    fn nout(&self) -> usize {
        self.sys.len()
    }
    fn nparams(&self) -> usize {
        0
    }
    fn context(&self) -> &FaerContext {
        &self.ctx
    }
    fn statistics(&self) -> OpStatistics {
        self.stats.borrow().clone()
    }
}

/// The right-hand side `F(y)` with its Jacobian.
pub(crate) struct Rhs<'a, 's, 'p> {
    eqn: &'a Equations<'s, 'p>,
}

/// The initial state.
pub(crate) struct Init<'a, 's, 'p> {
    eqn: &'a Equations<'s, 'p>,
}

macro_rules! impl_op {
    ($name:ident) => {
        impl Op for $name<'_, '_, '_> {
            type T = f64;
            type V = FaerVec<f64>;
            type M = Mat;
            type C = FaerContext;
            fn nstates(&self) -> usize {
                self.eqn.nstates()
            }
            fn nout(&self) -> usize {
                self.eqn.nout()
            }
            fn nparams(&self) -> usize {
                0
            }
            fn context(&self) -> &FaerContext {
                &self.eqn.ctx
            }
            fn statistics(&self) -> OpStatistics {
                self.eqn.statistics()
            }
        }
    };
}
impl_op!(Rhs);
impl_op!(Init);

impl NonLinearOp for Rhs<'_, '_, '_> {
    fn call_inplace(&self, x: &FaerVec<f64>, t: f64, y: &mut FaerVec<f64>) {
        self.eqn.stats.borrow_mut().increment_call();
        self.eqn.sys.set_time(t);
        y.for_each_batch_host([x], |y, [x], _| {
            self.eqn.sys.rhs_values(x, y);
        });
    }
}

impl NonLinearOpJacobian for Rhs<'_, '_, '_> {
    fn jac_mul_inplace(&self, x: &FaerVec<f64>, t: f64, v: &FaerVec<f64>, y: &mut FaerVec<f64>) {
        self.eqn.stats.borrow_mut().increment_jac_mul();
        self.eqn.sys.set_time(t);
        y.for_each_batch_host([x, v], |y, [x, v], _| self.eqn.sys.jac_mul(x, v, y));
    }
    fn jacobian_inplace(&self, x: &FaerVec<f64>, t: f64, y: &mut Mat) {
        self.eqn.stats.borrow_mut().increment_matrix();
        self.eqn.sys.set_time(t);
        let x = x.clone_as_vec();
        match &self.eqn.shared {
            None => {
                for block in y.inner_mut() {
                    self.eqn.sys.jacobian_values(&x, block.val_mut());
                }
            }
            Some(shared) => {
                self.eqn
                    .sys
                    .jacobian_values(&x, &mut shared.values.borrow_mut());
                // The marker: diffsol's I − cJ then holds c there.
                for block in y.inner_mut() {
                    block.val_mut().fill(-1.0);
                }
            }
        }
    }
    fn jacobian_sparsity(&self) -> Option<SymbolicSparseColMat<usize>> {
        Some(self.eqn.sparsity.clone())
    }
}

impl ConstantOp for Init<'_, '_, '_> {
    fn call_inplace(&self, _t: f64, y: &mut FaerVec<f64>) {
        y.for_each_batch_host([], |y, [], _| y.copy_from_slice(&self.eqn.y0));
    }
}

type Unit<'a> = ParameterisedOp<'a, UnitCallable<Mat>>;

impl<'a, 's, 'p> OdeEquationsRef<'a> for Equations<'s, 'p> {
    type Mass = Unit<'a>;
    type Rhs = Rhs<'a, 's, 'p>;
    type Root = Unit<'a>;
    type Init = Init<'a, 's, 'p>;
    type Out = Unit<'a>;
    type Reset = Unit<'a>;
}

impl OdeEquations for Equations<'_, '_> {
    fn rhs(&self) -> <Self as OdeEquationsRef<'_>>::Rhs {
        Rhs { eqn: self }
    }
    fn mass(&self) -> Option<<Self as OdeEquationsRef<'_>>::Mass> {
        None
    }
    fn init(&self) -> <Self as OdeEquationsRef<'_>>::Init {
        Init { eqn: self }
    }
    fn set_params(&mut self, _p: &FaerVec<f64>) {
        // The system has no parameters.
    }
    fn get_params(&self, _p: &mut FaerVec<f64>) {
        // The system has no parameters.
    }
}

/// The slice of a (single-batch) diffsol vector.
pub(crate) fn slice_of(v: &FaerVec<f64>) -> &[f64] {
    v.inner()
        .col(0)
        .try_as_col_major()
        .expect("a vector is contiguous")
        .as_slice()
}
