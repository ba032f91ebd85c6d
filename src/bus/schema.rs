//! The messages of the formation over a bus (version [`VERSION`]), as JSON on Zenoh keys under a
//! namespace `NS` (default `hysc`). README's "The formation over Zenoh" lists them for readers
//! outside hysc (a ground station, a ROS 2 node through Zenoh).
//!
//! | key | from | message |
//! | --- | --- | --- |
//! | `NS/vehicle/<i>/measured` | world | [`Measured`]: vehicle i's state at sample k, obstacles |
//! | `NS/vehicle/<i>/beacon` | vehicle i | [`Beacon`]: its measured position, to its neighbours |
//! | `NS/vehicle/<i>/command` | vehicle i | [`Command`]: voltages, setpoint and plan for sample k |
//! | `NS/world/control` | world | [`Control`]: start and end of the run |
//!
//! Vehicles are numbered from 1 (the leader) in keys and messages. Floats are written
//! shortest-round-trip and read back exactly, so a lockstep run flies the in-process numbers.

use serde::{Deserialize, Serialize};

/// The schema version every message carries in `v`; a reader refuses other versions.
pub const VERSION: u32 = 1;

/// The world's measurement of one vehicle at sample `k` (published every `Ts`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Measured {
    /// Schema version.
    pub v: u32,
    /// Vehicle number (1 = leader).
    pub vehicle: usize,
    /// Sample index `k`.
    pub sample: usize,
    /// Simulated time `k Ts` (s).
    pub time_s: f64,
    /// The hybrid step index when `k` is one.
    pub hybrid_step: Option<usize>,
    /// Whether the vehicle has taken off.
    pub active: bool,
    /// The 12 states: theta, phi, psi, x, y, z and their rates.
    pub state: [f64; 12],
    /// Measured reference point of every real obstacle.
    pub obstacles: Vec<[f64; 3]>,
    /// Wall clock at sending (ns since the Unix epoch), for latencies.
    pub sent_ns: u64,
}

/// A vehicle's own measured position, sent to its neighbours as soon as it is measured (and,
/// with `sample` empty, as a hello before the run starts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Beacon {
    /// Schema version.
    pub v: u32,
    /// Vehicle number (1 = leader).
    pub vehicle: usize,
    /// The sample measured; `None`: the vehicle is up and waiting for its first measurement.
    pub sample: Option<usize>,
    /// Position (m).
    pub position: [f64; 3],
    /// Velocity (m/s).
    pub velocity: [f64; 3],
    /// Whether the vehicle has taken off.
    pub active: bool,
    /// Wall clock at sending (ns since the Unix epoch).
    pub sent_ns: u64,
}

/// One hybrid solve's outcome, as in `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Solve {
    /// Solver status (`optimal`, `time_limit`, ...).
    pub status: String,
    /// Branch-and-bound nodes.
    pub nodes: usize,
    /// Solve time (s).
    pub solve_time_s: f64,
    /// Whether the previous plan, shifted, was applied instead.
    pub fallback: bool,
    /// Why it fell back.
    pub note: Option<String>,
}

/// A vehicle's answer to sample `k`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Command {
    /// Schema version.
    pub v: u32,
    /// Vehicle number (1 = leader).
    pub vehicle: usize,
    /// The sample answered.
    pub sample: usize,
    /// The four motor voltages (V) over `[k Ts, (k+1) Ts)`.
    pub voltages: [f64; 4],
    /// The position setpoint tracked (m).
    pub setpoint: [f64; 3],
    /// The hybrid plan's setpoints for the following hybrid steps (m).
    pub plan: Vec<[f64; 3]>,
    /// Linear MPC solve time (s) and whether its QP fell back; `None` on the ground.
    pub lmpc: Option<(f64, bool)>,
    /// The hybrid solve of this sample, at a hybrid step in flight.
    pub hybrid: Option<Solve>,
    /// Neighbours (numbers) whose beacon of this sample did not arrive in time: planned with
    /// their last known positions.
    pub stale: Vec<usize>,
    /// One-way latency of the measurement answered (s), as the vehicle saw it.
    pub measured_latency_s: f64,
    /// Wall clock at sending (ns since the Unix epoch).
    pub sent_ns: u64,
}

