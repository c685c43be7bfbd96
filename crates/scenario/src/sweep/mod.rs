//! Sweep files (JSON) and sweep indexes (CSV and JSON); layout: `docs/figures.md`.
//!
//! A sweep file names a base scenario and list-valued overrides by dotted
//! field path:
//!
//! ```json
//! {"name": "paper", "base": "../paper/alpha-0.01_nu-0.05.json",
//!  "set": {"numerics.cells": 400},
//!  "vary": {"orientation.alpha_bar": [0.001, 0.005, 0.01],
//!           "orientation.nu_bar_s": [0, 0.02, 0.05]}}
//! ```
//!
//! Its cases are the Cartesian product of the `vary` lists, the first entry
//! outermost. Each case's scenario is the base's JSON with the `set` and the
//! case's `vary` values written in, then parsed and validated exactly like a
//! scenario file, so an invalid case is reported by case name and field.
//!
//! This module knows no physics: the binary solves the cases and fills in
//! [`IndexRow`]s, which [`write_index`] writes as `<stem>.csv` and
//! `<stem>.json`.
//!
//! This file holds the sweep file and its cases ([`SweepFile`], [`Case`],
//! [`Sweep`], [`Shard`]); `index` holds what a run of them records
//! ([`SweepIndex`], its CSV and JSON, [`merge_shards`]). The index's items
//! are re-exported here, so every path is `rodflow_scenario::sweep::X`.

mod index;

pub use index::{
    index_paths, merge_shards, write_index, CaseResults, CaseStatus, Counts, IndexRow, MergeError,
    SweepIndex,
};

use crate::field_path::{check_field_path, set_field};
use crate::scenario::{Scenario, ScenarioError};
use serde::de::{MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use serde_json::Value;
use std::fmt;
use std::path::{Path, PathBuf};

/// Which solver the cases run with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Solver {
    /// `steady::solve`, as `rodflow steady` (the default).
    #[default]
    Steady,
}

/// A JSON object whose entries keep the order of the file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ordered<T>(pub Vec<(String, T)>);

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Ordered<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Entries<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for Entries<T> {
            type Value = Ordered<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object keyed by dotted scenario field paths")
            }
            fn visit_map<M: MapAccess<'de>>(self, mut map: M) -> Result<Self::Value, M::Error> {
                let mut entries: Vec<(String, T)> = Vec::new();
                while let Some(key) = map.next_key::<String>()? {
                    if entries.iter().any(|(k, _)| *k == key) {
                        return Err(serde::de::Error::custom(format!("duplicate key `{key}`")));
                    }
                    let value = map.next_value()?;
                    entries.push((key, value));
                }
                Ok(Ordered(entries))
            }
        }
        deserializer.deserialize_map(Entries(std::marker::PhantomData))
    }
}

/// The contents of a sweep file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Name of the sweep (default: the sweep file's stem).
    #[serde(default)]
    pub name: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
    /// Base scenario file, relative to the sweep file's directory.
    pub base: PathBuf,
    /// Solver of every case (default `steady`).
    #[serde(default)]
    pub solver: Solver,
    /// Overrides applied to every case, by dotted field path.
    #[serde(default)]
    pub set: Ordered<Value>,
    /// Value lists by dotted field path; the cases are their Cartesian product.
    pub vary: Ordered<Vec<Value>>,
}

/// One case of a sweep: a validated scenario and where it came from.
#[derive(Clone, Debug)]
pub struct Case {
    /// Position in the Cartesian product (0-based, first `vary` entry outermost).
    pub index: usize,
    /// File-name-safe name built from the overrides, e.g. `alpha_bar-0.001_nu_bar_s-0.02`.
    pub name: String,
    /// This case's `vary` values, in the order of the sweep file.
    pub overrides: Vec<(String, Value)>,
    /// The validated scenario (`output.path` cleared: the sweep decides).
    pub scenario: Scenario,
}

impl Case {
    /// The case's `vary` values as a JSON object (as in [`IndexRow::overrides`]).
    pub fn override_map(&self) -> serde_json::Map<String, Value> {
        self.overrides.iter().cloned().collect()
    }
}

