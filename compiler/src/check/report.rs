//! What `check` reports: its settings, the counterexample, the first sample its tolerance
//! cannot decide, the counts, and their text and JSON.

/// Settings of [`check`](super::check).
#[derive(Debug, Clone, PartialEq)]
pub struct CheckOptions {
    /// Number of uniform samples (threshold points come on top); more uniform points are
    /// drawn, up to ten times as many, until this many are admissible (satisfy MUST).
    pub samples: usize,
    /// Seed of the random generator.
    pub seed: u64,
    /// Most search nodes per sample before the sample counts as undecided.
    pub max_nodes: usize,
    /// Tolerance on z (absolute, scaled by `1 + |z|`) for "a different z".
    pub z_tol: f64,
}

impl Default for CheckOptions {
    fn default() -> Self {
        CheckOptions {
            samples: 200,
            seed: 1,
            max_nodes: 20_000,
            z_tol: 1e-6,
        }
    }
}

/// The first problem found.
#[derive(Debug, Clone, PartialEq)]
pub struct Counterexample {
    /// Which sample (0-based, in generation order).
    pub sample: usize,
    /// The point: `(name, value)` of every state, input and free auxiliary.
    pub point: Vec<(String, f64)>,
    /// What is wrong, in plain words.
    pub what: String,
    /// The item it implicates, readable (`d = x - 1 <= 0  [AD, line 12]`), if one is known.
    pub item: Option<String>,
}

/// A sample whose verdict rests on the check's tolerance: the value that decides it lies
/// within the tolerance of its boundary (a row of the MLD satisfied or violated only within
/// it, a MUST item violated only within its band), so the check can neither pass nor fail it.
#[derive(Debug, Clone, PartialEq)]
pub struct ToleranceCase {
    /// Which sample (0-based, in generation order).
    pub sample: usize,
    /// The point: `(name, value)` of every state, input and free auxiliary.
    pub point: Vec<(String, f64)>,
    /// The tolerance of the judgement, relative ([`FEAS_TOL`](super::FEAS_TOL) for rows,
    /// [`MUST_TOL`](super::MUST_TOL) for MUST).
    pub tolerance: f64,
    /// The tolerance at this point, absolute (the relative one times the row's scale).
    pub band: f64,
    /// How far the deciding value is on the wrong side of its boundary (a row's violation, a
    /// MUST item's violation), at most `band`.
    pub margin: f64,
    /// What rests on the tolerance, in plain words.
    pub what: String,
    /// The row or item it implicates, readable (`d = x - 1 <= 0  [AD, line 12]`).
    pub item: String,
}

impl ToleranceCase {
    /// `cannot decide at tolerance 1e-9: item ..., margin ...`.
    pub fn summary(&self) -> String {
        format!(
            "cannot decide at tolerance {} (relative; {} here): item {}, margin {}",
            crate::print::short(self.tolerance),
            crate::print::short(self.band),
            self.item,
            crate::print::short(self.margin)
        )
    }
}

/// What [`check`](super::check) found.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CheckReport {
    /// Samples tried.
    pub samples: usize,
    /// Of which uniform.
    pub uniform: usize,
    /// Of which at or beside a threshold.
    pub threshold: usize,
    /// Samples where every MUST item holds (and all comparisons passed).
    pub admissible: usize,
    /// Samples violating a MUST item (the MLD was shown to have no (d, z) there).
    pub must_violating: usize,
    /// Samples skipped inside an `(0, eps)` threshold gap or on a MUST boundary.
    pub skipped: usize,
    /// Samples where the search hit its node limit.
    pub undecided: usize,
    /// Samples whose verdict rests on the tolerance (see [`ToleranceCase`]): not a pass.
    pub cannot_decide: usize,
    /// The first of them.
    pub tolerance_case: Option<ToleranceCase>,
    /// Search nodes over all samples.
    pub nodes: usize,
    /// LPs solved at leaves.
    pub lps: usize,
    /// The first failure, if any.
    pub failure: Option<Counterexample>,
    /// Why the check could not run at all.
    pub not_run: Option<String>,
    /// Definitions forming a cycle (the chain): then each (d, z) the MLD admits is checked
    /// against the definitions and must be the only one, and points where the MLD admits none
    /// are counted as violating MUST (the model has no solution there either way).
    pub cyclic: Option<String>,
}

impl CheckReport {
    /// PASS: something was checked, no failure, nothing undecided (by the search limit or by
    /// the tolerance).
    pub fn passed(&self) -> bool {
        self.failure.is_none()
            && self.not_run.is_none()
            && self.undecided == 0
            && self.cannot_decide == 0
            && self.samples > self.skipped
    }

