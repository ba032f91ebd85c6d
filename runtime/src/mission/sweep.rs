//! `hysc sweep`: many random missions derived from one scenario, flown in parallel, with a
//! table of their outcomes and the seeds of the worst ones.
//!
//! Case `i` of a sweep with seed `S` is the scenario [`random_scenario`] draws from seed
//! `S + i`, so `--seed S+i --count 1` flies that case alone, with the same result (the runs are
//! deterministic while no solve reaches its time limit). What is random: the leader's start and
//! target, the followers' starts and formation offsets, and the obstacles' positions (each near
//! the straight path from start to target, at a random height). What is kept from the scenario:
//! the mission area, the number of vehicles and obstacles, their shapes and scales, the
//! take-off delays, the duration and every setting; the obstacles stand still. Every case is
//! valid by [`Scenario::validate`], and a few rules more keep it flyable: starts, target and the
//! followers' final places at least [`CLEARANCE_M`] from every obstacle, obstacle centroids at
//! least [`OBSTACLE_SPACING_M`] apart. All cases compile to one model, so each worker thread
//! compiles the planner once and [`fly`]s its cases with it.

use super::error::MissionError;
use super::geometry::PolytopeGeometry;
use super::metrics::Stats;
use super::simulate::{build_planner, effective_scenario, fly, Quiet, SimOptions};
use crate::planner::PlannerKind;
use crate::scenario::{Scenario, Vec3};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Least distance of a start, the target or a follower's final place to an obstacle (m).
pub const CLEARANCE_M: f64 = 1.5;
/// Least horizontal distance between two obstacles' centroids (m).
pub const OBSTACLE_SPACING_M: f64 = 6.0;
/// A collision is explained by a "no safe plan" event of its vehicles at most this many
/// hybrid steps before it ([`super::MissionResult::explained_collisions`]).
pub const EXPLAIN_STEPS: f64 = 3.0;

/// How a sweep runs.
#[derive(Debug, Clone)]
pub struct SweepSettings {
    /// Number of scenarios (1..=100000).
    pub count: usize,
    /// Seed of the first scenario; scenario `i` has seed `seed + i`.
    pub seed: u64,
    /// Worker threads (1..=256).
    pub jobs: usize,
    /// The planning scheme (default: decentralized).
    pub planner: PlannerKind,
    /// Simulated time of each mission (s); `None`: the scenario's.
    pub duration_s: Option<f64>,
    /// Override of `hybrid.between_samples`.
    pub between_samples: Option<bool>,
    /// Folder the scenario's model paths are relative to.
    pub base_dir: Option<PathBuf>,
}

impl Default for SweepSettings {
    fn default() -> Self {
        SweepSettings {
            count: 1,
            seed: 0,
            jobs: 1,
            planner: PlannerKind::Decentralized,
            duration_s: None,
            between_samples: None,
            base_dir: None,
        }
    }
}

/// Why a sweep could not run (bad settings, a scenario or planner that cannot be built).
#[derive(Debug, Clone, thiserror::Error)]
pub enum SweepError {
    /// A setting out of range.
    #[error(transparent)]
    Settings(#[from] SweepSettingsError),
    /// The worker threads could not be started.
    #[error("cannot start {jobs} threads: {reason}")]
    Threads {
        /// `jobs`.
        jobs: usize,
        /// The system's reason.
        reason: String,
    },
    /// No valid scenario was found for a seed within the attempts (the scenario's area is
    /// too small for its vehicles and obstacles).
    #[error(
        "seed {0}: no valid random scenario in 1000 attempts (is the mission area large \
         enough for the vehicles and obstacles?)"
    )]
    NoScenario(u64),
    /// The base scenario or a planner could not be built.
    #[error(transparent)]
    Mission(Box<MissionError>),
}