/// A loaded sweep: the file, its base and its validated cases.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The sweep file as given.
    pub path: PathBuf,
    /// Its contents.
    pub file: SweepFile,
    /// Name of the sweep: `name`, else the file stem.
    pub name: String,
    /// The base scenario file, resolved against the sweep file's directory.
    pub base_path: PathBuf,
    /// Every case, in product order.
    pub cases: Vec<Case>,
}

/// Why a sweep file was rejected (all of these are invalid input).
#[derive(Debug)]
pub enum SweepError {
    /// A file could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The sweep file is not valid JSON or does not fit the schema.
    Parse {
        /// The sweep file.
        path: PathBuf,
        /// Dotted path of the offending field (`.` for the root).
        field: String,
        /// serde's message.
        message: String,
    },
    /// The sweep file parses but makes no sense (e.g. an empty value list).
    Invalid {
        /// The sweep file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The base scenario itself is invalid.
    Base {
        /// The base scenario file.
        path: PathBuf,
        /// Why.
        source: ScenarioError,
    },
    /// One case's scenario is invalid.
    Case {
        /// The case's name.
        case: String,
        /// Why, naming the field.
        source: ScenarioError,
    },
}

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SweepError::Read { path, source } => {
                write!(f, "cannot read {}: {source}", path.display())
            }
            SweepError::Parse {
                path,
                field,
                message,
            } => {
                if field == "." {
                    write!(f, "{}: invalid sweep file: {message}", path.display())
                } else {
                    write!(
                        f,
                        "{}: invalid sweep file in {field}: {message}",
                        path.display()
                    )
                }
            }
            SweepError::Invalid { path, message } => {
                write!(f, "{}: invalid sweep file: {message}", path.display())
            }
            SweepError::Base { path, source } => {
                write!(f, "base scenario {}: {source}", path.display())
            }
            SweepError::Case { case, source } => write!(f, "sweep case {case}: {source}"),
        }
    }
}

impl std::error::Error for SweepError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SweepError::Read { source, .. } => Some(source),
            SweepError::Base { source, .. } | SweepError::Case { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl SweepFile {
    /// Parse a sweep file's text; `path` only names it in errors.
    pub fn from_json_str(text: &str, path: &Path) -> Result<SweepFile, SweepError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let parse_error = |field: String, message: String| SweepError::Parse {
            path: path.to_owned(),
            field,
            message,
        };
        let file: SweepFile = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let field = e.path().to_string();
            let field = if field.is_empty() { ".".into() } else { field };
            parse_error(field, e.into_inner().to_string())
        })?;
        de.end()
            .map_err(|e| parse_error(".".into(), e.to_string()))?;
        Ok(file)
    }
}

impl Sweep {
    /// Read a sweep file and its base scenario, and build and validate every case.
    pub fn from_path(path: &Path) -> Result<Sweep, SweepError> {
        let text = read(path)?;
        let file = SweepFile::from_json_str(&text, path)?;
        let name = file.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "sweep".into())
        });
        let base_path = path
            .parent()
            .unwrap_or_else(|| Path::new(""))
            .join(&file.base);
        let base_text = read(&base_path)?;
        // The base must be a valid scenario in its own right.
        Scenario::from_json_str(&base_text).map_err(|source| SweepError::Base {
            path: base_path.clone(),
            source,
        })?;
        let base: Value = serde_json::from_str(&base_text).map_err(|e| SweepError::Base {
            path: base_path.clone(),
            source: ScenarioError::Parse {
                field: ".".into(),
                message: e.to_string(),
                syntax: true,
                line: e.line(),
                column: e.column(),
            },
        })?;
        let cases = file.cases(&base, &name, path)?;
        Ok(Sweep {
            path: path.to_owned(),
            file,
            name,
            base_path,
            cases,
        })
    }
}

fn read(path: &Path) -> Result<String, SweepError> {
    std::fs::read_to_string(path).map_err(|source| SweepError::Read {
        path: path.to_owned(),
        source,
    })
}

