//! A drive that changes in time (docs/model.md Sec. 6.1): a value given at
//! times, linear in between, constant before the first time and after the
//! last. A time given twice is a step: the value jumps there, and from that
//! time on the second value holds. A [`Drive`] applies such a table to a
//! layer's loads (a Couette wall's speed or stress, an incline's slope).

use crate::{CouetteDrive, Geometry};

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
            if w[1] > w[0] && w[1] - w[0] < TIME_RESOLUTION * w[1].abs().max(1.0) {
                return Err(format!(
                    "the times {} s and {} s are closer than {TIME_RESOLUTION:e} of their size: \
                     give a step as the same time twice",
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

    /// The linear piece of the table that holds just after `t` (s), up to
    /// the next time of the table: an integrator between two of its times
    /// evaluates this piece, so that a step at the end of the interval is
    /// seen only after it (the left limit there, not the value after).
    pub fn piece_after(&self, t: f64) -> Piece {
        let after = self.times.partition_point(|&s| s <= t);
        if after == 0 || after == self.times.len() {
            let value = self.values[after.saturating_sub(1)];
            return Piece {
                time: t,
                value,
                rate: 0.0,
            };
        }
        let (t0, t1) = (self.times[after - 1], self.times[after]);
        let (v0, v1) = (self.values[after - 1], self.values[after]);
        Piece {
            time: t0,
            value: v0,
            rate: (v1 - v0) / (t1 - t0),
        }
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

/// The smallest relative distance between two different times of a table
/// (of `max(1 s, t)`): an integrator cannot stop at two times closer than
/// this, nor at a time this close to where it is.
pub const TIME_RESOLUTION: f64 = 1e-9;

/// Where an integrator from `t0` to `t_end` (s) stops: the times of `table`
/// between them (each once, none within [`TIME_RESOLUTION`] of either
/// end), then `t_end`.
pub fn integration_stops(table: Option<&TimeTable>, t0: f64, t_end: f64) -> Vec<f64> {
    let apart = |a: f64, b: f64| (a - b).abs() >= TIME_RESOLUTION * a.abs().max(b.abs()).max(1.0);
    let mut stops: Vec<f64> = table
        .map(|t| t.breakpoints().to_vec())
        .unwrap_or_default()
        .into_iter()
        .filter(|&t| t > t0 && t < t_end && apart(t, t0) && apart(t, t_end))
        .collect();
    stops.dedup();
    stops.push(t_end);
    stops
}

/// One linear piece of a [`TimeTable`]: `value + rate (t − time)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece {
    /// Where the piece starts (s).
    pub time: f64,
    /// The value there.
    pub value: f64,
    /// Its change per second (1/s of the value).
    pub rate: f64,
}

impl Piece {
    /// The value at `t` (s).
    pub fn at(&self, t: f64) -> f64 {
        self.value + self.rate * (t - self.time)
    }
}

/// What a layer's [`Drive`] changes in time (docs/model.md Sec. 6.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriveTarget {
    /// A Couette cell's top wall (an annular cell's inner cylinder): its
    /// speed or its shear stress, whichever drives it, times the table's
    /// dimensionless value `s(t)` (`s = −1` a reversal, `s = 0` a stop).
    WallScale,
    /// An incline's slope `γ(t)`: the table's values are the slope (rad).
    Slope,
}

/// A layer's loads over time: a table applied to one of its drives.
#[derive(Clone, Debug, PartialEq)]
pub struct Drive {
    /// What the table changes.
    pub target: DriveTarget,
    /// The value over time.
    pub table: TimeTable,
}

impl Drive {
    /// The loads of `base` at time `t` (s): the slope, or the top wall's
    /// speed or stress scaled (at a step, the value after it).
    pub fn geometry_at(&self, base: &Geometry, t: f64) -> Geometry {
        self.geometry_with(base, self.table.at(t))
    }

    /// The loads of `base` with the drive's value `value`. A target that
    /// does not apply to `base`'s kind leaves it unchanged (a scenario never
    /// pairs them).
    pub fn geometry_with(&self, base: &Geometry, value: f64) -> Geometry {
        match (self.target, *base) {
            (DriveTarget::Slope, Geometry::Incline { gravity, .. }) => Geometry::Incline {
                slope: value,
                gravity,
            },
            (
                DriveTarget::WallScale,
                Geometry::Couette {
                    normal_stress,
                    drive,
                },
            ) => Geometry::Couette {
                normal_stress,
                drive: match drive {
                    CouetteDrive::Speed(u) => CouetteDrive::Speed(value * u),
                    CouetteDrive::ShearStress(tau) => CouetteDrive::ShearStress(value * tau),
                },
            },
            (
                DriveTarget::WallScale,
                Geometry::Annular {
                    inner_radius,
                    normal_stress,
                    drive,
                },
            ) => Geometry::Annular {
                inner_radius,
                normal_stress,
                drive: match drive {
                    CouetteDrive::Speed(u) => CouetteDrive::Speed(value * u),
                    CouetteDrive::ShearStress(tau) => CouetteDrive::ShearStress(value * tau),
                },
            },
            (_, other) => other,
        }
    }
}

impl std::fmt::Display for Drive {
    /// What changes, its values and its times, e.g. "the driven wall's speed
    /// times s(t) = [1, -1] at t = [20, 20] s".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let times = &self.table.times;
        match self.target {
            DriveTarget::WallScale => write!(
                f,
                "the driven wall's speed or stress times s(t) = {:?} at t = {times:?} s",
                self.table.values
            ),
            DriveTarget::Slope => {
                let degrees: Vec<f64> = self
                    .table
                    .values
                    .iter()
                    .map(|v| (v.to_degrees() * 1e9).round() / 1e9)
                    .collect();
                write!(f, "the slope {degrees:?} deg at t = {times:?} s")
            }
        }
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
    fn a_piece_holds_from_its_time_to_the_next_and_takes_the_left_limit_there() {
        let t = TimeTable::new(vec![1.0, 3.0, 3.0, 5.0], vec![2.0, 4.0, -4.0, -2.0]).unwrap();
        // Before the table, after it: constant.
        assert_eq!(t.piece_after(0.5).at(0.9), 2.0);
        assert_eq!(t.piece_after(5.0).at(7.0), -2.0);
        // The ramp from 1 s reaches 4 at 3 s, not the −4 after the step.
        let ramp = t.piece_after(1.0);
        assert_eq!((ramp.at(2.0), ramp.at(3.0)), (3.0, 4.0));
        // From the step on, the next ramp.
        let next = t.piece_after(3.0);
        assert_eq!(
            (next.at(3.0), next.at(4.0), next.at(5.0)),
            (-4.0, -3.0, -2.0)
        );
    }

    #[test]
    fn an_integrator_stops_at_the_times_inside_its_interval_then_at_its_end() {
        let t = TimeTable::new(vec![1.0, 3.0, 3.0, 5.0], vec![2.0, 4.0, -4.0, -2.0]).unwrap();
        assert_eq!(integration_stops(Some(&t), 1.0, 4.0), [3.0, 4.0]);
        assert_eq!(integration_stops(Some(&t), 0.0, 9.0), [1.0, 3.0, 5.0, 9.0]);
        assert_eq!(integration_stops(None, 0.0, 9.0), [9.0]);
        // A time within the resolution of the end is the end.
        let near = TimeTable::new(vec![5.0, 5.0, 39.99999999999999], vec![1.0, -1.0, 0.0]).unwrap();
        assert_eq!(integration_stops(Some(&near), 0.0, 40.0), [5.0, 40.0]);
    }

    #[test]
    fn a_drive_changes_only_its_target() {
        let table = TimeTable::new(vec![1.0, 1.0], vec![1.0, -1.0]).unwrap();
        let wall = Drive {
            target: DriveTarget::WallScale,
            table: table.clone(),
        };
        let couette = Geometry::Couette {
            normal_stress: 100.0,
            drive: CouetteDrive::Speed(0.5),
        };
        assert_eq!(wall.geometry_at(&couette, 0.5), couette);
        assert_eq!(
            wall.geometry_at(&couette, 1.0),
            Geometry::Couette {
                normal_stress: 100.0,
                drive: CouetteDrive::Speed(-0.5)
            }
        );
        let slope = Drive {
            target: DriveTarget::Slope,
            table: TimeTable::new(vec![0.0, 2.0], vec![0.4, 0.5]).unwrap(),
        };
        let incline = Geometry::Incline {
            slope: 0.4,
            gravity: 9.81,
        };
        let Geometry::Incline { slope, gravity } = slope.geometry_at(&incline, 1.0) else {
            panic!("an incline stays an incline");
        };
        assert!((slope - 0.45).abs() < 1e-15 && gravity == 9.81);
        assert_eq!(wall.geometry_at(&incline, 1.0), incline);
    }

    #[test]
    fn bad_tables_say_why() {
        let bad = |t: Vec<f64>, v: Vec<f64>| TimeTable::new(t, v).unwrap_err();
        assert!(bad(vec![], vec![]).contains("at least one"));
        assert!(bad(vec![0.0], vec![1.0, 2.0]).contains("as many"));
        assert!(bad(vec![2.0, 1.0], vec![1.0, 1.0]).contains("decrease"));
        assert!(bad(vec![1.0, 1.0, 1.0], vec![1.0, 2.0, 3.0]).contains("three"));
        assert!(bad(vec![-1.0], vec![1.0]).contains(">= 0"));
        // Two times an integrator cannot tell apart: a step is a repeated time.
        assert!(bad(vec![5.0, 5.000000000000001], vec![1.0, -1.0]).contains("same time twice"));
        assert!(bad(vec![0.0, 1e-20], vec![0.0, 1.0]).contains("same time twice"));
        assert!(TimeTable::new(vec![0.0, 1e-9], vec![0.0, 1.0]).is_ok());
        assert!(bad(vec![0.0], vec![f64::NAN]).contains("finite"));
    }
}
