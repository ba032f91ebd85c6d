//! The controllers' side of the measurement path: every measurement is checked before a
//! controller sees it, and a NaN, infinite or missing one is replaced by a prediction, so that
//! no non-finite number reaches a QP.
//!
//! A vehicle's own state: each non-finite entry (every entry, when the measurement did not
//! arrive) is taken from the prediction of the last estimate one sample on (position advanced
//! by the velocity, the rest held). A neighbour's position that a vehicle does not receive is
//! predicted from the last one it received, at that one's velocity. An obstacle's non-finite
//! measurement keeps the last finite one. Each substitution is counted.

use super::faults::{count, FaultCounts, Measured};
use crate::plant::quadcopter::{idx, QuadState};
use crate::scenario::Vec3;

/// What one vehicle last received of another: position, velocity, time (s).
#[derive(Debug, Clone, Copy)]
struct Heard {
    p: Vec3,
    v: Vec3,
    t: f64,
}

/// Finite estimates of every vehicle's state and of the obstacles, from the measurements.
#[derive(Debug, Clone)]
pub struct Estimator {
    ts: f64,
    est: Vec<QuadState>,
    /// `heard[v][w]`: what vehicle `v` last received of vehicle `w`.
    heard: Vec<Vec<Heard>>,
    obstacles: Vec<Vec3>,
    counts: FaultCounts,
}

fn pos(s: &QuadState) -> Vec3 {
    [s[idx::X], s[idx::Y], s[idx::Z]]
}

fn vel(s: &QuadState) -> Vec3 {
    [s[idx::DX], s[idx::DY], s[idx::DZ]]
}

impl Estimator {
    /// Estimates starting from the known initial states and obstacle positions; `ts` is the
    /// sample time of [`Estimator::update`].
    pub fn new(initial: &[QuadState], obstacles: &[Vec3], ts: f64) -> Estimator {
        let heard = initial
            .iter()
            .map(|_| {
                initial
                    .iter()
                    .map(|s| Heard {
                        p: pos(s),
                        v: vel(s),
                        t: 0.0,
                    })
                    .collect()
            })
            .collect();
        Estimator {
            ts,
            est: initial.to_vec(),
            heard,
            obstacles: obstacles.to_vec(),
            counts: FaultCounts::new(),
        }
    }

    /// Take one sample's measurements at time `t`: the new estimates, every entry finite.
    pub fn update(&mut self, m: &Measured, t: f64) -> &[QuadState] {
        for (v, e) in self.est.iter_mut().enumerate() {
            let mut pred = *e;
            for a in 0..3 {
                pred[idx::X + a] += self.ts * pred[idx::DX + a];
            }
            let mut substituted = false;
            match m.states.get(v).copied().flatten() {
                Some(s) => {
                    for k in 0..s.len() {
                        if s[k].is_finite() {
                            pred[k] = s[k];
                        } else {
                            substituted = true;
                        }
                    }
                }
                None => substituted = true,
            }
            if substituted {
                count(&mut self.counts, "substituted_measurements", 1);
            }
            // a prediction from finite values is finite unless it overflowed; hold then
            if pred.iter().all(|x| x.is_finite()) {
                *e = pred;
            }
        }
        for (v, row) in self.heard.iter_mut().enumerate() {
            for (w, h) in row.iter_mut().enumerate() {
                let lost = m.lost.get(v).and_then(|r| r.get(w)).copied();
                if !lost.unwrap_or(false) {
                    *h = Heard {
                        p: pos(&self.est[w]),
                        v: vel(&self.est[w]),
                        t,
                    };
                }
            }
        }
        &self.est
    }

    /// The current estimates.
    pub fn states(&self) -> &[QuadState] {
        &self.est
    }

    /// Estimated positions.
    pub fn positions(&self) -> Vec<Vec3> {
        self.est.iter().map(pos).collect()
    }

    /// Estimated velocities.
    pub fn velocities(&self) -> Vec<Vec3> {
        self.est.iter().map(vel).collect()
    }

    /// Per vehicle, every vehicle's position as it knows it at time `t`: its own estimate, and
    /// for each neighbour the last position received, moved on at its velocity when it is
    /// stale (counted as `predicted_neighbours`).
    pub fn views(&mut self, t: f64) -> Vec<Vec<Vec3>> {
        let mut out = Vec::with_capacity(self.heard.len());
        let mut predicted = 0;
        for (v, row) in self.heard.iter().enumerate() {
            let mut view = Vec::with_capacity(row.len());
            for (w, h) in row.iter().enumerate() {
                if w == v || h.t + 1e-9 >= t {
                    view.push(if w == v { pos(&self.est[v]) } else { h.p });
                } else {
                    predicted += 1;
                    let dt = t - h.t;
                    view.push([0, 1, 2].map(|a| h.p[a] + dt * h.v[a]));
                }
            }
            out.push(view);
        }
        count(&mut self.counts, "predicted_neighbours", predicted);
        out
    }

    /// Take the obstacles' measured positions: a non-finite one keeps the last finite one
    /// (counted as `substituted_obstacle_measurements`).
    pub fn obstacles(&mut self, measured: &[Vec3]) -> &[Vec3] {
        for (o, m) in self.obstacles.iter_mut().zip(measured) {
            if m.iter().all(|x| x.is_finite()) {
                *o = *m;
            } else {
                count(&mut self.counts, "substituted_obstacle_measurements", 1);
            }
        }
        &self.obstacles
    }

    /// What was substituted so far, by kind.
    pub fn counts(&self) -> &FaultCounts {
        &self.counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_and_missing_measurements_are_predicted_and_counted() {
        let mut s = QuadState::zeros();
        s[idx::DX] = 1.0;
        let mut e = Estimator::new(&[s, s], &[[0.0; 3]], 0.1);
        let mut bad = s;
        bad[idx::X] = f64::NAN;
        let m = Measured {
            states: vec![Some(bad), None],
            lost: vec![vec![false, true], vec![false, false]],
        };
        let est = e.update(&m, 0.1).to_vec();
        assert!((est[0][idx::X] - 0.1).abs() < 1e-12);
        assert!((est[1][idx::X] - 0.1).abs() < 1e-12);
        assert!(est.iter().all(|x| x.iter().all(|v| v.is_finite())));
        assert_eq!(e.counts()["substituted_measurements"], 2);
        // vehicle 1 last heard vehicle 2 at t = 0: predicted at its velocity
        let views = e.views(0.1);
        assert!((views[0][1][0] - 0.1).abs() < 1e-12);
        assert_eq!(e.counts()["predicted_neighbours"], 1);
        assert_eq!(e.obstacles(&[[f64::NAN, 0.0, 0.0]]), &[[0.0; 3]]);
    }
}
