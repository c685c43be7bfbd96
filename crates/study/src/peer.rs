//! Side-by-side run of the scipy peer (`scripts/peer/incline_bdf.py`) and
//! rodflow's transient on the same grid, tolerances, regularisation and end
//! time, with the same snapshot times.
//!
//! Both integrate to the same fixed end time (rodflow's steady stop is
//! switched off for this comparison, since the peer has none), and the wall
//! times compared are those of the integrations alone: the peer reports the
//! time of its `solve_ivp` call (Python start-up, imports and the sparsity
//! pattern excluded), rodflow the median of its runs.
//!
//! The runs are paired: each round runs the peer once and rodflow
//! [`PeerConfig::rodflow_runs`] times right after it, and the ratio is the
//! median of the rounds' ratios. The speed of a shared virtual machine drifts
//! over seconds; runs of the two side by side see the same machine, where
//! all runs of one and then all of the other need not.

use crate::study::{median_seconds, run_once, with_cells};
use orientation::SymTensor;
use rodflow::settings::transient_options;
use rodflow::Scenario;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use transient::{Snapshot, TransientOptions};

/// What to compare.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PeerConfig {
    /// The Python interpreter (with numpy and scipy).
    pub python: PathBuf,
    /// The peer script.
    pub script: PathBuf,
    /// Cells.
    pub cells: usize,
    /// Relative tolerance of both.
    pub rtol: f64,
    /// Absolute tolerance of both.
    pub atol: f64,
    /// End time of both (s).
    pub t_end: f64,
    /// Snapshot times compared besides the end (s).
    pub snapshot_times: Vec<f64>,
    /// Runs of rodflow in each round (the round keeps their median).
    pub rodflow_runs: usize,
    /// Rounds, each one run of the peer and [`PeerConfig::rodflow_runs`] of rodflow.
    pub peer_runs: usize,
}

impl Default for PeerConfig {
    fn default() -> Self {
        Self {
            python: PathBuf::from(".venv/bin/python"),
            script: PathBuf::from("scripts/peer/incline_bdf.py"),
            cells: 200,
            rtol: 1e-6,
            atol: 1e-9,
            t_end: 511.0,
            snapshot_times: vec![10.0, 100.0],
            rodflow_runs: 3,
            peer_runs: 5,
        }
    }
}

/// The difference of the two answers at one time.
#[derive(Clone, Debug, Serialize)]
pub struct PeerDifference {
    /// Time (s).
    pub time_s: f64,
    /// `max_i |v_i − v_i^peer| / |v_N|`.
    pub velocity: f64,
    /// `max_i max_k |A_ik − A_ik^peer|`.
    pub orientation: f64,
}

/// The outcome of the comparison.
#[derive(Clone, Debug, Serialize)]
pub struct PeerComparison {
    /// The settings.
    pub config: PeerConfig,
    /// Median wall time of the peer's `solve_ivp` over its runs (s).
    pub peer_wall_s: f64,
    /// Median wall time of rodflow's run over all its runs (s).
    pub rodflow_wall_s: f64,
    /// The median of [`PeerComparison::round_ratios`].
    pub ratio: f64,
    /// Each round's peer wall time over its rodflow median, in run order.
    pub round_ratios: Vec<f64>,
    /// The peer's right-hand sides (its finite-difference Jacobians included).
    pub peer_rhs_evaluations: u64,
    /// The peer's Jacobians.
    pub peer_jacobians: u64,
    /// The peer's LU factorisations.
    pub peer_lu: u64,
    /// rodflow's steps.
    pub rodflow_steps: usize,
    /// rodflow's factorisations.
    pub rodflow_factorisations: usize,
    /// Differences at the snapshot times and the end.
    pub differences: Vec<PeerDifference>,
}

#[derive(Deserialize)]
struct PeerState {
    time_s: f64,
    velocity_m_s: Vec<f64>,
    orientation: Vec<[f64; 6]>,
}

#[derive(Deserialize)]
struct PeerResult {
    status: i64,
    message: String,
    t_end_s: f64,
    wall_time_s: f64,
    steps_rhs_evaluations: u64,
    jacobian_evaluations: u64,
    lu_decompositions: u64,
    velocity_m_s: Vec<f64>,
    orientation: Vec<[f64; 6]>,
    #[serde(default)]
    snapshots: Vec<PeerState>,
}

