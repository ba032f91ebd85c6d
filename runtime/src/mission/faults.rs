//! Faults injected into the closed loop (the scenario's `[faults]` table,
//! [`crate::scenario::faults`]): when each acts, and the counts of what was injected.
//!
//! Faults act at two places of the loop. On the world ([`FaultInjector::before_sample`]): an
//! obstacle that jumps next to a vehicle, an obstacle that moves towards one, a motor that gives
//! less thrust. On the measurement path between the world and the controllers
//! ([`FaultInjector::corrupt`]): a vehicle's measurement that is NaN or does not arrive, a
//! neighbour's position that a vehicle no longer receives. The controllers' side detects and
//! substitutes ([`super::measure`]); the solver's time limit is a fault of the planner itself.
//! Vehicles are numbered from 1 (the leader), as in `summary.json`; obstacles by their index in
//! `[[obstacles]]` (0 is the first), as in the messages `obstacles[0]`.

use crate::scenario::faults::{Faults, MeasurementFaultKind};
use crate::scenario::{Scenario, Vec3};
use std::collections::BTreeMap;

/// Counted events by kind (the `faults` object of `summary.json`).
pub type FaultCounts = BTreeMap<String, usize>;

/// Add one event of `kind` to `counts`.
pub fn count(counts: &mut FaultCounts, kind: &str, n: usize) {
    if n > 0 {
        *counts.entry(kind.to_string()).or_insert(0) += n;
    }
}

/// Whether time `t` lies in `[start, start + duration)` (sample times carry rounding: a sample
/// at `start` within 1e-9 s counts).
fn within(t: f64, start: f64, duration: f64) -> bool {
    t + 1e-9 >= start && t + 1e-9 < start + duration
}

/// The measurements of one sample as they reach the controllers: per vehicle its state, or
/// `None` when it did not arrive; per vehicle the neighbours whose positions it does not receive.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Measured {
    /// Per vehicle: the measured state (possibly with NaN entries), `None` when dropped.
    pub states: Vec<Option<crate::plant::quadcopter::QuadState>>,
    /// `lost[v][w]`: vehicle `v` receives no position of vehicle `w`.
    pub lost: Vec<Vec<bool>>,
}

/// What the world must change before a sample (see [`FaultInjector::before_sample`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WorldChanges {
    /// Obstacles to move now: (index, new reference point).
    pub jumps: Vec<(usize, Vec3)>,
    /// Obstacles whose velocity changes now: (index, new velocity).
    pub velocities: Vec<(usize, Vec3)>,
    /// Motors whose thrust fraction changes now: (vehicle, motor 0..4, fraction).
    pub motors: Vec<(usize, usize, f64)>,
}

/// The faults of a scenario, stepped through the mission; counts what it injected.
#[derive(Debug, Clone)]
pub struct FaultInjector {
    f: Faults,
    nv: usize,
    ts: f64,
    /// The scenario's own obstacle velocities (restored after an approach).
    base_velocity: Vec<Vec3>,
    jumped: Vec<bool>,
    approaching: Vec<bool>,
    motor_on: Vec<bool>,
    /// Per measurement fault: samples still to corrupt, once started.
    left: Vec<Option<usize>>,
    counts: FaultCounts,
    /// The default time limit of a hybrid solve (s).
    base_limit: f64,
}

impl FaultInjector {
    /// The injector of a validated scenario's `[faults]`.
    pub fn new(sc: &Scenario) -> FaultInjector {
        let f = sc.faults.clone();
        FaultInjector {
            nv: 1 + sc.mission.follower_starts.len(),
            ts: sc.lower.ts,
            base_velocity: sc.obstacles.iter().map(|o| o.velocity).collect(),
            jumped: vec![false; f.obstacle_jump.len()],
            approaching: vec![false; f.obstacle_approach.len()],
            motor_on: vec![false; f.motor.len()],
            left: vec![None; f.measurement.len()],
            counts: FaultCounts::new(),
            base_limit: sc.hybrid.time_limit.unwrap_or(sc.hybrid.thyb),
            f,
        }
    }

    /// True when the scenario has no fault.
    pub fn is_empty(&self) -> bool {
        self.f.is_empty()
    }

    /// What was injected so far, by kind.
    pub fn counts(&self) -> &FaultCounts {
        &self.counts
    }