impl SweepFile {
    /// The cases of this sweep on the base scenario `base` (parsed JSON);
    /// `sweep_name` goes into each case scenario's `name`, `path` names the
    /// sweep file in errors.
    pub fn cases(
        &self,
        base: &Value,
        sweep_name: &str,
        path: &Path,
    ) -> Result<Vec<Case>, SweepError> {
        let invalid = |message: String| SweepError::Invalid {
            path: path.to_owned(),
            message,
        };
        let mut fields: Vec<&str> = Vec::new();
        for key in self
            .set
            .0
            .iter()
            .map(|(k, _)| k)
            .chain(self.vary.0.iter().map(|(k, _)| k))
        {
            check_field_path(key).map_err(&invalid)?;
            if fields.contains(&key.as_str()) {
                return Err(invalid(format!(
                    "`{key}` appears twice (in set and vary, or twice in vary)"
                )));
            }
            fields.push(key);
        }
        if let Some((key, _)) = self.vary.0.iter().find(|(_, values)| values.is_empty()) {
            return Err(invalid(format!("vary.{key} is an empty list")));
        }
        let labels = labels(&self.vary.0);
        let sets_name = fields.contains(&"name");
        let total = self
            .vary
            .0
            .iter()
            .try_fold(1usize, |n, (_, v)| n.checked_mul(v.len()))
            .filter(|&n| n <= MAX_CASES)
            .ok_or_else(|| invalid(format!("more than {MAX_CASES} cases; split the sweep")))?;
        let mut cases = Vec::with_capacity(total);
        let mut names: Vec<String> = Vec::with_capacity(total);
        for index in 0..total {
            // Mixed-radix digits of `index`, the last vary entry fastest.
            let mut rest = index;
            let mut picks = vec![0; self.vary.0.len()];
            for (k, (_, values)) in self.vary.0.iter().enumerate().rev() {
                picks[k] = rest % values.len();
                rest /= values.len();
            }
            let overrides: Vec<(String, Value)> = self
                .vary
                .0
                .iter()
                .zip(&picks)
                .map(|((key, values), &i)| (key.clone(), values[i].clone()))
                .collect();
            let name = if overrides.is_empty() {
                "base".to_owned()
            } else {
                labels
                    .iter()
                    .zip(&overrides)
                    .map(|(label, (_, value))| format!("{label}-{}", value_label(value)))
                    .collect::<Vec<_>>()
                    .join("_")
            };
            if let Some(other) = names.iter().position(|n| *n == name) {
                return Err(invalid(format!(
                    "cases {other} and {index} both get the name `{name}` (a value repeated in a vary list?)"
                )));
            }
            let mut value = base.clone();
            if !sets_name {
                if let Value::Object(map) = &mut value {
                    map.insert("name".into(), Value::String(format!("{sweep_name} {name}")));
                }
            }
            for (key, v) in self.set.0.iter().chain(&overrides) {
                set_field(&mut value, key, v.clone()).map_err(|message| SweepError::Case {
                    case: name.clone(),
                    source: ScenarioError::Invalid {
                        field: key.clone(),
                        value: v.to_string(),
                        rule: message,
                    },
                })?;
            }
            let mut scenario =
                Scenario::from_json_str(&value.to_string()).map_err(|source| SweepError::Case {
                    case: name.clone(),
                    source,
                })?;
            scenario.output.path = None;
            names.push(name.clone());
            cases.push(Case {
                index,
                name,
                overrides,
                scenario,
            });
        }
        Ok(cases)
    }
}

/// Most cases a sweep may have (a guard against typos in huge products).
pub const MAX_CASES: usize = 1_000_000;

/// Column labels of the vary entries in case names: the last path segment,
/// or the whole path (dots as `_`) where two entries share it.
fn labels(vary: &[(String, Vec<Value>)]) -> Vec<String> {
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_owned();
    vary.iter()
        .map(|(key, _)| {
            let short = last(key);
            let shared = vary.iter().filter(|(k, _)| last(k) == short).count() > 1;
            if shared {
                key.replace('.', "_")
            } else {
                short
            }
        })
        .collect()
}

/// A value as it appears in a case name (file-name safe).
fn value_label(value: &Value) -> String {
    let text = match value {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '+' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// `--shard i/n`: run the cases whose index is `i − 1` modulo `n`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, 1-based.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Shard {
    /// Whether the case with 0-based `case_index` belongs to this shard.
    pub fn selects(&self, case_index: usize) -> bool {
        case_index % self.count == self.index - 1
    }

    /// Stem of this shard's index files: `index-shard-i-of-n`.
    pub fn index_stem(&self) -> String {
        format!("index-shard-{}-of-{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("`{s}` is not a shard i/n with 1 <= i <= n (e.g. 2/4)");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}