    /// The summary line: `check: PASS ...` or `check: FAIL ...`.
    pub fn summary(&self) -> String {
        let tolerance = if self.cannot_decide > 0 {
            format!(", {} cannot decide at tolerance", self.cannot_decide)
        } else {
            String::new()
        };
        let counts = format!(
            "{} samples ({} uniform, {} at thresholds): {} admissible, {} violating MUST, {} skipped, {} undecided{tolerance}; {} search nodes, {} LPs",
            self.samples,
            self.uniform,
            self.threshold,
            self.admissible,
            self.must_violating,
            self.skipped,
            self.undecided,
            self.nodes,
            self.lps
        );
        if let Some(why) = &self.not_run {
            return format!("check: FAIL {why}");
        }
        match &self.failure {
            None if self.passed() => match &self.cyclic {
                None => format!("check: PASS {counts}"),
                Some(c) => format!("check: PASS {counts} (definitions in a cycle {c}: checked against the definitions, well posed on these samples)"),
            },
            None if self.undecided > 0 => {
                format!("check: FAIL undecided samples (search limit): {counts}")
            }
            None if self.tolerance_case.is_some() => format!(
                "check: FAIL {}: {counts}",
                self.tolerance_case.as_ref().map(|t| t.summary()).unwrap_or_default()
            ),
            None => format!("check: FAIL nothing checked: {counts}"),
            Some(f) => format!(
                "check: FAIL at sample {}: {}{}",
                f.sample,
                f.what,
                f.item
                    .as_ref()
                    .map(|i| format!(" (item: {i})"))
                    .unwrap_or_default()
            ),
        }
    }

    /// Several lines: the counterexample (if any) then the summary line last.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        if let Some(f) = &self.failure {
            s.push_str(&format!("counterexample (sample {}):\n", f.sample));
            for (n, v) in &f.point {
                s.push_str(&format!("  {n} = {v}\n"));
            }
            s.push_str(&format!("  problem: {}\n", f.what));
            if let Some(i) = &f.item {
                s.push_str(&format!("  implicated item: {i}\n"));
            }
        }
        if let Some(t) = &self.tolerance_case {
            s.push_str(&format!(
                "cannot decide at tolerance {} (sample {}, {} such sample{}):\n",
                crate::print::short(t.tolerance),
                t.sample,
                self.cannot_decide,
                if self.cannot_decide == 1 { "" } else { "s" }
            ));
            for (n, v) in &t.point {
                s.push_str(&format!("  {n} = {v}\n"));
            }
            s.push_str(&format!("  problem: {}\n", t.what));
            s.push_str(&format!(
                "  margin: {} against a tolerance of {} here ({} relative)\n",
                crate::print::short(t.margin),
                crate::print::short(t.band),
                crate::print::short(t.tolerance)
            ));
            s.push_str(&format!("  implicated item: {}\n", t.item));
        }
        s.push_str(&self.summary());
        s.push('\n');
        s
    }
}

impl CheckReport {
    /// The report as JSON: every count, `passed`, the summary line, the counterexample and the
    /// first sample the tolerance cannot decide (`null` when there is none).
    pub fn to_json(&self) -> String {
        let point = |p: &[(String, f64)]| -> serde_json::Value {
            p.iter()
                .map(|(n, v)| (n.clone(), serde_json::json!(v)))
                .collect::<serde_json::Map<_, _>>()
                .into()
        };
        let failure = self.failure.as_ref().map(|f| {
            serde_json::json!({
                "sample": f.sample,
                "point": point(&f.point),
                "what": f.what,
                "item": f.item,
            })
        });
        let tolerance = self.tolerance_case.as_ref().map(|t| {
            serde_json::json!({
                "sample": t.sample,
                "point": point(&t.point),
                "tolerance": t.tolerance,
                "band": t.band,
                "margin": t.margin,
                "what": t.what,
                "item": t.item,
                "summary": t.summary(),
            })
        });
        let v = serde_json::json!({
            "passed": self.passed(),
            "summary": self.summary(),
            "samples": self.samples,
            "uniform": self.uniform,
            "threshold": self.threshold,
            "admissible": self.admissible,
            "must_violating": self.must_violating,
            "skipped": self.skipped,
            "undecided": self.undecided,
            "cannot_decide": self.cannot_decide,
            "nodes": self.nodes,
            "lps": self.lps,
            "failure": failure,
            "cannot_decide_at_tolerance": tolerance,
            "not_run": self.not_run,
            "cyclic": self.cyclic,
        });
        let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
        s.push('\n');
        s
    }
}
