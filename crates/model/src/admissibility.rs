//! Whether a result is a state of the model (docs/model.md Sec. 7.1): `A`
//! an orientation tensor (unit trace, eigenvalues in `[0, 1]`, Sec. 2.4),
//! the velocity and the pressure finite and the pressure non-negative.
//! Every steady result and every snapshot of a run is checked against a
//! tolerance tied to the solver's; the worst values are recorded in the
//! result files.

use orientation::{eigenvalues, SymTensor};

/// The worst values of a profile (or of several, merged), each with the
/// height where it occurs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Admissibility {
    /// `max |tr A − 1|` (dimensionless) and its height (m).
    pub trace_error: (f64, f64),
    /// The smallest eigenvalue of `A` and its height (m).
    pub eigenvalue_min: (f64, f64),
    /// The largest eigenvalue of `A` and its height (m).
    pub eigenvalue_max: (f64, f64),
    /// The smallest pressure (Pa) and its height (m); `+∞` without a
    /// pressure field.
    pub pressure_min_pa: (f64, f64),
    /// The largest pressure (Pa), the scale of the pressure's tolerance.
    pub pressure_max_pa: f64,
    /// The first non-finite value: the field's name and its height (m).
    pub non_finite: Option<(&'static str, f64)>,
    /// The time of the profile (s), NaN for a steady one; after
    /// [`Admissibility::merge`], that of the latest profile merged.
    pub time_s: f64,
}

impl Default for Admissibility {
    /// Nothing seen: the neutral element of [`Admissibility::merge`].
    fn default() -> Self {
        Admissibility {
            trace_error: (0.0, f64::NAN),
            eigenvalue_min: (f64::INFINITY, f64::NAN),
            eigenvalue_max: (f64::NEG_INFINITY, f64::NAN),
            pressure_min_pa: (f64::INFINITY, f64::NAN),
            pressure_max_pa: 0.0,
            non_finite: None,
            time_s: f64::NAN,
        }
    }
}

/// How a result fails to be a state of the model.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    /// What is wrong, e.g. "smallest eigenvalue of A is -1.2e-3 (allowed ≥ -1e-9)".
    pub what: String,
    /// Where (m).
    pub height_m: f64,
    /// When (s); NaN for a steady result.
    pub time_s: f64,
}

/// The worst values of a result that passed the check, and the tolerance
/// it was checked against (both written into the result files).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checked {
    /// The worst values.
    pub worst: Admissibility,
    /// The tolerance of [`Admissibility::violation`] (dimensionless).
    pub tolerance: f64,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} at y = {:.4e} m", self.what, self.height_m)?;
        if self.time_s.is_finite() {
            write!(f, ", t = {:.4e} s", self.time_s)?;
        }
        Ok(())
    }
}

impl Admissibility {
    /// The worst values of one profile at the node heights `heights_m`
    /// (absent fields are empty slices), at time `time_s` (NaN if steady).
    pub fn of(
        heights_m: &[f64],
        velocity_m_s: &[f64],
        pressure_pa: &[f64],
        orientation: &[SymTensor],
        time_s: f64,
    ) -> Self {
        let mut worst = Admissibility {
            time_s,
            ..Admissibility::default()
        };
        let mut note_non_finite = |name, i: usize| {
            worst.non_finite.get_or_insert((name, heights_m[i]));
        };
        for (i, v) in velocity_m_s.iter().enumerate() {
            if !v.is_finite() {
                note_non_finite("velocity", i);
            }
        }
        for (i, p) in pressure_pa.iter().enumerate() {
            if !p.is_finite() {
                note_non_finite("pressure", i);
            }
        }
        for (i, a) in orientation.iter().enumerate() {
            if a.0.iter().any(|c| !c.is_finite()) {
                note_non_finite("orientation tensor A", i);
            }
        }
        for (&p, &y) in pressure_pa.iter().zip(heights_m) {
            if p.is_finite() {
                if p < worst.pressure_min_pa.0 {
                    worst.pressure_min_pa = (p, y);
                }
                worst.pressure_max_pa = worst.pressure_max_pa.max(p);
            }
        }
        for (a, &y) in orientation.iter().zip(heights_m) {
            if a.0.iter().any(|c| !c.is_finite()) {
                continue;
            }
            let trace = (a.trace() - 1.0).abs();
            if trace > worst.trace_error.0 || worst.trace_error.1.is_nan() {
                worst.trace_error = (trace, y);
            }
            let ev = eigenvalues(a);
            if ev[0] < worst.eigenvalue_min.0 {
                worst.eigenvalue_min = (ev[0], y);
            }
            if ev[2] > worst.eigenvalue_max.0 {
                worst.eigenvalue_max = (ev[2], y);
            }
        }
        worst
    }

    /// The worse of `self` and `other`, value by value (the worst over a
    /// history of snapshots); the time becomes `other`'s.
    pub fn merge(&mut self, other: &Admissibility) {
        if other.trace_error.0 > self.trace_error.0 || self.trace_error.1.is_nan() {
            self.trace_error = other.trace_error;
        }
        if other.eigenvalue_min.0 < self.eigenvalue_min.0 {
            self.eigenvalue_min = other.eigenvalue_min;
        }
        if other.eigenvalue_max.0 > self.eigenvalue_max.0 {
            self.eigenvalue_max = other.eigenvalue_max;
        }
        if other.pressure_min_pa.0 < self.pressure_min_pa.0 {
            self.pressure_min_pa = other.pressure_min_pa;
        }
        self.pressure_max_pa = self.pressure_max_pa.max(other.pressure_max_pa);
        if self.non_finite.is_none() {
            self.non_finite = other.non_finite;
        }
        self.time_s = other.time_s;
    }