/// A sweep setting out of range (each message names it).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepSettingsError {
    /// `count` outside 1..=100000.
    #[error("count = {0} must be in 1..=100000")]
    Count(usize),
    /// `jobs` outside 1..=256.
    #[error("jobs = {0} must be in 1..=256")]
    Jobs(usize),
    /// `seed + count - 1` does not fit in a u64.
    #[error("seed = {0} + count overflows a 64-bit seed")]
    SeedOverflow(u64),
    /// A duration that is not a positive number.
    #[error("duration = {0} must be a positive number of seconds")]
    Duration(f64),
}

impl From<MissionError> for SweepError {
    fn from(e: MissionError) -> Self {
        SweepError::Mission(Box::new(e))
    }
}

impl SweepSettings {
    /// Check the ranges.
    pub fn validate(&self) -> Result<(), SweepError> {
        if !(1..=100_000).contains(&self.count) {
            return Err(SweepSettingsError::Count(self.count).into());
        }
        if !(1..=256).contains(&self.jobs) {
            return Err(SweepSettingsError::Jobs(self.jobs).into());
        }
        if self.seed.checked_add(self.count as u64 - 1).is_none() {
            return Err(SweepSettingsError::SeedOverflow(self.seed).into());
        }
        if let Some(d) = self.duration_s {
            if !(d.is_finite() && d > 0.0) {
                return Err(SweepSettingsError::Duration(d).into());
            }
        }
        Ok(())
    }
}

fn uniform(r: &mut SmallRng, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        r.random_range(lo..hi)
    } else {
        0.5 * (lo + hi)
    }
}

fn dist_xy(a: &Vec3, b: &Vec3) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn in_box(p: &Vec3, lo: &Vec3, hi: &Vec3, margin: f64) -> bool {
    (0..2).all(|a| lo[a] + margin <= p[a] && p[a] <= hi[a] - margin)
        && lo[2] <= p[2]
        && p[2] <= hi[2]
}

/// One attempt at a random mission; `None` when a placement failed.
fn attempt(base: &Scenario, r: &mut SmallRng) -> Option<Scenario> {
    let mut sc = base.clone();
    let (lo, hi) = (base.mission.area_min, base.mission.area_max);
    let span = (hi[0] - lo[0]).min(hi[1] - lo[1]);
    let margin = (0.05 * span).min(3.0);
    let z0 = base.mission.leader_start[2].clamp(lo[2], hi[2]);
    let s = [
        uniform(r, lo[0] + margin, hi[0] - margin),
        uniform(r, lo[1] + margin, hi[1] - margin),
        z0,
    ];
    let (zl, zh) = (
        (base.hybrid.z_min + 1.0).max(lo[2]),
        (base.hybrid.z_max - 1.0).min(hi[2]),
    );
    let t = [
        uniform(r, lo[0] + margin, hi[0] - margin),
        uniform(r, lo[1] + margin, hi[1] - margin),
        uniform(r, zl.min(zh), zh.max(zl)),
    ];
    if dist_xy(&s, &t) < 0.45 * span {
        return None;
    }
    let nf = base.mission.follower_starts.len();
    let mut offsets = Vec::with_capacity(nf);
    let mut starts = vec![s];
    for _ in 0..nf {
        let (a, d) = (uniform(r, 0.0, std::f64::consts::TAU), uniform(r, 3.0, 7.0));
        let o = [d * a.cos(), d * a.sin(), 0.0];
        let end = [t[0] - o[0], t[1] - o[1], t[2]];
        if !in_box(&end, &lo, &hi, 1.0) {
            return None;
        }
        offsets.push(o);
        let (a, d) = (uniform(r, 0.0, std::f64::consts::TAU), uniform(r, 2.5, 6.0));
        let p = [s[0] + d * a.cos(), s[1] + d * a.sin(), z0];
        if !in_box(&p, &lo, &hi, 0.5) || starts.iter().any(|q| dist_xy(q, &p) < 2.0) {
            return None;
        }
        starts.push(p);
    }
    let ends: Vec<Vec3> = offsets
        .iter()
        .map(|o| [t[0] - o[0], t[1] - o[1], t[2]])
        .collect();
    let keep_clear: Vec<Vec3> = starts.iter().chain([&t]).chain(&ends).copied().collect();
    let g0 = base.reference_centroid();
    let dir = {
        let d = [t[0] - s[0], t[1] - s[1]];
        let n = d[0].hypot(d[1]);
        [d[0] / n, d[1] / n]
    };
    let mut centroids: Vec<Vec3> = Vec::new();
    for i in 0..sc.obstacles.len() {
        let k = sc.obstacles[i].scale;
        let mut placed = false;
        for _ in 0..200 {
            let lam = uniform(r, 0.15, 0.85);
            let lat = uniform(r, -2.5, 2.5);
            let c = [
                s[0] + lam * (t[0] - s[0]) - lat * dir[1],
                s[1] + lam * (t[1] - s[1]) + lat * dir[0],
                0.0,
            ];
            let qz = uniform(r, lo[2].max(0.0), 3.5f64.min(hi[2]));
            let q = [c[0] - g0[0] / k, c[1] - g0[1] / k, qz];
            let c = [c[0], c[1], qz + g0[2] / k];
            if !in_box(&q, &lo, &hi, 0.0)
                || centroids
                    .iter()
                    .any(|o| dist_xy(o, &c) < OBSTACLE_SPACING_M)
            {
                continue;
            }
            let Some(g) = sc
                .obstacle_polytope(i, &q)
                .and_then(|p| PolytopeGeometry::new(&p))
            else {
                continue;
            };
            if keep_clear.iter().any(|p| g.distance(p) < CLEARANCE_M) {
                continue;
            }
            sc.obstacles[i].position = q;
            sc.obstacles[i].velocity = [0.0; 3];
            centroids.push(c);
            placed = true;
            break;
        }
        if !placed {
            return None;
        }
    }
    let m = &mut sc.mission;
    m.leader_start = s;
    m.target = t;
    m.follower_starts = starts[1..].to_vec();
    m.follower_offsets = offsets;
    sc.validate().ok().map(|_| sc)
}

