//! The scenario's `[faults]` table: what goes wrong, when (the closed loop injects them:
//! `crate::mission::faults`), and its validation against the scenario's vehicles and obstacles.
//! Vehicles are numbered from 1 (the leader), as in `summary.json`; obstacles by their index in
//! `[[obstacles]]` (0 is the first), as in the messages `obstacles[0]`.

use super::{Scenario, ScenarioError};
use serde::{Deserialize, Serialize};

/// The `[faults]` table: every list is empty by default (no fault).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Faults {
    /// Hybrid solves under a short time limit.
    pub solver_time_limit: Vec<SolverTimeLimitFault>,
    /// NaN or missing measurements of a vehicle.
    pub measurement: Vec<MeasurementFault>,
    /// Obstacles that jump into a vehicle's safety area.
    pub obstacle_jump: Vec<ObstacleJumpFault>,
    /// Obstacles that move towards a vehicle.
    pub obstacle_approach: Vec<ObstacleApproachFault>,
    /// A neighbour's position that a vehicle no longer receives.
    pub neighbour_lost: Vec<NeighbourLostFault>,
    /// Motors that give less thrust.
    pub motor: Vec<MotorFault>,
}

impl Faults {
    /// True when no fault is configured.
    pub fn is_empty(&self) -> bool {
        self.solver_time_limit.is_empty()
            && self.measurement.is_empty()
            && self.obstacle_jump.is_empty()
            && self.obstacle_approach.is_empty()
            && self.neighbour_lost.is_empty()
            && self.motor.is_empty()
    }
}

fn default_limit() -> f64 {
    1e-3
}

fn default_fraction() -> f64 {
    0.5
}

/// The hybrid solves of a vehicle (or of all) run with `limit` over `[start, start + duration)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverTimeLimitFault {
    /// The vehicle (1 = leader); absent: every vehicle (and the centralized solve).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<usize>,
    /// Start (s).
    pub start: f64,
    /// Length of the window (s).
    pub duration: f64,
    /// The time limit of each solve in the window (s; default 0.001).
    #[serde(default = "default_limit")]
    pub limit: f64,
}

/// How a measurement is corrupted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeasurementFaultKind {
    /// The position entries read NaN.
    Nan,
    /// No measurement arrives at all.
    Dropped,
}

/// `samples` consecutive measurements of a vehicle, from the first sample at or after `start`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementFault {
    /// The vehicle (1 = leader).
    pub vehicle: usize,
    /// Start (s).
    pub start: f64,
    /// Number of samples `Ts` affected.
    pub samples: usize,
    /// `"nan"` or `"dropped"`.
    pub kind: MeasurementFaultKind,
}

/// At the first sample at or after `time`, obstacle `obstacle` moves so that vehicle
/// `vehicle` sits halfway between the obstacle's surface and its safety area's, the obstacle's
/// centroid at the vehicle's altitude and ahead of it (along its horizontal velocity; from the
/// obstacle's old side when it hardly moves).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleJumpFault {
    /// The obstacle (index in `[[obstacles]]`).
    pub obstacle: usize,
    /// The vehicle (1 = leader).
    pub vehicle: usize,
    /// When (s).
    pub time: f64,
}

/// Over `[start, start + duration)` obstacle `obstacle` moves at `speed` towards vehicle
/// `vehicle`'s true position (re-aimed every sample); then it keeps its scenario velocity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleApproachFault {
    /// The obstacle (index in `[[obstacles]]`).
    pub obstacle: usize,
    /// The vehicle (1 = leader).
    pub vehicle: usize,
    /// Start (s).
    pub start: f64,
    /// Length (s).
    pub duration: f64,
    /// Speed (m/s).
    pub speed: f64,
}

/// Over `[start, start + duration)` vehicle `vehicle` receives no position of `neighbour`
/// (its planner predicts it from the last one received).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NeighbourLostFault {
    /// The vehicle that loses its neighbour (1 = leader).
    pub vehicle: usize,
    /// The neighbour whose position is lost.
    pub neighbour: usize,
    /// Start (s).
    pub start: f64,
    /// Length (s).
    pub duration: f64,
}

/// From `start` (for `duration`, or to the end) motor `motor` of `vehicle` gives `thrust` times
/// its normal thrust.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorFault {
    /// The vehicle (1 = leader).
    pub vehicle: usize,
    /// The motor (1..=4, the plant's `V1..V4`).
    pub motor: usize,
    /// Start (s).
    pub start: f64,
    /// Length (s); absent: to the end of the mission.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Fraction of the normal thrust, in [0, 1] (default 0.5).
    #[serde(default = "default_fraction")]
    pub thrust: f64,
}

