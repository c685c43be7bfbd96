//! Symmetric 3×3 tensors stored as six components.

use nalgebra::{Matrix3, SMatrix, SVector};

/// Number of independent components of a symmetric 3×3 tensor.
pub const NCOMP: usize = 6;

/// Component order used everywhere in rodflow: `[xx, yy, zz, xy, xz, yz]`.
pub const COMPONENT_NAMES: [&str; NCOMP] = ["xx", "yy", "zz", "xy", "xz", "yz"];

/// Row/column index pairs of the six stored components, in storage order.
pub const COMPONENT_INDICES: [(usize, usize); NCOMP] =
    [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

/// Six components of a symmetric tensor, in the order of [`COMPONENT_NAMES`].
pub type Sym6 = SVector<f64, NCOMP>;

/// Derivative of one six-component quantity with respect to another.
pub type Jac6 = SMatrix<f64, NCOMP, NCOMP>;

/// A symmetric 3×3 tensor (orientation tensor, rate of deformation, ...).
///
/// Stored as six independent components; the full matrix is built on demand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymTensor(pub Sym6);

impl SymTensor {
    /// The tensor seen in the mirror `x → −x`: the components with one `x`
    /// index (`xy`, `xz`) change sign. The law maps a flow onto its mirror
    /// image, so a layer sheared backwards is the mirror of one sheared
    /// forwards.
    pub fn mirrored_x(&self) -> SymTensor {
        let mut m = *self;
        m.0[3] = -m.0[3];
        m.0[4] = -m.0[4];
        m
    }

    /// The isotropic orientation `I/3`.
    pub fn isotropic() -> Self {
        Self::from_components([1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0, 0.0, 0.0, 0.0])
    }

    /// The tensor of a flat bed in the `xz` plane, `(i⊗i + k⊗k)/2`, Eq. (4.11).
    pub fn flat_bed() -> Self {
        Self::from_components([0.5, 0.0, 0.5, 0.0, 0.0, 0.0])
    }

    /// From components `[xx, yy, zz, xy, xz, yz]`.
    pub fn from_components(c: [f64; NCOMP]) -> Self {
        Self(Sym6::from(c))
    }

    /// From a full matrix; only the upper triangle is read.
    pub fn from_matrix(m: &Matrix3<f64>) -> Self {
        let mut c = Sym6::zeros();
        for (k, &(i, j)) in COMPONENT_INDICES.iter().enumerate() {
            c[k] = m[(i, j)];
        }
        Self(c)
    }

    /// The full symmetric matrix.
    pub fn to_matrix(&self) -> Matrix3<f64> {
        let c = &self.0;
        Matrix3::new(c[0], c[3], c[4], c[3], c[1], c[5], c[4], c[5], c[2])
    }

    /// Component `(i, j)` of the full matrix.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        let k = COMPONENT_INDICES
            .iter()
            .position(|&p| p == (i, j))
            .expect("index pair within 0..3");
        self.0[k]
    }

    /// Trace.
    pub fn trace(&self) -> f64 {
        self.0[0] + self.0[1] + self.0[2]
    }

    /// Whether `A_xz = A_yz = 0`: a tensor of the layer's shear plane,
    /// whose eigen-data has a closed form and whose in-plane unknowns
    /// (`A_xx, A_yy, A_xy`) say all.
    pub fn is_in_plane(&self) -> bool {
        self.0[4] == 0.0 && self.0[5] == 0.0
    }

    /// Double contraction `A:B = tr(A Bᵀ)`.
    pub fn contract(&self, other: &SymTensor) -> f64 {
        let (a, b) = (&self.0, &other.0);
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + 2.0 * (a[3] * b[3] + a[4] * b[4] + a[5] * b[5])
    }

    /// The unit basis tensor of storage component `k` (off-diagonal ones are
    /// symmetric: ones at `(i, j)` and `(j, i)`), used to build Jacobians.
    pub fn basis(k: usize) -> Self {
        let mut c = Sym6::zeros();
        c[k] = 1.0;
        Self(c)
    }

    /// The mirror image under the reflection `y → −y` (`R = diag(1, −1, 1)`,
    /// `R A R`): `A_xy` and `A_yz` change sign, the other components stay.
    pub fn reflected_y(&self) -> Self {
        Self(reflect_y(&self.0))
    }
}

/// The reflection `y → −y` of six components (of a tensor, or of a gradient
/// `∂f/∂A`, which transforms alike): components `xy` and `yz` change sign.
pub fn reflect_y(c: &Sym6) -> Sym6 {
    // 0 − x rather than −x: a zero stays +0 (printed as 0, not −0).
    let mut r = *c;
    r[3] = 0.0 - r[3];
    r[5] = 0.0 - r[5];
    r
}

/// Symmetric part of a 3×3 matrix, `(M + Mᵀ)/2`.
pub fn sym_part(m: &Matrix3<f64>) -> Matrix3<f64> {
    (m + m.transpose()) * 0.5
}

/// Skew part of a 3×3 matrix, `(M − Mᵀ)/2`.
pub fn skew_part(m: &Matrix3<f64>) -> Matrix3<f64> {
    (m - m.transpose()) * 0.5
}