/// The random mission of `seed` derived from `base` (see the module's doc).
pub fn random_scenario(base: &Scenario, seed: u64) -> Result<Scenario, SweepError> {
    let mut r = SmallRng::seed_from_u64(seed);
    for _ in 0..1000 {
        if let Some(sc) = attempt(base, &mut r) {
            return Ok(sc);
        }
    }
    Err(SweepError::NoScenario(seed))
}

/// The outcome of one mission of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseOutcome {
    /// Its seed (`--seed` of the case alone).
    pub seed: u64,
    /// Contact episodes (vehicle in an obstacle, or two vehicles too close).
    pub collisions: usize,
    /// Of these, the ones explained by a "no safe plan" event
    /// ([`super::MissionResult::explained_collisions`], [`EXPLAIN_STEPS`] hybrid steps).
    pub explained_collisions: usize,
    /// Hybrid solves without a feasible plan (infeasible, or a limit without an incumbent).
    pub no_safe_plan: usize,
    /// Hybrid solves whose plan was not used (the previous one, shifted, was flown).
    pub hybrid_fallbacks: usize,
    /// First time the leader is within the target tolerance (s); `None`: never.
    pub time_to_target_s: Option<f64>,
    /// Hybrid solve times (ms).
    pub hybrid_solve_ms: Stats,
    /// Every hybrid solve time (ms), for the pooled statistics.
    pub solve_ms: Vec<f64>,
    /// Deepest penetration of an obstacle (m).
    pub max_penetration_m: f64,
    /// Smallest distance of a vehicle to an obstacle (m).
    pub min_obstacle_distance_m: f64,
    /// Wall time of the mission (s).
    pub wall_time_s: f64,
}

impl CaseOutcome {
    /// Collisions not explained by a "no safe plan" event.
    pub fn unexplained(&self) -> usize {
        self.collisions - self.explained_collisions
    }