/// A `[faults]` entry that names no existing vehicle, obstacle or motor, or has a time, length
/// or fraction out of range (messages name the key).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FaultError {
    /// A time that is not finite and nonnegative.
    #[error("{key} = {value} must be finite and >= 0 (s)")]
    Time {
        /// The key (`faults.motor[0].start`, ...).
        key: String,
        /// Its value.
        value: f64,
    },
    /// A length or limit that is not finite and positive.
    #[error("{key} = {value} must be finite and positive")]
    Positive {
        /// The key.
        key: String,
        /// Its value.
        value: f64,
    },
    /// A vehicle number outside 1..=count.
    #[error("{key} = {value}: vehicles are numbered 1 (the leader) to {count}")]
    Vehicle {
        /// The key.
        key: String,
        /// Its value.
        value: usize,
        /// Number of vehicles.
        count: usize,
    },
    /// An obstacle named in a scenario without obstacles.
    #[error("{key} = {value}: the scenario has no obstacles")]
    NoObstacles {
        /// The key.
        key: String,
        /// Its value.
        value: usize,
    },
    /// An obstacle index beyond the last.
    #[error("{key} = {value}: obstacles are numbered 0 to {last} (their order in [[obstacles]])")]
    Obstacle {
        /// The key.
        key: String,
        /// Its value.
        value: usize,
        /// The last obstacle index.
        last: usize,
    },
    /// A measurement fault of no samples.
    #[error("{key}.samples must be at least 1")]
    NoSamples {
        /// The entry's key.
        key: String,
    },
    /// A vehicle losing itself as a neighbour.
    #[error("{key}.neighbour = {value} is the vehicle itself")]
    SelfNeighbour {
        /// The entry's key.
        key: String,
        /// The neighbour.
        value: usize,
    },
    /// A motor number outside 1..=4.
    #[error("{key}.motor = {value}: motors are numbered 1 to 4")]
    Motor {
        /// The entry's key.
        key: String,
        /// Its value.
        value: usize,
    },
    /// A thrust fraction outside [0, 1].
    #[error("{key}.thrust = {value} must be in [0, 1] (a fraction of the normal thrust)")]
    Thrust {
        /// The entry's key.
        key: String,
        /// Its value.
        value: f64,
    },
}

fn check_time(key: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(FaultError::Time {
            key: key.into(),
            value: v,
        }
        .into())
    }
}

fn check_positive(key: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(FaultError::Positive {
            key: key.into(),
            value: v,
        }
        .into())
    }
}

fn check_vehicle(key: &str, v: usize, nv: usize) -> Result<(), ScenarioError> {
    if (1..=nv).contains(&v) {
        Ok(())
    } else {
        Err(FaultError::Vehicle {
            key: key.into(),
            value: v,
            count: nv,
        }
        .into())
    }
}

fn check_obstacle(key: &str, i: usize, n: usize) -> Result<(), ScenarioError> {
    if i < n {
        Ok(())
    } else if n == 0 {
        Err(FaultError::NoObstacles {
            key: key.into(),
            value: i,
        }
        .into())
    } else {
        Err(FaultError::Obstacle {
            key: key.into(),
            value: i,
            last: n - 1,
        }
        .into())
    }
}

