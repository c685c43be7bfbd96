//! The plain records a transient file is written from and read back into:
//! the run's status, a snapshot's node fields, a step's diagnostics, the
//! work counters, and which node fields a run has.
//!
//! They hold no HDF5 types, so a caller (and the solver behind it) needs
//! nothing of the file to fill them.

use model::measures::ProfileMeasures;
use orientation::SymTensor;

/// The root `status` attribute of a transient file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RunStatus {
    /// The run is going on, or was killed.
    Running,
    /// The run reached a steady state (`/steady` is then written too).
    Steady,
    /// The run reached `t_end` without becoming steady.
    TEnd,
    /// The run was stopped by a signal (or the user's request).
    Interrupted,
    /// No steady flow exists; the message (root attribute `diagnosis`) says
    /// where and why.
    Diagnosis(String),
    /// The run failed (integrator or I/O); the message is the root attribute
    /// `error`.
    Failed(String),
}

impl RunStatus {
    /// The value of the `status` attribute.
    pub fn name(&self) -> &'static str {
        match self {
            RunStatus::Running => "running",
            RunStatus::Steady => "steady",
            RunStatus::TEnd => "t_end",
            RunStatus::Interrupted => "interrupted",
            RunStatus::Diagnosis(_) => "diagnosis",
            RunStatus::Failed(_) => "failed",
        }
    }

    /// The attribute holding the status's message, and the message.
    pub(super) fn message(&self) -> Option<(&'static str, &str)> {
        match self {
            RunStatus::Diagnosis(m) => Some(("diagnosis", m)),
            RunStatus::Failed(m) => Some(("error", m)),
            _ => None,
        }
    }

    /// Whether a run with this status is over for good (a resume would have
    /// nothing to do).
    pub(super) fn is_final(name: &str) -> bool {
        matches!(name, "steady" | "t_end" | "diagnosis")
    }
}

/// The node fields of one snapshot, borrowed from the solver's state.
#[derive(Clone, Copy, Debug)]
pub struct SnapshotFields<'a> {
    /// Time (s).
    pub time_s: f64,
    /// Velocity at the nodes (m/s).
    pub velocity_m_s: &'a [f64],
    /// Pressure at the nodes (Pa).
    pub pressure_pa: &'a [f64],
    /// Orientation tensor at the nodes.
    pub orientation: &'a [SymTensor],
}

/// The last snapshot of a file, read back to resume from.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredSnapshot {
    /// Time (s).
    pub time_s: f64,
    /// Velocity at the nodes (m/s).
    pub velocity_m_s: Vec<f64>,
    /// Pressure at the nodes (Pa).
    pub pressure_pa: Vec<f64>,
    /// Orientation tensor at the nodes.
    pub orientation: Vec<SymTensor>,
}

/// One accepted step, as recorded in `/transient/steps`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRecord {
    /// Time at the end of the step (s).
    pub time_s: f64,
    /// Size of the next step (s).
    pub step_size_s: f64,
    /// Scaled time derivative (dimensionless; the run is steady when it
    /// falls below `transient.steady_tolerance`).
    pub residual: f64,
    /// Velocity of the free surface (m/s).
    pub surface_velocity_m_s: f64,
    /// Measures of the orientation profile.
    pub orientation: ProfileMeasures,
}

/// Work counters of a run, written as root attributes when it ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunStatistics {
    /// Accepted steps.
    pub steps: u64,
    /// Jacobian evaluations.
    pub jacobian_evaluations: u64,
    /// Factorisations of the iteration matrix.
    pub factorisations: u64,
    /// Whether the steady end was the steady state next to the run's state
    /// (docs/model.md Sec. 11.4, "The steady test").
    pub settled: bool,
    /// Wall time (s).
    pub wall_time_s: f64,
}

/// The node fields of a scene: what each node series of the layout shows,
/// so that [`Fields`] can leave out the series of an absent field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Field {
    /// Velocity and pressure (`v`, `p`).
    Velocity,
    /// The orientation tensor and its invariants (`A`, `theta`,
    /// `nematic_order`, `ordering`).
    Orientation,
}

/// Which node fields a run has: a scene with the orientation off has no
/// orientation series (`A`, `theta`, `nematic_order`, `ordering`), a
/// homogeneous scene (a single point) no velocity and pressure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fields {
    /// `v` and `p` are recorded.
    pub velocity: bool,
    /// `A` and its invariants are recorded.
    pub orientation: bool,
}

impl Default for Fields {
    fn default() -> Self {
        Self {
            velocity: true,
            orientation: true,
        }
    }
}

impl Fields {
    /// Whether the run records `field`.
    pub(super) fn has(self, field: Field) -> bool {
        match field {
            Field::Velocity => self.velocity,
            Field::Orientation => self.orientation,
        }
    }
}
