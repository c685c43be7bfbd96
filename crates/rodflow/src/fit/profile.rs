//! Profile likelihood: χ² along each fitted parameter with the others
//! re-fitted (docs/calibration.md). The interval of a weakly determined
//! coefficient is not symmetric; where `χ²` rises by 1 from its minimum
//! gives it, without the covariance's linearisation.

use super::{evaluate, fit, input, Fit, Problem};
use crate::Failure;

/// Steps of the scan in units of the parameter's σ.
pub const STEPS: [f64; 9] = [-3.0, -2.0, -1.5, -1.0, 0.0, 1.0, 1.5, 2.0, 3.0];

/// The scan along one parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Scan {
    /// The parameter.
    pub parameter: String,
    /// The values scanned (within the bounds).
    pub values: Vec<f64>,
    /// χ² at each, the other parameters re-fitted (NaN where there is no
    /// steady flow or the re-fit failed).
    pub chi2: Vec<f64>,
    /// Where χ² crosses its minimum + 1 on either side (linear
    /// interpolation), NaN where the scan does not reach it: the 68 %
    /// interval of the profile likelihood.
    pub interval: [f64; 2],
}

/// The profile-likelihood scans of a fit, one per parameter with a finite σ.
pub fn scans(problem: &Problem, best: &Fit) -> Result<Vec<Scan>, Failure> {
    let mut out = Vec::new();
    for (k, (name, bounds)) in problem.parameters.iter().enumerate() {
        let sigma = best.sigmas[k];
        if !sigma.is_finite() || sigma <= 0.0 {
            continue;
        }
        let mut values = Vec::new();
        let mut chi2 = Vec::new();
        for t in STEPS {
            let v = best.values[k] + t * sigma;
            if v <= bounds.min || v >= bounds.max {
                continue;
            }
            values.push(v);
            chi2.push(if t == 0.0 {
                best.chi2
            } else {
                chi2_with_fixed(problem, best, k, v)?
            });
        }
        out.push(Scan {
            parameter: name.clone(),
            interval: crossings(&values, &chi2, best.chi2 + 1.0),
            values,
            chi2,
        });
    }
    Ok(out)
}

/// χ² with parameter `k` held at `value` and the others re-fitted from
/// their best values.
fn chi2_with_fixed(problem: &Problem, best: &Fit, k: usize, value: f64) -> Result<f64, Failure> {
    let fix = |s: &rodflow_scenario::Scenario| {
        s.with_number(&problem.parameters[k].0, value)
            .map_err(|e| Failure::Input(e.to_string()))
    };
    let mut reduced = problem.clone();
    reduced.base = fix(&problem.base)?;
    for set in &mut reduced.data {
        set.scenario = fix(&set.scenario)?;
    }
    reduced.parameters.remove(k);
    let others: Vec<f64> = best
        .values
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != k)
        .map(|(_, &v)| v)
        .collect();
    for ((_, b), &v) in reduced.parameters.iter_mut().zip(&others) {
        // Start the re-fit at the best values (inside their bounds).
        let room = 1e-9 * (b.max - b.min);
        *b = input::Bounds {
            initial: v.clamp(b.min + room, b.max - room),
            ..*b
        };
    }
    let result = if reduced.parameters.is_empty() {
        evaluate(&reduced, &[]).map(|e| e.residual.norm_squared())
    } else {
        fit(&reduced).map(|f| f.chi2)
    };
    match result {
        Ok(c) => Ok(c),
        Err(Failure::Diagnosis(_)) => Ok(f64::NAN),
        Err(e) => Err(e),
    }
}

/// Where the piecewise linear `y(x)` crosses `level` below and above its
/// minimum; NaN where it does not.
fn crossings(x: &[f64], y: &[f64], level: f64) -> [f64; 2] {
    let Some(m) = (0..y.len())
        .filter(|&i| y[i].is_finite())
        .min_by(|&a, &b| y[a].total_cmp(&y[b]))
    else {
        return [f64::NAN; 2];
    };
    let cross = |i: usize, j: usize| {
        let t = (level - y[i]) / (y[j] - y[i]);
        x[i] + t * (x[j] - x[i])
    };
    let below = (1..=m)
        .rev()
        .find(|&i| y[i - 1].is_finite() && y[i - 1] >= level && y[i] < level)
        .map_or(f64::NAN, |i| cross(i, i - 1));
    let above = (m + 1..y.len())
        .find(|&j| y[j].is_finite() && y[j] >= level && y[j - 1] < level)
        .map_or(f64::NAN, |j| cross(j - 1, j));
    [below, above]
}

#[cfg(test)]
mod tests {
    use super::crossings;

    #[test]
    fn a_parabola_crosses_its_minimum_plus_one_at_one_sigma() {
        // χ²(x) = 10 + ((x − 2)/0.5)²: the interval is 2 ± 0.5.
        let x: Vec<f64> = (0..=40).map(|i| 0.5 + 0.075 * i as f64).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|x| 10.0 + ((x - 2.0) / 0.5f64).powi(2))
            .collect();
        let [lo, hi] = crossings(&x, &y, 11.0);
        assert!(
            (lo - 1.5).abs() < 2e-3 && (hi - 2.5).abs() < 2e-3,
            "{lo} {hi}"
        );
        let [lo, _] = crossings(&x[20..], &y[20..], 11.0);
        assert!(lo.is_nan());
    }
}