    /// The entry of `sweep.json`.
    pub fn json(&self) -> Value {
        json!({
            "seed": self.seed,
            "collisions": self.collisions,
            "no_safe_plan": self.no_safe_plan,
            "hybrid_fallbacks": self.hybrid_fallbacks,
            "time_to_target_s": self.time_to_target_s,
            "hybrid_solve_ms": self.hybrid_solve_ms,
            "explained_collisions": self.explained_collisions,
            "max_penetration_m": self.max_penetration_m,
            "min_obstacle_distance_m":
                if self.min_obstacle_distance_m.is_finite() { json!(self.min_obstacle_distance_m) } else { Value::Null },
            "wall_time_s": self.wall_time_s,
        })
    }

    /// Ordering key, worst first: unexplained collisions, collisions, penetration, no safe
    /// plan, fallbacks, time to target (never is worst).
    fn badness(&self) -> (usize, usize, f64, usize, usize, f64) {
        (
            self.unexplained(),
            self.collisions,
            self.max_penetration_m,
            self.no_safe_plan,
            self.hybrid_fallbacks,
            self.time_to_target_s.unwrap_or(f64::INFINITY),
        )
    }
}

/// Every case of a sweep, in seed order.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// The scheme flown.
    pub planner: PlannerKind,
    /// Whether the hybrid models used the between-samples condition.
    pub between_samples: bool,
    /// Simulated time of each mission (s).
    pub duration_s: f64,
    /// Worker threads.
    pub jobs: usize,
    /// The cases.
    pub cases: Vec<CaseOutcome>,
    /// Wall time of the whole sweep (s).
    pub wall_time_s: f64,
}

