//! Test helpers: a small deterministic random generator and random admissible tensors.

use nalgebra::Matrix3;
use orientation::SymTensor;

/// xorshift64*: deterministic, dependency-free.
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in [-1, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    /// A random 3×3 matrix with entries in [-1, 1).
    pub fn matrix(&mut self) -> Matrix3<f64> {
        Matrix3::from_fn(|_, _| self.uniform())
    }

    /// A random admissible orientation tensor: `M Mᵀ / tr(M Mᵀ)` (symmetric,
    /// positive semi-definite, unit trace).
    pub fn orientation(&mut self) -> SymTensor {
        let m = self.matrix();
        let a = m * m.transpose();
        SymTensor::from_matrix(&(a / a.trace()))
    }
}