    /// `self` as [`Checked`] if it has no [`Admissibility::violation`]
    /// within `tolerance`, else the violation.
    pub fn check(self, tolerance: f64) -> Result<Checked, Violation> {
        match self.violation(tolerance) {
            Some(v) => Err(v),
            None => Ok(Checked {
                worst: self,
                tolerance,
            }),
        }
    }

    /// The first way in which the profile is not a state of the model,
    /// within `tolerance` (dimensionless; the pressure's is `tolerance`
    /// times the largest pressure): a non-finite value, `|tr A − 1|`, an
    /// eigenvalue outside `[0, 1]`, a negative pressure.
    pub fn violation(&self, tolerance: f64) -> Option<Violation> {
        let at = |what: String, height_m| {
            Some(Violation {
                what,
                height_m,
                time_s: self.time_s,
            })
        };
        if let Some((name, y)) = self.non_finite {
            return at(format!("the {name} is not finite"), y);
        }
        let (trace, y) = self.trace_error;
        if trace > tolerance {
            return at(
                format!("|tr A − 1| is {trace:.3e} (allowed ≤ {tolerance:.1e})"),
                y,
            );
        }
        let (low, y) = self.eigenvalue_min;
        if low < -tolerance {
            return at(
                format!("the smallest eigenvalue of A is {low:.3e} (allowed ≥ −{tolerance:.1e})"),
                y,
            );
        }
        let (high, y) = self.eigenvalue_max;
        if high > 1.0 + tolerance {
            return at(
                format!("the largest eigenvalue of A is {high:.6} (allowed ≤ 1 + {tolerance:.1e})"),
                y,
            );
        }
        let (p, y) = self.pressure_min_pa;
        let p_tol = tolerance * self.pressure_max_pa;
        if p < -p_tol {
            return at(
                format!("the pressure is {p:.3e} Pa (allowed ≥ −{p_tol:.1e} Pa)"),
                y,
            );
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn heights() -> Vec<f64> {
        vec![0.0, 0.1, 0.2]
    }

    #[test]
    fn an_admissible_profile_has_no_violation_and_its_worst_values() {
        let a = [
            SymTensor::flat_bed(),
            SymTensor::isotropic(),
            SymTensor::from_components([0.6, 0.1, 0.3, 0.1, 0.0, 0.0]),
        ];
        let w = Admissibility::of(&heights(), &[0.0, 1.0, 2.0], &[2.0, 1.0, 0.0], &a, f64::NAN);
        assert_eq!(w.violation(1e-9), None);
        // The flat bed's eigenvalue across the bed is exactly 0.
        assert_eq!(w.eigenvalue_min, (0.0, 0.0));
        assert_eq!(w.pressure_min_pa, (0.0, 0.2));
        assert_eq!(w.pressure_max_pa, 2.0);
        // 0.6, 0.1 with A_xy = 0.1: 0.35 + hypot(0.25, 0.1).
        let high = 0.35 + 0.25f64.hypot(0.1);
        assert!((w.eigenvalue_max.0 - high).abs() < 1e-15 && w.eigenvalue_max.1 == 0.2);
    }

    #[test]
    fn each_violation_is_named_with_its_height_and_time() {
        let ok = SymTensor::isotropic();
        let negative = SymTensor::from_components([0.7, -0.01, 0.31, 0.0, 0.0, 0.0]);
        let w = Admissibility::of(&heights(), &[], &[], &[ok, negative, ok], 12.5);
        let v = w.violation(1e-9).expect("a negative eigenvalue");
        assert_eq!((v.height_m, v.time_s), (0.1, 12.5));
        assert!(
            v.what.contains("smallest eigenvalue of A is -1.000e-2"),
            "{v}"
        );
        assert!(
            v.to_string()
                .ends_with("at y = 1.0000e-1 m, t = 1.2500e1 s"),
            "{v}"
        );
        // Within a tolerance wider than the defect, none.
        assert_eq!(w.violation(0.02), None);

        let trace = SymTensor::from_components([0.4, 0.4, 0.4, 0.0, 0.0, 0.0]);
        let w = Admissibility::of(&heights(), &[], &[], &[ok, ok, trace], f64::NAN);
        let v = w.violation(1e-9).unwrap();
        assert!(v.what.starts_with("|tr A − 1| is 2.000e-1"), "{v}");
        assert_eq!(v.height_m, 0.2);

        let w = Admissibility::of(&heights(), &[0.0, f64::NAN, 1.0], &[], &[], f64::NAN);
        assert_eq!(
            w.violation(1e-9).unwrap().what,
            "the velocity is not finite"
        );

        let w = Admissibility::of(&heights(), &[], &[10.0, -1.0, 0.0], &[], f64::NAN);
        let v = w.violation(1e-9).unwrap();
        assert!(v.what.starts_with("the pressure is -1.000e0 Pa"), "{v}");
    }

    #[test]
    fn merging_keeps_the_worst_values() {
        let ok = SymTensor::isotropic();
        let bent = SymTensor::from_components([0.9, 0.0, 0.1, 0.0, 0.0, 0.0]);
        let mut all = Admissibility::default();
        all.merge(&Admissibility::of(
            &heights(),
            &[],
            &[],
            &[ok, bent, ok],
            1.0,
        ));
        all.merge(&Admissibility::of(&heights(), &[], &[], &[ok, ok, ok], 2.0));
        assert_eq!(all.eigenvalue_max, (0.9, 0.1));
        assert_eq!(all.eigenvalue_min, (0.0, 0.1));
        assert_eq!(all.time_s, 2.0);
        assert_eq!(all.violation(1e-9), None);
    }
}
