//! The sweep index: how each case of a sweep ended ([`IndexRow`],
//! [`CaseResults`], [`Counts`]), written as `<stem>.csv` and `<stem>.json`
//! ([`write_index`]), and the merge of shard indexes into one
//! ([`merge_shards`]).

use super::{Shard, Solver};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::Value;
use std::fmt;
use std::path::{Path, PathBuf};

/// Outcome of one case.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CaseStatus {
    /// Solved and written.
    Ok,
    /// No steady flow exists (static or runaway layer): a physical diagnosis.
    Diagnosis,
    /// Anything unexpected (Newton did not converge, the file could not be written, …).
    Error,
}

impl CaseStatus {
    /// `ok`, `diagnosis` or `error`.
    pub fn as_str(&self) -> &'static str {
        match self {
            CaseStatus::Ok => "ok",
            CaseStatus::Diagnosis => "diagnosis",
            CaseStatus::Error => "error",
        }
    }
}

/// The numbers of a solved case (NaN where undefined; `null` in JSON, empty in CSV).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseResults {
    /// Velocity at the free surface (m/s).
    #[serde(with = "nullable")]
    pub surface_velocity_m_s: f64,
    /// Its estimated discretisation error (m/s; docs/model.md Sec. 7.2), NaN
    /// if not estimated.
    #[serde(with = "nullable", default = "not_estimated")]
    pub surface_velocity_m_s_error: f64,
    /// θ of the homogeneous (bulk) equilibrium (degree).
    #[serde(with = "nullable")]
    pub bulk_theta_deg: f64,
    /// a_3 of the bulk equilibrium.
    #[serde(with = "nullable")]
    pub bulk_a3: f64,
    /// ζ of the bulk equilibrium.
    #[serde(with = "nullable")]
    pub bulk_zeta: f64,
    /// Largest height where a_3 differs from its free-surface value by more than 1 % (m).
    #[serde(with = "nullable")]
    pub boundary_layer_thickness_m: f64,
    /// Largest θ of the profile (degree).
    #[serde(with = "nullable")]
    pub theta_max_deg: f64,
    /// Its estimated discretisation error (degree), NaN if not estimated.
    #[serde(with = "nullable", default = "not_estimated")]
    pub theta_max_deg_error: f64,
    /// The estimated discretisation error of `a_3` at the bed, NaN if not
    /// estimated.
    #[serde(with = "nullable", default = "not_estimated")]
    pub bed_a3_error: f64,
    /// Height of the largest θ (m).
    #[serde(with = "nullable")]
    pub theta_max_height_m: f64,
    /// Newton iterations taken.
    pub newton_iterations: usize,
}

/// One line of a sweep index.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IndexRow {
    /// Position of the case in the sweep (0-based).
    pub index: usize,
    /// Case name (the HDF5 file's stem).
    pub name: String,
    /// The case's `vary` values by dotted path.
    pub overrides: serde_json::Map<String, Value>,
    /// Outcome.
    pub status: CaseStatus,
    /// The diagnosis or error; for `ok`, empty or the warning of an
    /// under-resolved boundary layer.
    pub message: String,
    /// The numbers, when `ok`.
    pub results: Option<CaseResults>,
    /// Wall time of the case: solve and write (ms).
    pub wall_time_ms: f64,
    /// The HDF5 file, relative to the index's directory, when `ok`.
    pub file: Option<String>,
}

/// How many cases ended how.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counts {
    /// Cases solved.
    pub ok: usize,
    /// Cases without a steady flow.
    pub diagnosis: usize,
    /// Cases that failed unexpectedly.
    pub error: usize,
}

impl Counts {
    /// Count the statuses of `rows`.
    pub fn of(rows: &[IndexRow]) -> Counts {
        let mut c = Counts::default();
        for row in rows {
            match row.status {
                CaseStatus::Ok => c.ok += 1,
                CaseStatus::Diagnosis => c.diagnosis += 1,
                CaseStatus::Error => c.error += 1,
            }
        }
        c
    }

