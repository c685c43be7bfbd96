//! A run's history kept in memory ([`TransientMemory`]): the same records
//! a growing file takes, described as the file's layout (`/transient`,
//! `/transient/steps`, `/steady` and the root attributes) for front ends
//! that hand results over without a file (Python).

use super::history::History;
use super::layout::{
    check_snapshot, fixed_part, recorded_series, statistics_attributes, STEPS_GROUP, STEP_COLUMNS,
    TIME, TRANSIENT_GROUP,
};
use super::records::{Fields, RunStatistics, RunStatus, SnapshotFields, StepRecord};
use crate::attributes::{
    admissibility_attributes, boundary_layer_attributes, real_variable, root_attribute_list,
};
use crate::described::{Described, Value};
use crate::dimensions::STEP;
use crate::steady::SteadyProfiles;
use crate::OutputError;
use model::admissibility::Admissibility;
use model::measures::BoundaryLayer;
use orientation::{invariants, Invariants};

/// A run's history in memory.
#[derive(Clone, Debug)]
pub struct TransientMemory {
    scenario_json: String,
    heights_m: Vec<f64>,
    fields: Fields,
    times: Vec<f64>,
    /// One flat, row-major array per recorded node series.
    series: Vec<Vec<f64>>,
    steps: Vec<StepRecord>,
    status: RunStatus,
    statistics: Option<RunStatistics>,
    resolution: Option<BoundaryLayer>,
    admissibility: Option<(Admissibility, f64)>,
    steady: Option<SteadyProfiles>,
}

impl TransientMemory {
    /// An empty history of a run of the scenario `scenario_json` on the
    /// node heights `heights_m` (`[0]` for a homogeneous scene) recording
    /// `fields`; its status is `running`.
    pub fn new(scenario_json: &str, heights_m: &[f64], fields: Fields) -> Self {
        Self {
            scenario_json: scenario_json.to_owned(),
            heights_m: heights_m.to_vec(),
            fields,
            times: Vec::new(),
            series: recorded_series(fields).map(|_| Vec::new()).collect(),
            steps: Vec::new(),
            status: RunStatus::Running,
            statistics: None,
            resolution: None,
            admissibility: None,
            steady: None,
        }
    }

    /// The steady solver's profiles recorded after a steady ending.
    pub fn steady(&self) -> Option<&SteadyProfiles> {
        self.steady.as_ref()
    }

    /// Snapshots recorded.
    pub fn snapshots(&self) -> usize {
        self.times.len()
    }

    /// The status last set.
    pub fn status(&self) -> &RunStatus {
        &self.status
    }

    /// The history as data, laid out as the file `rodflow run` writes
    /// (docs/output.md): the root attributes, `/transient` with its
    /// `steps`, and `/steady` after a steady ending.
    pub fn describe(&self) -> Described {
        let mut root = Described::named("/");
        root.attributes = root_attribute_list(&self.scenario_json, self.status.name());
        if let Some((name, message)) = self.status.message() {
            root.attributes
                .push((name.to_owned(), Value::Text(message.to_owned())));
        }
        if let Some(stats) = &self.statistics {
            root.attributes.extend(statistics_attributes(stats));
        }
        if let Some(layer) = &self.resolution {
            root.attributes.extend(boundary_layer_attributes(layer));
        }
        root.groups.push(self.describe_transient());
        if let Some(steady) = &self.steady {
            root.groups.push(steady.describe());
        }
        root
    }

    /// The `/transient` group.
    fn describe_transient(&self) -> Described {
        let n = self.heights_m.len();
        let mut group = Described::named(TRANSIENT_GROUP);
        let (attributes, fixed) = fixed_part(&self.heights_m, self.fields);
        group.attributes = attributes;
        group.variables = fixed;
        if let Some((worst, tolerance)) = &self.admissibility {
            group
                .attributes
                .extend(admissibility_attributes(worst, *tolerance));
        }
        let t = self.times.len();
        group.variables.push(real_variable(
            &TIME,
            &[TIME.name],
            vec![t],
            self.times.clone(),
        ));
        for (series, data) in recorded_series(self.fields).zip(&self.series) {
            let shape: Vec<usize> = [t, n]
                .into_iter()
                .chain(series.tail.iter().copied())
                .collect();
            group.variables.push(real_variable(
                &series.quantity,
                series.dimensions,
                shape,
                data.clone(),
            ));
        }
        let mut steps = Described::named(STEPS_GROUP);
        for column in &STEP_COLUMNS {
            steps.variables.push(real_variable(
                &column.quantity,
                &[STEP],
                vec![self.steps.len()],
                self.steps.iter().map(column.value).collect(),
            ));
        }
        group.groups.push(steps);
        group
    }
}

impl History for TransientMemory {
    fn append_snapshot(&mut self, s: &SnapshotFields) -> Result<(), OutputError> {
        check_snapshot(s, self.fields, self.heights_m.len())?;
        let inv: Vec<Invariants> = s.orientation.iter().map(invariants).collect();
        for (series, data) in recorded_series(self.fields).zip(&mut self.series) {
            data.extend((series.row)(s, &inv));
        }
        self.times.push(s.time_s);
        Ok(())
    }

    fn push_step(&mut self, record: StepRecord) -> Result<(), OutputError> {
        self.steps.push(record);
        Ok(())
    }

    fn set_status(&mut self, status: &RunStatus) -> Result<(), OutputError> {
        self.status = status.clone();
        Ok(())
    }

    fn write_statistics(&mut self, stats: &RunStatistics) -> Result<(), OutputError> {
        self.statistics = Some(*stats);
        Ok(())
    }

    fn write_resolution(&mut self, layer: &BoundaryLayer) -> Result<(), OutputError> {
        self.resolution = Some(*layer);
        Ok(())
    }

    fn write_steady(&mut self, profiles: &SteadyProfiles) -> Result<(), OutputError> {
        profiles.check()?;
        self.steady = Some(profiles.clone());
        Ok(())
    }

    fn write_admissibility(
        &mut self,
        worst: &Admissibility,
        tolerance: f64,
    ) -> Result<(), OutputError> {
        self.admissibility = Some((*worst, tolerance));
        Ok(())
    }

    fn stored_admissibility(&self) -> Option<Admissibility> {
        self.admissibility.map(|(worst, _)| worst)
    }

    fn path(&self) -> Option<&std::path::Path> {
        None
    }
}