impl Scenario {
    /// The `[faults]` table: vehicles, obstacles and motors that exist, times and lengths that
    /// make sense. Messages name the key (`faults.motor[0].vehicle = 4: ...`).
    pub(super) fn validate_faults(&self) -> Result<(), ScenarioError> {
        let f = &self.faults;
        let nv = 1 + self.mission.follower_starts.len();
        let no = self.obstacles.len();
        for (i, e) in f.solver_time_limit.iter().enumerate() {
            let k = format!("faults.solver_time_limit[{i}]");
            if let Some(v) = e.vehicle {
                check_vehicle(&format!("{k}.vehicle"), v, nv)?;
            }
            check_time(&format!("{k}.start"), e.start)?;
            check_positive(&format!("{k}.duration"), e.duration)?;
            check_positive(&format!("{k}.limit"), e.limit)?;
        }
        for (i, e) in f.measurement.iter().enumerate() {
            let k = format!("faults.measurement[{i}]");
            check_vehicle(&format!("{k}.vehicle"), e.vehicle, nv)?;
            check_time(&format!("{k}.start"), e.start)?;
            if e.samples == 0 {
                return Err(FaultError::NoSamples { key: k }.into());
            }
        }
        for (i, e) in f.obstacle_jump.iter().enumerate() {
            let k = format!("faults.obstacle_jump[{i}]");
            check_obstacle(&format!("{k}.obstacle"), e.obstacle, no)?;
            check_vehicle(&format!("{k}.vehicle"), e.vehicle, nv)?;
            check_time(&format!("{k}.time"), e.time)?;
        }
        for (i, e) in f.obstacle_approach.iter().enumerate() {
            let k = format!("faults.obstacle_approach[{i}]");
            check_obstacle(&format!("{k}.obstacle"), e.obstacle, no)?;
            check_vehicle(&format!("{k}.vehicle"), e.vehicle, nv)?;
            check_time(&format!("{k}.start"), e.start)?;
            check_positive(&format!("{k}.duration"), e.duration)?;
            check_positive(&format!("{k}.speed"), e.speed)?;
        }
        for (i, e) in f.neighbour_lost.iter().enumerate() {
            let k = format!("faults.neighbour_lost[{i}]");
            check_vehicle(&format!("{k}.vehicle"), e.vehicle, nv)?;
            check_vehicle(&format!("{k}.neighbour"), e.neighbour, nv)?;
            if e.neighbour == e.vehicle {
                return Err(FaultError::SelfNeighbour {
                    key: k,
                    value: e.neighbour,
                }
                .into());
            }
            check_time(&format!("{k}.start"), e.start)?;
            check_positive(&format!("{k}.duration"), e.duration)?;
        }
        for (i, e) in f.motor.iter().enumerate() {
            let k = format!("faults.motor[{i}]");
            check_vehicle(&format!("{k}.vehicle"), e.vehicle, nv)?;
            if !(1..=4).contains(&e.motor) {
                return Err(FaultError::Motor {
                    key: k,
                    value: e.motor,
                }
                .into());
            }
            check_time(&format!("{k}.start"), e.start)?;
            if let Some(d) = e.duration {
                check_positive(&format!("{k}.duration"), d)?;
            }
            if !(e.thrust.is_finite() && (0.0..=1.0).contains(&e.thrust)) {
                return Err(FaultError::Thrust {
                    key: k,
                    value: e.thrust,
                }
                .into());
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(table: &str) -> String {
        Scenario::from_toml(&format!("[faults]\n{table}\n"))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn every_fault_kind_reads_and_bad_entries_name_their_key() {
        let sc = Scenario::from_toml(
            "[faults]\nsolver_time_limit = [{ start = 1.0, duration = 2.0 }]\n\
             measurement = [{ vehicle = 2, start = 1.0, samples = 3, kind = \"dropped\" }]\n\
             obstacle_jump = [{ obstacle = 3, vehicle = 1, time = 4.0 }]\n\
             obstacle_approach = [{ obstacle = 0, vehicle = 3, start = 0.0, duration = 1.0, \
             speed = 0.2 }]\n\
             neighbour_lost = [{ vehicle = 1, neighbour = 3, start = 2.0, duration = 1.0 }]\n\
             [[faults.motor]]\nvehicle = 1\nmotor = 4\nstart = 3.0\n",
        )
        .unwrap();
        let f = &sc.faults;
        assert_eq!(f.solver_time_limit[0].limit, 1e-3);
        assert_eq!(f.measurement[0].kind, MeasurementFaultKind::Dropped);
        assert_eq!(f.motor[0].thrust, 0.5);
        assert_eq!(f.motor[0].duration, None);
        assert!(!f.is_empty());
        // it round-trips through TOML, and an empty table writes nothing
        assert_eq!(Scenario::from_toml(&sc.to_toml()).unwrap(), sc);
        assert!(!Scenario::default().to_toml().contains("faults"));

        let e = err("motor = [{ vehicle = 4, motor = 1, start = 0.0 }]");
        assert!(e.starts_with("faults.motor[0].vehicle = 4"), "{e}");
        let e = err("motor = [{ vehicle = 1, motor = 5, start = 0.0 }]");
        assert!(e.starts_with("faults.motor[0].motor = 5"), "{e}");
        let e = err("motor = [{ vehicle = 1, motor = 1, start = 0.0, thrust = 1.5 }]");
        assert!(e.starts_with("faults.motor[0].thrust"), "{e}");
        let e = err("obstacle_jump = [{ obstacle = 4, vehicle = 1, time = 1.0 }]");
        assert!(e.contains("obstacles are numbered 0 to 3"), "{e}");
        let e =
            err("neighbour_lost = [{ vehicle = 2, neighbour = 2, start = 0.0, duration = 1.0 }]");
        assert!(e.contains("the vehicle itself"), "{e}");
        let e = err("measurement = [{ vehicle = 1, start = 0.0, samples = 0, kind = \"nan\" }]");
        assert!(e.starts_with("faults.measurement[0].samples"), "{e}");
        let e = err("solver_time_limit = [{ start = -1.0, duration = 1.0 }]");
        assert!(e.starts_with("faults.solver_time_limit[0].start"), "{e}");
        // unknown keys and kinds are parse errors with their location
        let e = Scenario::from_toml("[faults]\nmotor = [{ vehicle = 1, motr = 1, start = 0.0 }]\n")
            .unwrap_err();
        assert!(
            matches!(e, ScenarioError::Parse { span: Some(_), .. }),
            "{e:?}"
        );
        assert!(e.to_string().contains("motr"), "{e}");
        let e = err("measurement = [{ vehicle = 1, start = 0.0, samples = 1, kind = \"zero\" }]");
        assert!(e.contains("faults.measurement[0].kind"), "{e}");
    }
}
