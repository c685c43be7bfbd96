//! Why a command failed, by kind (the CLI maps each kind to an exit code),
//! and the sentences that explain a diagnosis.

use model::{Geometry, Layer, LocatedDiagnosis};
use rheology::ShearDiagnosis;
use rodflow_scenario::ScenarioError;
use std::path::Path;

/// A failed command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Failure {
    /// Invalid input (scenario, sweep or resumed file, command line).
    Input(String),
    /// No steady flow exists: a physical diagnosis.
    Diagnosis(String),
    /// Anything else: I/O, a solver that did not converge.
    Other(String),
}

impl Failure {
    /// The message, without a prefix.
    pub fn message(&self) -> &str {
        match self {
            Failure::Input(m) | Failure::Diagnosis(m) | Failure::Other(m) => m,
        }
    }

    /// A scenario error of the file at `path` (a read error names the file itself).
    pub fn scenario(path: &Path, e: ScenarioError) -> Failure {
        match e {
            ScenarioError::Read { .. } => Failure::Input(e.to_string()),
            _ => Failure::Input(format!("{}: {e}", path.display())),
        }
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.message())
    }
}

impl std::error::Error for Failure {}

/// "no steady flow: at y = … m (y/h = …) <reason>. <hint>"
pub fn diagnosis_sentence(located: &LocatedDiagnosis, problem: &Layer) -> String {
    let h = problem.height();
    let couette = matches!(problem.geometry, Geometry::Couette { .. });
    let hint = match (located.diagnosis, couette) {
        (ShearDiagnosis::Static { .. }, false) => {
            "The slope is too gentle for this material to flow; \
             `rodflow check` prints the range of slopes that flow."
        }
        (ShearDiagnosis::Runaway { .. }, false) => {
            "The slope is too steep for a steady flow; \
             `rodflow check` prints the range of slopes that flow."
        }
        (ShearDiagnosis::Static { .. }, true) => {
            "The wall's shear stress is too small for the normal stress: the cell does not shear."
        }
        (ShearDiagnosis::Runaway { .. }, true) => {
            "The wall's shear stress is too large for the normal stress: no steady shear carries it."
        }
    };
    format!(
        "no steady flow: at y = {} m (y/h = {}) {}. {hint}",
        significant(located.height),
        significant(located.height / h),
        located.diagnosis
    )
}

/// A number with about four significant digits, in plain notation where
/// that reads well.
pub fn significant(x: f64) -> String {
    if x == 0.0 {
        "0".to_owned()
    } else if (1e-3..1e4).contains(&x.abs()) {
        let decimals = (3 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}
