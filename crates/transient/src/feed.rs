//! The snapshot schedule of a run.

use crate::TransientOptions;

/// Log-spaced times from `1e-4` s to `t_end`, ten per decade, ending at `t_end`.
pub fn default_snapshot_times(t_end: f64) -> Vec<f64> {
    let mut times = Vec::new();
    let mut k = 0;
    loop {
        let t = 1e-4 * 10f64.powf(k as f64 / 10.0);
        if t >= t_end * (1.0 - 1e-12) {
            break;
        }
        times.push(t);
        k += 1;
    }
    times.push(t_end);
    times
}

/// The snapshot times of a run that starts at `t0`:
/// [`TransientOptions::snapshot_times`] (or [`default_snapshot_times`]) within
/// `(t0, t_end]`, ascending.
pub(crate) fn snapshot_schedule(options: &TransientOptions, t0: f64) -> Vec<f64> {
    let mut times = if options.snapshot_times.is_empty() {
        default_snapshot_times(options.t_end)
    } else {
        options.snapshot_times.clone()
    };
    times.retain(|&t| t > t0 && t <= options.t_end);
    times.sort_by(f64::total_cmp);
    times
}