    /// "9 cases: 8 ok, 1 diagnosis" (zero counts other than `ok` left out).
    pub fn sentence(&self) -> String {
        let total = self.ok + self.diagnosis + self.error;
        let mut parts = vec![format!("{} ok", self.ok)];
        if self.diagnosis > 0 {
            let noun = if self.diagnosis == 1 {
                "diagnosis"
            } else {
                "diagnoses"
            };
            parts.push(format!("{} {noun}", self.diagnosis));
        }
        if self.error > 0 {
            parts.push(format!(
                "{} error{}",
                self.error,
                if self.error == 1 { "" } else { "s" }
            ));
        }
        format!(
            "{total} case{}: {}",
            if total == 1 { "" } else { "s" },
            parts.join(", ")
        )
    }
}

/// A sweep index: what was run and how each case ended (`index.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepIndex {
    /// Name of the sweep.
    pub sweep: String,
    /// The sweep file, as given on the command line.
    pub sweep_file: String,
    /// The base scenario file.
    pub base: String,
    /// Solver of the cases.
    pub solver: Solver,
    /// The varied fields, in the order of the sweep file (the CSV's columns).
    pub vary: Vec<String>,
    /// Number of cases of the whole sweep (all shards).
    pub cases_total: usize,
    /// The shard this index covers; `null` for a whole (or merged) sweep.
    pub shard: Option<Shard>,
    /// Outcomes of the cases listed.
    pub counts: Counts,
    /// The cases run, by index.
    pub cases: Vec<IndexRow>,
}

/// The two files an index is written to: `<stem>.csv` and `<stem>.json` in `dir`.
pub fn index_paths(dir: &Path, stem: &str) -> [PathBuf; 2] {
    [
        dir.join(format!("{stem}.csv")),
        dir.join(format!("{stem}.json")),
    ]
}

/// An error not estimated (an index written without estimates).
fn not_estimated() -> f64 {
    f64::NAN
}

/// A number column of the CSV: its name and its value in a case's results.
type NumberColumn = (&'static str, fn(&CaseResults) -> f64);

/// The number columns of the CSV, in order.
const NUMBER_COLUMNS: [NumberColumn; 11] = [
    ("surface_velocity_m_s", |r| r.surface_velocity_m_s),
    ("surface_velocity_m_s_error", |r| {
        r.surface_velocity_m_s_error
    }),
    ("bulk_theta_deg", |r| r.bulk_theta_deg),
    ("bulk_a3", |r| r.bulk_a3),
    ("bulk_zeta", |r| r.bulk_zeta),
    ("boundary_layer_thickness_m", |r| {
        r.boundary_layer_thickness_m
    }),
    ("bed_a3_error", |r| r.bed_a3_error),
    ("theta_max_deg", |r| r.theta_max_deg),
    ("theta_max_deg_error", |r| r.theta_max_deg_error),
    ("theta_max_height_m", |r| r.theta_max_height_m),
    ("newton_iterations", |r| r.newton_iterations as f64),
];

impl SweepIndex {
    /// The index as CSV: `index,name,<vary fields…>,status,message,<numbers…>,file`.
    pub fn to_csv(&self) -> String {
        let mut header: Vec<String> = vec!["index".into(), "name".into()];
        header.extend(self.vary.iter().cloned());
        header.extend(["status", "message"].map(String::from));
        header.extend(NUMBER_COLUMNS.iter().map(|(name, _)| name.to_string()));
        header.extend(["wall_time_ms", "file"].map(String::from));
        let mut out = csv_line(&header);
        for row in &self.cases {
            let mut cells = vec![row.index.to_string(), row.name.clone()];
            cells.extend(self.vary.iter().map(|k| match row.overrides.get(k) {
                Some(Value::String(s)) => s.clone(),
                Some(v) => v.to_string(),
                None => String::new(),
            }));
            cells.push(row.status.as_str().into());
            cells.push(row.message.clone());
            let number = |x: f64| {
                if x.is_finite() {
                    x.to_string()
                } else {
                    String::new()
                }
            };
            match &row.results {
                Some(r) => cells.extend(NUMBER_COLUMNS.iter().map(|(_, value)| number(value(r)))),
                None => cells.extend(std::iter::repeat_n(String::new(), NUMBER_COLUMNS.len())),
            }
            cells.push(number(row.wall_time_ms));
            cells.push(row.file.clone().unwrap_or_default());
            out.push_str(&csv_line(&cells));
        }
        out
    }

    /// The index as pretty JSON.
    pub fn to_json(&self) -> String {
        // Plain data with string keys (NaN written as null) always serialises.
        serde_json::to_string_pretty(self).expect("index types serialise infallibly") + "\n"
    }
}

/// One CSV record (RFC 4180 quoting), with its line end.
fn csv_line(cells: &[String]) -> String {
    let quoted: Vec<String> = cells
        .iter()
        .map(|c| {
            if c.contains([',', '"', '\n', '\r']) {
                format!("\"{}\"", c.replace('"', "\"\""))
            } else {
                c.clone()
            }
        })
        .collect();
    quoted.join(",") + "\n"
}

/// Write `index` as `<stem>.csv` and `<stem>.json` in `dir`, each under a
/// temporary name renamed into place when complete.
pub fn write_index(dir: &Path, stem: &str, index: &SweepIndex) -> std::io::Result<()> {
    let [csv, json] = index_paths(dir, stem);
    write_atomically(&csv, &index.to_csv())?;
    write_atomically(&json, &index.to_json())
}

fn write_atomically(path: &Path, text: &str) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".{}.tmp", std::process::id()));
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// Why shard indexes could not be merged.
#[derive(Debug)]
pub enum MergeError {
    /// The directory or an index file could not be read.
    Read {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// An index file is not a sweep index.
    Parse {
        /// The file.
        path: PathBuf,
        /// serde's message.
        message: String,
    },
    /// The shard indexes do not fit together (missing shards, different sweeps, …).
    Mismatch(String),
}

impl fmt::Display for MergeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MergeError::Read { path, source } => {
                write!(f, "cannot read {}: {source}", path.display())
            }
            MergeError::Parse { path, message } => {
                write!(f, "{} is not a sweep index: {message}", path.display())
            }
            MergeError::Mismatch(m) => write!(f, "cannot merge the shard indexes: {m}"),
        }
    }
}