/// What the world tells every process.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Control {
    /// Schema version.
    pub v: u32,
    /// `start` (every vehicle answered its hello) or `end` (the run is over).
    pub event: String,
}

/// Why a payload is no message of this schema.
#[derive(Debug, thiserror::Error)]
pub enum SchemaError {
    /// Not JSON of the expected shape.
    #[error("malformed message: {0}")]
    Malformed(#[from] serde_json::Error),
    /// Another schema version.
    #[error("schema version {0}, this program reads version {VERSION}")]
    Version(u32),
}

#[derive(Deserialize)]
struct Versioned {
    v: u32,
}

/// Encode a message as JSON.
pub fn encode<T: Serialize>(m: &T) -> Vec<u8> {
    // our own plain structs of numbers, strings and vectors always serialize
    serde_json::to_vec(m).unwrap_or_default()
}

/// Decode a message, checking its version first.
pub fn decode<T: for<'de> Deserialize<'de>>(bytes: &[u8]) -> Result<T, SchemaError> {
    let v: Versioned = serde_json::from_slice(bytes)?;
    if v.v != VERSION {
        return Err(SchemaError::Version(v.v));
    }
    Ok(serde_json::from_slice(bytes)?)
}

/// Wall clock now (ns since the Unix epoch; 0 if the clock is before it).
pub fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// The keys of one run, under a namespace.
#[derive(Debug, Clone)]
pub struct Keys {
    ns: String,
}

impl Keys {
    /// The keys under `ns` (`hysc` by default).
    pub fn new(ns: &str) -> Keys {
        Keys { ns: ns.into() }
    }
    /// `NS/vehicle/<i>/measured` (i from 1).
    pub fn measured(&self, vehicle: usize) -> String {
        format!("{}/vehicle/{vehicle}/measured", self.ns)
    }
    /// `NS/vehicle/<i>/beacon`.
    pub fn beacon(&self, vehicle: usize) -> String {
        format!("{}/vehicle/{vehicle}/beacon", self.ns)
    }
    /// `NS/vehicle/<i>/command`.
    pub fn command(&self, vehicle: usize) -> String {
        format!("{}/vehicle/{vehicle}/command", self.ns)
    }
    /// Every vehicle's beacons: `NS/vehicle/*/beacon`.
    pub fn beacons(&self) -> String {
        format!("{}/vehicle/*/beacon", self.ns)
    }
    /// Every vehicle's commands: `NS/vehicle/*/command`.
    pub fn commands(&self) -> String {
        format!("{}/vehicle/*/command", self.ns)
    }
    /// `NS/world/control`.
    pub fn control(&self) -> String {
        format!("{}/world/control", self.ns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_round_trip_exactly_and_versions_are_checked() {
        let m = Measured {
            v: VERSION,
            vehicle: 2,
            sample: 7,
            time_s: 7.0 / 14.0,
            hybrid_step: None,
            active: true,
            state: [
                0.1 + 0.2,
                1.0 / 3.0,
                -2.5e-17,
                4.0,
                5.0,
                6.0,
                7.0,
                8.0,
                9.0,
                1e300,
                -0.0,
                3.0,
            ],
            obstacles: vec![[1.0 / 7.0, 2.0, 3.0]],
            sent_ns: 1,
        };
        let back: Measured = decode(&encode(&m)).unwrap();
        assert_eq!(back, m);
        for (a, b) in back.state.iter().zip(&m.state) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        let other = String::from_utf8(encode(&m))
            .unwrap()
            .replace("\"v\":1", "\"v\":2");
        assert!(matches!(
            decode::<Measured>(other.as_bytes()),
            Err(SchemaError::Version(2))
        ));
        assert!(matches!(
            decode::<Measured>(b"{\"v\":1}"),
            Err(SchemaError::Malformed(_))
        ));
    }
}
