//! The scenario error type and one small check per kind of rule.
//!
//! Every check names the field by its dotted path, shows the offending value
//! and states the allowed range, e.g. `orientation.alpha_bar = -0.01: must be >= 0`.

use std::fmt::{self, Display};
use std::path::PathBuf;

/// Why a scenario was rejected.
#[derive(Debug)]
pub enum ScenarioError {
    /// The scenario file could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// Not valid JSON, a value of the wrong type, an unknown or a missing
    /// field: serde's message, with the field's dotted path and the position.
    Parse {
        /// Dotted path of the field where parsing stopped (`"."` for the root).
        field: String,
        /// serde's message, which ends with `at line L column C`.
        message: String,
        /// The text is not JSON at all (a syntax error or an early end).
        syntax: bool,
        /// Line of the error in the JSON text (1-based; 0 if unknown).
        line: usize,
        /// Column of the error in the JSON text (1-based; 0 if unknown).
        column: usize,
    },
    /// A value outside its allowed range, or a missing or conflicting choice.
    Invalid {
        /// Dotted path of the field, e.g. `orientation.alpha_bar`.
        field: String,
        /// The value as given (or `missing`).
        value: String,
        /// The allowed range, and why where it is not obvious.
        rule: String,
    },
}

impl ScenarioError {
    /// A value of `field` outside its allowed range: `field = value: rule`.
    pub fn invalid(field: &str, value: impl Display, rule: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid {
            field: field.to_owned(),
            value: value.to_string(),
            rule: rule.into(),
        }
    }

    /// Dotted path of the offending field, where one is known.
    pub fn field(&self) -> Option<&str> {
        match self {
            ScenarioError::Read { .. } => None,
            ScenarioError::Parse { field, .. } | ScenarioError::Invalid { field, .. } => {
                Some(field)
            }
        }
    }

    /// Append an explanation to a range error (no effect on other kinds).
    pub(crate) fn because(mut self, reason: &str) -> Self {
        if let ScenarioError::Invalid { rule, .. } = &mut self {
            rule.push_str(": ");
            rule.push_str(reason);
        }
        self
    }

    /// From a serde_json error with the path where it happened.
    pub(crate) fn from_serde(err: serde_path_to_error::Error<serde_json::Error>) -> Self {
        // serde_path_to_error writes `?` for a segment it could not name
        // (e.g. where the text ends); keep the part that is known.
        let path = err.path().to_string();
        let known: Vec<&str> = path.split('.').take_while(|s| *s != "?").collect();
        let field = if known.is_empty() || known == [""] {
            ".".to_owned()
        } else {
            known.join(".")
        };
        Self::from_json(&field, err.into_inner())
    }

    /// From a serde_json error at the field `field`.
    pub(crate) fn from_json(field: &str, err: serde_json::Error) -> Self {
        ScenarioError::Parse {
            field: field.to_owned(),
            message: err.to_string(),
            syntax: err.is_syntax() || err.is_eof(),
            line: err.line(),
            column: err.column(),
        }
    }
}

impl Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScenarioError::Read { path, source } => {
                write!(f, "cannot read scenario {}: {source}", path.display())
            }
            ScenarioError::Parse {
                field,
                message,
                syntax,
                ..
            } => {
                let (what, place) = if *syntax {
                    ("malformed", "near")
                } else {
                    ("invalid", "in")
                };
                if field == "." {
                    write!(f, "{what} scenario JSON: {message}")
                } else {
                    write!(f, "{what} scenario JSON {place} {field}: {message}")
                }
            }
            ScenarioError::Invalid { field, value, rule } => write!(f, "{field} = {value}: {rule}"),
        }
    }
}

impl std::error::Error for ScenarioError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ScenarioError::Read { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Result of a check.
pub(crate) type Check<T> = Result<T, ScenarioError>;

/// A range error for `field`.
pub(crate) fn invalid(field: &str, value: impl Display, rule: impl Into<String>) -> ScenarioError {
    ScenarioError::invalid(field, value, rule)
}

/// A finite number (not NaN, not ±∞).
pub(crate) fn finite(field: &str, v: f64) -> Check<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(field, v, "must be a finite number"))
    }
}

/// A finite number `> 0`.
pub(crate) fn positive(field: &str, v: f64) -> Check<f64> {
    greater_than(field, v, 0.0, "0")
}

/// A finite number `>= 0`.
pub(crate) fn non_negative(field: &str, v: f64) -> Check<f64> {
    if finite(field, v)? >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(field, v, "must be >= 0"))
    }
}

/// A finite number `> bound`, where `bound_name` says what the bound is
/// (a number, or another field).
pub(crate) fn greater_than(field: &str, v: f64, bound: f64, bound_name: &str) -> Check<f64> {
    if finite(field, v)? > bound {
        Ok(v)
    } else {
        Err(invalid(field, v, format!("must be > {bound_name}")))
    }
}

/// A finite number `<= bound`, where `bound_name` says what the bound is.
pub(crate) fn at_most(field: &str, v: f64, bound: f64, bound_name: &str) -> Check<f64> {
    if finite(field, v)? <= bound {
        Ok(v)
    } else {
        Err(invalid(field, v, format!("must be <= {bound_name}")))
    }
}

