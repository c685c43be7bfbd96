//! A drive that changes in time (docs/model.md Sec. 6.1): a value given at
//! times, linear in between, constant before the first time and after the
//! last. A time given twice is a step: the value jumps there, and from that
//! time on the second value holds.

/// A piecewise-linear table of a value over time.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeTable {
    times: Vec<f64>,
    values: Vec<f64>,
}

impl TimeTable {
    /// The table of `values` at `times` (s): the same number of each, at
    /// least one, every number finite, the times at or after 0 and not
    /// decreasing, no time more than twice. The error says which rule fails.
    pub fn new(times: Vec<f64>, values: Vec<f64>) -> Result<Self, String> {
        if times.is_empty() || times.len() != values.len() {
            return Err(format!(
                "needs as many values as times, at least one ({} times, {} values)",
                times.len(),
                values.len()
            ));
        }
        if let Some(t) = times.iter().find(|t| !(t.is_finite() && **t >= 0.0)) {
            return Err(format!("the times must be finite and >= 0 s, got {t}"));
        }
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(format!("the values must be finite, got {v}"));
        }
        for (k, w) in times.windows(2).enumerate() {
            if w[1] < w[0] {
                return Err(format!(
                    "the times must not decrease: {} s then {} s",
                    w[0], w[1]
                ));
            }
            if k + 2 < times.len() && times[k + 2] == w[0] {
                return Err(format!("the time {} s is given three times", w[0]));
            }
        }
        Ok(Self { times, values })
    }

    /// The value at time `t` (s); at a step, the value after it.
    pub fn at(&self, t: f64) -> f64 {
        // The last point at or before t (the second of a repeated time).
        let after = self.times.partition_point(|&s| s <= t);
        if after == 0 {
            return self.values[0];
        }
        if after == self.times.len() {
            return self.values[after - 1];
        }
        let (t0, t1) = (self.times[after - 1], self.times[after]);
        let (v0, v1) = (self.values[after - 1], self.values[after]);
        v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    }

    /// The times (s) where the value's slope or the value itself changes:
    /// an integrator stops there.
    pub fn breakpoints(&self) -> &[f64] {
        &self.times
    }

    /// The time (s) after which the value no longer changes.
    pub fn last_change(&self) -> f64 {
        *self.times.last().expect("a table has at least one time")
    }

    /// Every value the table takes (its extremes bound it).
    pub fn values(&self) -> &[f64] {
        &self.values
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_between_points_constant_outside_and_steps_take_the_later_value() {
        let t = TimeTable::new(vec![1.0, 3.0, 3.0, 5.0], vec![2.0, 4.0, -4.0, -2.0]).unwrap();
        assert_eq!(t.at(0.0), 2.0);
        assert_eq!(t.at(2.0), 3.0);
        assert_eq!(t.at(3.0 - 1e-12).signum(), 1.0);
        assert_eq!(t.at(3.0), -4.0);
        assert_eq!(t.at(4.0), -3.0);
        assert_eq!(t.at(9.0), -2.0);
        assert_eq!(t.last_change(), 5.0);
    }

    #[test]
    fn bad_tables_say_why() {
        let bad = |t: Vec<f64>, v: Vec<f64>| TimeTable::new(t, v).unwrap_err();
        assert!(bad(vec![], vec![]).contains("at least one"));
        assert!(bad(vec![0.0], vec![1.0, 2.0]).contains("as many"));
        assert!(bad(vec![2.0, 1.0], vec![1.0, 1.0]).contains("decrease"));
        assert!(bad(vec![1.0, 1.0, 1.0], vec![1.0, 2.0, 3.0]).contains("three"));
        assert!(bad(vec![-1.0], vec![1.0]).contains(">= 0"));
        assert!(bad(vec![0.0], vec![f64::NAN]).contains("finite"));
    }
}