    /// The changes to the world at time `t` (before the sample's measurement), given the true
    /// positions and velocities of the vehicles and the obstacles' centroids; `jump_to` places
    /// an obstacle next to a vehicle (the world knows the shapes).
    pub fn before_sample(
        &mut self,
        t: f64,
        positions: &[Vec3],
        velocities: &[Vec3],
        centroids: &[Vec3],
        mut jump_to: impl FnMut(usize, &Vec3, &Vec3, &Vec3) -> Vec3,
    ) -> WorldChanges {
        let mut out = WorldChanges::default();
        for (i, e) in self.f.obstacle_jump.iter().enumerate() {
            if !self.jumped[i] && t + 1e-9 >= e.time {
                self.jumped[i] = true;
                let v = e.vehicle - 1;
                let q = jump_to(
                    e.obstacle,
                    &positions[v],
                    &velocities[v],
                    &centroids[e.obstacle],
                );
                out.jumps.push((e.obstacle, q));
                count(&mut self.counts, "obstacle_jumps", 1);
            }
        }
        for (i, e) in self.f.obstacle_approach.iter().enumerate() {
            let on = within(t, e.start, e.duration);
            if on {
                if !self.approaching[i] {
                    count(&mut self.counts, "obstacle_approaches", 1);
                }
                let (p, c) = (positions[e.vehicle - 1], centroids[e.obstacle]);
                let d = [0, 1, 2].map(|a| p[a] - c[a]);
                let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let vel = if n > 1e-9 {
                    d.map(|x| e.speed * x / n)
                } else {
                    [0.0; 3]
                };
                out.velocities.push((e.obstacle, vel));
            } else if self.approaching[i] {
                out.velocities
                    .push((e.obstacle, self.base_velocity[e.obstacle]));
            }
            self.approaching[i] = on;
        }
        for (i, e) in self.f.motor.iter().enumerate() {
            let on = t + 1e-9 >= e.start && e.duration.is_none_or(|d| t + 1e-9 < e.start + d);
            if on != self.motor_on[i] {
                if on {
                    count(&mut self.counts, "motor_faults", 1);
                }
                out.motors
                    .push((e.vehicle - 1, e.motor - 1, if on { e.thrust } else { 1.0 }));
                self.motor_on[i] = on;
            }
        }
        out
    }

    /// The measurements of the sample at time `t` as the controllers receive them, from the
    /// true states.
    /// `m` is reused from sample to sample.
    pub fn corrupt(
        &mut self,
        t: f64,
        truth: &[crate::plant::quadcopter::QuadState],
        m: &mut Measured,
    ) {
        use crate::plant::quadcopter::idx;
        m.states.clear();
        m.states.extend(truth.iter().map(|s| Some(*s)));
        m.lost.resize(self.nv, Vec::new());
        for row in &mut m.lost {
            row.clear();
            row.resize(self.nv, false);
        }
        for (i, e) in self.f.measurement.iter().enumerate() {
            if self.left[i].is_none() && t + 1e-9 >= e.start {
                self.left[i] = Some(e.samples);
            }
            let Some(n) = self.left[i].filter(|n| *n > 0) else {
                continue;
            };
            self.left[i] = Some(n - 1);
            let v = e.vehicle - 1;
            match e.kind {
                MeasurementFaultKind::Nan => {
                    if let Some(s) = &mut m.states[v] {
                        for k in [idx::X, idx::Y, idx::Z] {
                            s[k] = f64::NAN;
                        }
                    }
                    count(&mut self.counts, "nan_measurements", 1);
                }
                MeasurementFaultKind::Dropped => {
                    m.states[v] = None;
                    count(&mut self.counts, "dropped_measurements", 1);
                }
            }
        }
        for e in &self.f.neighbour_lost {
            if within(t, e.start, e.duration) {
                m.lost[e.vehicle - 1][e.neighbour - 1] = true;
            }
        }
    }

    /// Per vehicle, the time limit of its hybrid solve at time `t` (s), and whether it is a
    /// fault's.
    pub fn time_limits(&self, t: f64) -> Vec<(f64, bool)> {
        let mut out = vec![(self.base_limit, false); self.nv];
        for e in &self.f.solver_time_limit {
            if within(t, e.start, e.duration) {
                for (v, slot) in out.iter_mut().enumerate() {
                    if e.vehicle.is_none_or(|w| w == v + 1) {
                        *slot = (slot.0.min(e.limit), true);
                    }
                }
            }
        }
        out
    }

    /// Count `n` events of `kind` (the loop counts what only it sees, e.g. solves under an
    /// injected time limit).
    pub fn count(&mut self, kind: &str, n: usize) {
        count(&mut self.counts, kind, n);
    }

    /// Sample time (s).
    pub fn ts(&self) -> f64 {
        self.ts
    }
}