fn difference(time_s: f64, ours: &Snapshot, v: &[f64], a: &[[f64; 6]]) -> PeerDifference {
    let scale = ours.velocity.last().copied().unwrap_or(1.0).abs();
    let velocity = ours
        .velocity
        .iter()
        .zip(v)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale;
    let orientation = ours
        .orientation
        .iter()
        .zip(a)
        .map(|(x, y): (&SymTensor, &[f64; 6])| {
            x.0.iter()
                .zip(y)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    PeerDifference {
        time_s,
        velocity,
        orientation,
    }
}

/// Run the peer and rodflow on `scenario_path`; the peer writes its result
/// to `workdir/peer.json`.
pub fn compare(
    scenario_path: &Path,
    scenario: &Scenario,
    config: &PeerConfig,
    workdir: &Path,
) -> Result<PeerComparison, String> {
    if !config.python.exists() {
        return Err(format!(
            "{} not found: run `bash scripts/venv.sh` first (or pass --python)",
            config.python.display()
        ));
    }
    let out = workdir.join("peer.json");
    let times: Vec<String> = config
        .snapshot_times
        .iter()
        .map(|t| t.to_string())
        .collect();
    let problem = with_cells(scenario, config.cells)?;
    let options = TransientOptions {
        rtol: config.rtol,
        atol: config.atol,
        t_end: config.t_end,
        // No steady stop: integrate to t_end like the peer.
        steady_tolerance: f64::MIN_POSITIVE,
        snapshot_times: config.snapshot_times.clone(),
        ..transient_options(scenario)
    };
    let mut peer_walls = Vec::new();
    let mut walls = Vec::new();
    let mut round_ratios = Vec::new();
    let mut peer = None;
    let mut last = None;
    for _ in 0..config.peer_runs.max(1) {
        let result = run_peer(scenario_path, scenario, config, &times, &out)?;
        let mut round = Vec::new();
        for _ in 0..config.rodflow_runs.max(1) {
            let (snapshots, _, stats, _) = run_once(&problem, &options, f64::INFINITY)?;
            round.push(stats.wall_time.as_secs_f64());
            last = Some((snapshots, stats));
        }
        round_ratios.push(result.wall_time_s / median_seconds(&round));
        peer_walls.push(result.wall_time_s);
        walls.extend(round);
        peer = Some(result);
    }
    let peer_wall_s = median_seconds(&peer_walls);
    let rodflow_wall_s = median_seconds(&walls);
    let ratio = median_seconds(&round_ratios);
    let peer = peer.expect("the peer ran");
    let (snapshots, stats) = last.expect("ran at least once");
    let fin = snapshots.last().ok_or("no final state")?;
    if fin.time != config.t_end {
        return Err(format!("rodflow stopped at t = {} s", fin.time));
    }
    let mut differences = Vec::new();
    for ps in &peer.snapshots {
        if let Some(ours) = snapshots.iter().find(|s| s.time == ps.time_s) {
            differences.push(difference(
                ps.time_s,
                ours,
                &ps.velocity_m_s,
                &ps.orientation,
            ));
        }
    }
    differences.push(difference(
        config.t_end,
        fin,
        &peer.velocity_m_s,
        &peer.orientation,
    ));
    Ok(PeerComparison {
        config: config.clone(),
        peer_wall_s,
        rodflow_wall_s,
        ratio,
        round_ratios,
        peer_rhs_evaluations: peer.steps_rhs_evaluations,
        peer_jacobians: peer.jacobian_evaluations,
        peer_lu: peer.lu_decompositions,
        rodflow_steps: stats.steps,
        rodflow_factorisations: stats.factorisations,
        differences,
    })
}

/// The wall time (s) of one run of the peer's `solve_ivp` on `scenario`
/// with `config`'s settings (its result file goes to `workdir/peer.json`).
pub fn peer_wall_time(
    scenario_path: &Path,
    scenario: &Scenario,
    config: &PeerConfig,
    workdir: &Path,
) -> Result<f64, String> {
    let times: Vec<String> = config
        .snapshot_times
        .iter()
        .map(|t| t.to_string())
        .collect();
    run_peer(
        scenario_path,
        scenario,
        config,
        &times,
        &workdir.join("peer.json"),
    )
    .map(|r| r.wall_time_s)
}

/// One run of the peer, its result read back from `out`.
fn run_peer(
    scenario_path: &Path,
    scenario: &Scenario,
    config: &PeerConfig,
    times: &[String],
    out: &Path,
) -> Result<PeerResult, String> {
    let status = Command::new(&config.python)
        .arg(&config.script)
        .arg(scenario_path)
        .args(["--cells", &config.cells.to_string()])
        .args(["--rtol", &config.rtol.to_string()])
        .args(["--atol", &config.atol.to_string()])
        .args([
            "--epsilon",
            &scenario.transient.regularisation_per_s.to_string(),
        ])
        .args(["--t-end", &config.t_end.to_string()])
        .args(["--snapshot-times", &times.join(",")])
        .arg("--out")
        .arg(out)
        .stderr(Stdio::inherit())
        .output()
        .map_err(|e| format!("cannot start {}: {e}", config.python.display()))?;
    // The peer's summary line goes to stderr with the study's progress.
    eprint!("{}", String::from_utf8_lossy(&status.stdout));
    if !status.status.success() {
        return Err(format!("the peer failed ({})", status.status));
    }
    let text = std::fs::read_to_string(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let peer: PeerResult =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", out.display()))?;
    if peer.status != 0 || peer.t_end_s != config.t_end {
        return Err(format!("the peer did not reach t_end: {}", peer.message));
    }
    Ok(peer)
}
