//! Why a command failed, by kind (the CLI maps each kind to an exit code),
//! and the sentences that explain a diagnosis.

use model::{Geometry, Layer, LocatedDiagnosis};
use rheology::ShearDiagnosis;
use rodflow_scenario::ScenarioError;
use std::path::Path;

/// A failed command.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// Invalid input (scenario, sweep or resumed file, command line).
    Input(String),
    /// The request is physically impossible, or the result is not a state
    /// of the model: a diagnosis.
    Diagnosis(Diagnosis),
    /// Anything else: I/O, a solver that did not converge.
    Other(String),
}

/// What kind of diagnosis, by name (`Diagnosis.kind` in Python).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiagnosisKind {
    /// The stress ratio is at or below the static friction: no flow.
    Static,
    /// The friction cannot carry the load: the flow accelerates.
    Runaway,
    /// No shear where the orientation needs one.
    NoShear,
    /// The law does not settle (e.g. a homogeneous flow that tumbles).
    Unsettled,
    /// The result is not a state of the model (docs/model.md Sec. 7.1).
    Inadmissible,
}

impl DiagnosisKind {
    /// The kind's name: `static`, `runaway`, `no_shear`, `unsettled`, `inadmissible`.
    pub fn name(self) -> &'static str {
        match self {
            DiagnosisKind::Static => "static",
            DiagnosisKind::Runaway => "runaway",
            DiagnosisKind::NoShear => "no_shear",
            DiagnosisKind::Unsettled => "unsettled",
            DiagnosisKind::Inadmissible => "inadmissible",
        }
    }
}

/// A diagnosis: its kind, the height it names, and the sentence for the user.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnosis {
    /// What kind.
    pub kind: DiagnosisKind,
    /// Where (m above the bed), if it happens at one height.
    pub height_m: Option<f64>,
    /// The sentence.
    pub message: String,
}

impl Diagnosis {
    /// A diagnosis of `kind` at `height_m`.
    pub fn new(kind: DiagnosisKind, height_m: Option<f64>, message: impl Into<String>) -> Self {
        Self {
            kind,
            height_m,
            message: message.into(),
        }
    }

    /// The same diagnosis with its sentence rewritten by `f`.
    pub fn reworded(self, f: impl FnOnce(&str) -> String) -> Self {
        Self {
            message: f(&self.message),
            ..self
        }
    }

    /// The diagnosis of a located failure of the shear rheology in
    /// `problem` (its sentence names the height and a hint; without a
    /// layer, the bare location).
    pub fn located(located: &LocatedDiagnosis, problem: Option<&Layer>) -> Self {
        let kind = match located.diagnosis {
            ShearDiagnosis::Static { .. } => DiagnosisKind::Static,
            ShearDiagnosis::Runaway { .. } => DiagnosisKind::Runaway,
        };
        let sentence = match problem {
            Some(problem) => diagnosis_sentence(located, problem),
            None => located.to_string(),
        };
        Self::new(kind, Some(located.height), sentence)
    }
}

impl Failure {
    /// The message, without a prefix.
    pub fn message(&self) -> &str {
        match self {
            Failure::Input(m) | Failure::Other(m) => m,
            Failure::Diagnosis(d) => &d.message,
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
    if let Some(c) = problem.grid().cylinder() {
        return annular_diagnosis_sentence(located, c.outer_radius(), h);
    }
    let couette = matches!(problem.geometry, Geometry::Couette { .. });
    let hint = match (located.diagnosis, couette) {
        (ShearDiagnosis::Static { .. }, false) if problem.admits_static_zone() => {
            "The wall stress times the static friction holds the grains' weight across the \
             whole width (t_c P >= rho g W/2, t_c the yield stress ratio `rodflow check` prints): \
             the chute is jammed."
        }
        (ShearDiagnosis::Runaway { .. }, false) if problem.admits_static_zone() => {
            "The walls' friction cannot carry the grains' weight: they accelerate."
        }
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

/// "no steady flow: at r = … m ((R_o − r)/h = …) <reason>. <hint>" in an
/// annular cell (docs/model.md Sec. 13.6), located by its radius.
fn annular_diagnosis_sentence(located: &LocatedDiagnosis, outer_radius: f64, gap: f64) -> String {
    let hint = match located.diagnosis {
        ShearDiagnosis::Static { .. } => {
            "The inner cylinder's shear stress is too small to shear even the grains at \
             its wall: the whole gap is static (the yield radius is R_i or less; `rodflow \
             check` prints it)."
        }
        ShearDiagnosis::Runaway { .. } => {
            "The inner cylinder's shear stress is too large for the normal stress: no \
             steady shear carries it."
        }
    };
    format!(
        "no steady flow: at r = {} m ((R_o − r)/h = {}) {}. {hint}",
        significant(outer_radius - located.height),
        significant(located.height / gap),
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
