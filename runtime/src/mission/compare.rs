//! `hysc compare`: the three schemes on one scenario, the paper's Table 3 beside ours, and the
//! decentralized scheme with the between-samples condition off and on (the scenario's setting
//! and its flip).

use super::error::MissionError;
use super::report::{compare_table, summary_json};
use super::simulate::{simulate, MissionResult, Observer, SimOptions};
use crate::planner::PlannerKind;
use crate::scenario::Scenario;
use serde_json::Value;
use std::path::PathBuf;

/// How a comparison runs.
#[derive(Debug, Clone, Default)]
pub struct CompareOptions {
    /// Simulated time of every run (s); `None`: the scenario's `mission.duration`.
    pub duration_s: Option<f64>,
    /// Folder the scenario's model paths are relative to.
    pub base_dir: Option<PathBuf>,
}

/// One run of a comparison.
#[derive(Debug, Clone)]
pub struct CompareRun {
    /// Its name (the folder `hysc compare` writes it to): the scheme, or
    /// `decentralized_between_on` / `decentralized_between_off` for the flipped condition.
    pub label: String,
    /// What it produced.
    pub result: MissionResult,
}

/// Everything a comparison produced.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// One run per scheme in the order of [`PlannerKind::ALL`], then the decentralized scheme
    /// with the between-samples condition flipped.
    pub runs: Vec<CompareRun>,
    /// The scenario's own between-samples setting.
    between_samples: bool,
}

impl Comparison {
    /// The runs of the three schemes (the scenario's between-samples setting).
    pub fn schemes(&self) -> Vec<&MissionResult> {
        self.runs[..PlannerKind::ALL.len()]
            .iter()
            .map(|r| &r.result)
            .collect()
    }

    /// The decentralized runs with the between-samples condition (off, on).
    pub fn between_samples_runs(&self) -> (&MissionResult, &MissionResult) {
        let (own, flipped) = (
            &self.runs[0].result,
            &self.runs[PlannerKind::ALL.len()].result,
        );
        if self.between_samples {
            (flipped, own)
        } else {
            (own, flipped)
        }
    }

    /// `compare.json`: the summaries of the three schemes.
    pub fn compare_json(&self) -> Value {
        Value::Array(self.schemes().into_iter().map(summary_json).collect())
    }

    /// `between_samples.json`: the decentralized summaries with the condition off, then on.
    pub fn between_samples_json(&self) -> Value {
        let (off, on) = self.between_samples_runs();
        serde_json::json!([summary_json(off), summary_json(on)])
    }

    /// `table.txt`: Table 3 beside ours ([`compare_table`]), then the deepest penetration with
    /// the between-samples condition off and on.
    pub fn table(&self) -> String {
        let (off, on) = self.between_samples_runs();
        let mut text = compare_table(&self.schemes());
        text.push_str(&format!(
            "\nBetween samples (decentralized): deepest penetration of an obstacle along the \
             flown paths {:.3} m with the condition off ({} collisions), {:.3} m with it on ({} \
             collisions)\n",
            off.contacts.max_penetration,
            off.contacts.collisions,
            on.contacts.max_penetration,
            on.contacts.collisions
        ));
        text
    }

    /// The comparison's own files, named as `hysc compare` writes them: `compare.json`,
    /// `between_samples.json` and `table.txt`.
    pub fn files(&self) -> [(&'static str, String); 3] {
        let pretty = |v: &Value| serde_json::to_string_pretty(v).unwrap_or_default();
        [
            ("compare.json", pretty(&self.compare_json())),
            ("between_samples.json", pretty(&self.between_samples_json())),
            ("table.txt", self.table()),
        ]
    }
}

/// Fly the scenario under every scheme, then the decentralized scheme with the between-samples
/// condition flipped; `observer(label)` gives each run's observer.
pub fn compare(
    sc: &Scenario,
    opts: &CompareOptions,
    observer: &mut dyn FnMut(&str) -> Box<dyn Observer>,
) -> Result<Comparison, MissionError> {
    let mut plans: Vec<(PlannerKind, Option<bool>, String)> = PlannerKind::ALL
        .iter()
        .map(|k| (*k, None, k.as_str().to_string()))
        .collect();
    let flipped = !sc.hybrid.between_samples;
    let on_off = if flipped { "on" } else { "off" };
    plans.push((
        PlannerKind::Decentralized,
        Some(flipped),
        format!("decentralized_between_{on_off}"),
    ));
    let mut runs = Vec::with_capacity(plans.len());
    for (planner, between_samples, label) in plans {
        let run = SimOptions {
            planner,
            duration_s: opts.duration_s,
            between_samples,
            base_dir: opts.base_dir.clone(),
        };
        let result = simulate(sc, &run, observer(&label).as_mut())?;
        runs.push(CompareRun { label, result });
    }
    Ok(Comparison {
        runs,
        between_samples: sc.hybrid.between_samples,
    })
}