/// A finite number in the open interval `(lo, hi)`.
pub(crate) fn in_open(field: &str, v: f64, lo: f64, hi: f64) -> Check<f64> {
    if finite(field, v)? > lo && v < hi {
        Ok(v)
    } else {
        Err(invalid(field, v, format!("must be in ({lo}, {hi})")))
    }
}

/// A finite number in the closed interval `[lo, hi]`.
pub(crate) fn in_closed(field: &str, v: f64, lo: f64, hi: f64) -> Check<f64> {
    if (lo..=hi).contains(&finite(field, v)?) {
        Ok(v)
    } else {
        Err(invalid(field, v, format!("must be in [{lo}, {hi}]")))
    }
}

/// A count in `[lo, hi]`.
pub(crate) fn count_in(field: &str, n: usize, lo: usize, hi: usize) -> Check<usize> {
    if (lo..=hi).contains(&n) {
        Ok(n)
    } else {
        Err(invalid(field, n, format!("must be in [{lo}, {hi}]")))
    }
}

/// A non-empty list of finite times, each `> 0`, strictly increasing and at
/// most `t_end` (named `transient.t_end_s`); an element is named `field[k]`.
pub(crate) fn snapshot_times(field: &str, times: &[f64], t_end: f64) -> Check<()> {
    if times.is_empty() {
        return Err(invalid(
            field,
            "[]",
            "must list at least one time (leave the field out for the default times)",
        ));
    }
    let mut previous = 0.0;
    for (k, &t) in times.iter().enumerate() {
        let name = format!("{field}[{k}]");
        let bound = if k == 0 {
            "0".to_owned()
        } else {
            format!("the previous time {previous}: the times must increase strictly")
        };
        greater_than(&name, t, previous, &bound)?;
        at_most(&name, t, t_end, &format!("transient.t_end_s = {t_end}"))?;
        previous = t;
    }
    Ok(())
}

/// Which of two alternative fields was given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Either<T> {
    /// The first alternative.
    First(T),
    /// The second alternative.
    Second(T),
}

/// Exactly one of two alternative fields (`a`, `b` are dotted paths).
pub(crate) fn exactly_one<T: Display>(
    a: (&str, Option<T>),
    b: (&str, Option<T>),
) -> Check<Either<T>> {
    match (a.1, b.1) {
        (Some(x), None) => Ok(Either::First(x)),
        (None, Some(y)) => Ok(Either::Second(y)),
        (None, None) => Err(invalid(
            a.0,
            "missing",
            format!("give exactly one of {} or {}", a.0, b.0),
        )),
        (Some(_), Some(y)) => Err(invalid(
            b.0,
            y,
            format!(
                "{} is also given: give exactly one of {} or {}",
                a.0, a.0, b.0
            ),
        )),
    }
}

/// Refuse a field that does not apply (`Some`) with the reason.
pub(crate) fn absent<T: std::fmt::Debug>(
    field: &str,
    value: &Option<T>,
    reason: &str,
) -> Check<()> {
    match value {
        None => Ok(()),
        Some(v) => Err(invalid(
            field,
            format!("{v:?}"),
            format!("not used: {reason}"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_field_value_and_range() {
        let e = non_negative("orientation.alpha_bar", -0.01).unwrap_err();
        assert_eq!(e.to_string(), "orientation.alpha_bar = -0.01: must be >= 0");
        let e = in_open("geometry.slope_deg", 95.0, 0.0, 90.0).unwrap_err();
        assert_eq!(e.to_string(), "geometry.slope_deg = 95: must be in (0, 90)");
        let e = positive("x", f64::NAN).unwrap_err();
        assert_eq!(e.to_string(), "x = NaN: must be a finite number");
    }

    #[test]
    fn snapshot_times_increase_strictly_up_to_t_end() {
        let f = "transient.snapshot_times_s";
        assert!(snapshot_times(f, &[0.5, 1.0, 10.0], 10.0).is_ok());
        let e = snapshot_times(f, &[], 10.0).unwrap_err();
        assert_eq!(e.field(), Some(f));
        let e = snapshot_times(f, &[0.0], 10.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "transient.snapshot_times_s[0] = 0: must be > 0"
        );
        let e = snapshot_times(f, &[1.0, 1.0], 10.0).unwrap_err();
        assert_eq!(e.field(), Some("transient.snapshot_times_s[1]"));
        assert!(e.to_string().contains("increase strictly"), "{e}");
        let e = snapshot_times(f, &[1.0, 20.0], 10.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "transient.snapshot_times_s[1] = 20: must be <= transient.t_end_s = 10"
        );
    }

    #[test]
    fn exactly_one_reports_missing_and_both() {
        let e = exactly_one::<f64>(("g.a", None), ("g.b", None)).unwrap_err();
        assert_eq!(e.field(), Some("g.a"));
        let e = exactly_one(("g.a", Some(1.0)), ("g.b", Some(2.0))).unwrap_err();
        assert_eq!(e.field(), Some("g.b"));
        assert_eq!(
            exactly_one(("g.a", Some(1.0)), ("g.b", None)).unwrap(),
            Either::First(1.0)
        );
    }
}