/// Fly `set.count` random missions derived from `base` on `set.jobs` threads; `progress` is
/// called with (done, total) after each mission.
pub fn run_sweep(
    base: &Scenario,
    set: &SweepSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<SweepReport, SweepError> {
    use rayon::prelude::*;
    set.validate()?;
    let wall = std::time::Instant::now();
    let opts = SimOptions {
        planner: set.planner,
        duration_s: set.duration_s,
        between_samples: set.between_samples,
        base_dir: set.base_dir.clone(),
    };
    let base = effective_scenario(base, &opts)?;
    let cases: Vec<(u64, Scenario)> = (0..set.count as u64)
        .map(|i| {
            let seed = set.seed + i;
            random_scenario(&base, seed).map(|sc| (seed, sc))
        })
        .collect::<Result<_, _>>()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(set.jobs)
        .build()
        .map_err(|e| SweepError::Threads {
            jobs: set.jobs,
            reason: e.to_string(),
        })?;
    let done = AtomicUsize::new(0);
    let total = cases.len();
    let first = cases[0].1.clone();
    let window = EXPLAIN_STEPS * base.hybrid.thyb;
    let results: Vec<Result<CaseOutcome, MissionError>> = pool.install(|| {
        cases
            .par_iter()
            .map_init(
                || build_planner(&first, set.planner, set.base_dir.as_deref()),
                |planner, (seed, sc)| {
                    let planner = planner.as_mut().map_err(|e| e.clone())?;
                    let r = fly(sc, planner.as_mut(), &mut Quiet)?;
                    let solve_ms: Vec<f64> = r
                        .hybrid
                        .iter()
                        .flat_map(|h| &h.solves)
                        .map(|s| s.solve_time_s * 1e3)
                        .collect();
                    let out = CaseOutcome {
                        seed: *seed,
                        collisions: r.contacts.collisions,
                        explained_collisions: r.explained_collisions(window),
                        no_safe_plan: r.faults.get("no_safe_plan").copied().unwrap_or(0),
                        hybrid_fallbacks: r.metrics.hybrid_fallbacks,
                        time_to_target_s: r.metrics.time_to_target,
                        hybrid_solve_ms: r.metrics.hybrid_solve_ms,
                        solve_ms,
                        max_penetration_m: r.contacts.max_penetration,
                        min_obstacle_distance_m: r.contacts.nearest_obstacle(),
                        wall_time_s: r.wall_time_s,
                    };
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                    Ok(out)
                },
            )
            .collect()
    });
    let cases = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(SweepReport {
        planner: set.planner,
        between_samples: base.hybrid.between_samples,
        duration_s: base.mission.duration,
        jobs: set.jobs,
        cases,
        wall_time_s: wall.elapsed().as_secs_f64(),
    })
}

impl SweepReport {
    /// `sweep.json`: one entry per scenario, in seed order.
    pub fn json(&self) -> Value {
        Value::Array(self.cases.iter().map(CaseOutcome::json).collect())
    }

    /// The `n` worst cases, worst first (see [`CaseOutcome`]'s ordering), only those with a
    /// collision, a fallback or a target never reached.
    pub fn worst(&self, n: usize) -> Vec<&CaseOutcome> {
        let mut v: Vec<&CaseOutcome> = self
            .cases
            .iter()
            .filter(|c| c.collisions > 0 || c.hybrid_fallbacks > 0 || c.time_to_target_s.is_none())
            .collect();
        v.sort_by(|a, b| {
            let (x, y) = (a.badness(), b.badness());
            y.0.cmp(&x.0)
                .then(y.1.cmp(&x.1))
                .then(y.2.total_cmp(&x.2))
                .then(y.3.cmp(&x.3))
                .then(y.4.cmp(&x.4))
                .then(y.5.total_cmp(&x.5))
                .then(a.seed.cmp(&b.seed))
        });
        v.truncate(n);
        v
    }

    /// The header of [`SweepReport::table_row`] (Markdown).
    pub fn table_header() -> &'static str {
        "| between samples | scenarios | with a collision (episodes) | explained by no safe plan | \
         with no safe plan (events) | with a fallback (steps) | target reached | time to \
         target median / p95 / max | hybrid solve ms median / p95 / max (all solves) |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    }

    /// One Markdown row of outcomes.
    pub fn table_row(&self) -> String {
        let c = &self.cases;
        let with = |f: &dyn Fn(&CaseOutcome) -> usize| {
            (
                c.iter().filter(|x| f(x) > 0).count(),
                c.iter().map(f).sum::<usize>(),
            )
        };
        let col = with(&|x| x.collisions);
        let expl: usize = c.iter().map(|x| x.explained_collisions).sum();
        let nsp = with(&|x| x.no_safe_plan);
        let fb = with(&|x| x.hybrid_fallbacks);
        let ttt: Vec<f64> = c.iter().filter_map(|x| x.time_to_target_s).collect();
        let ts = Stats::of(&ttt);
        let all: Vec<f64> = c.iter().flat_map(|x| x.solve_ms.iter().copied()).collect();
        let ms = Stats::of(&all);
        let mut s = String::new();
        let _ = writeln!(
            s,
            "| {} | {} | {} ({}) | {} of {} | {} ({}) | {} ({}) | {} | {:.1} / {:.1} / {:.1} s | \
             {:.2} / {:.2} / {:.1} |",
            if self.between_samples { "on" } else { "off" },
            c.len(),
            col.0,
            col.1,
            expl,
            col.1,
            nsp.0,
            nsp.1,
            fb.0,
            fb.1,
            ttt.len(),
            ts.median,
            ts.p95,
            ts.max,
            ms.median,
            ms.p95,
            ms.max
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_scenarios_are_valid_and_reproducible() {
        let base = Scenario::default();
        for seed in 0..20 {
            let a = random_scenario(&base, seed).unwrap();
            a.validate().unwrap();
            assert_eq!(a, random_scenario(&base, seed).unwrap());
            assert_eq!(a.obstacles.len(), base.obstacles.len());
            assert_eq!(a.mission.follower_starts.len(), 2);
            assert_ne!(a.mission.target, base.mission.target);
        }
        assert_ne!(
            random_scenario(&base, 1).unwrap(),
            random_scenario(&base, 2).unwrap()
        );
    }

    #[test]
    fn settings_are_checked() {
        let ok = SweepSettings::default();
        ok.validate().unwrap();
        for bad in [
            SweepSettings {
                count: 0,
                ..ok.clone()
            },
            SweepSettings {
                jobs: 0,
                ..ok.clone()
            },
            SweepSettings {
                seed: u64::MAX,
                count: 2,
                ..ok.clone()
            },
            SweepSettings {
                duration_s: Some(-1.0),
                ..ok.clone()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }
}