impl std::error::Error for MergeError {}

/// Merge the shard indexes `index-shard-i-of-n.json` in `dir` into one index
/// of the whole sweep; every shard 1..=n must be there exactly once.
pub fn merge_shards(dir: &Path) -> Result<SweepIndex, MergeError> {
    let read_err = |path: &Path| {
        let path = path.to_owned();
        move |source| MergeError::Read { path, source }
    };
    let mut shards: Vec<SweepIndex> = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(read_err(dir))? {
        let path = entry.map_err(read_err(dir))?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if !(name.starts_with("index-shard-") && name.ends_with(".json")) {
            continue;
        }
        let text = std::fs::read_to_string(&path).map_err(read_err(&path))?;
        let index: SweepIndex = serde_json::from_str(&text).map_err(|e| MergeError::Parse {
            path: path.clone(),
            message: e.to_string(),
        })?;
        if index.shard.is_none() {
            return Err(MergeError::Mismatch(format!(
                "{} has no shard",
                path.display()
            )));
        }
        shards.push(index);
    }
    let Some(first) = shards.first().cloned() else {
        return Err(MergeError::Mismatch(format!(
            "no index-shard-*.json in {}",
            dir.display()
        )));
    };
    let count = first.shard.map_or(0, |s| s.count);
    for s in &shards {
        if (&s.sweep, &s.vary, s.cases_total, s.shard.map(|s| s.count))
            != (&first.sweep, &first.vary, first.cases_total, Some(count))
        {
            return Err(MergeError::Mismatch(
                "the shard indexes come from different sweeps or shard counts".into(),
            ));
        }
    }
    shards.sort_by_key(|s| s.shard.map_or(0, |s| s.index));
    let present: Vec<usize> = shards
        .iter()
        .filter_map(|s| s.shard.map(|s| s.index))
        .collect();
    if present != (1..=count).collect::<Vec<_>>() {
        return Err(MergeError::Mismatch(format!(
            "expected shards 1..={count} once each, found {present:?}"
        )));
    }
    let mut cases: Vec<IndexRow> = shards.into_iter().flat_map(|s| s.cases).collect();
    cases.sort_by_key(|c| c.index);
    let indexes: Vec<usize> = cases.iter().map(|c| c.index).collect();
    if indexes != (0..first.cases_total).collect::<Vec<_>>() {
        return Err(MergeError::Mismatch(format!(
            "the shards list {} cases, the sweep has {}",
            cases.len(),
            first.cases_total
        )));
    }
    Ok(SweepIndex {
        shard: None,
        counts: Counts::of(&cases),
        cases,
        ..first
    })
}

/// Serialise NaN as `null` and read `null` back as NaN.
mod nullable {
    use super::*;

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_finite() {
            s.serialize_f64(*x)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}
