//! Why a scenario could not be loaded: a parse error with its span, or one variant per rule of
//! the validation holding the fields and values it names.

use crate::mpc::linear::LmpcError;
use crate::plant::quadcopter::VehicleError;
use std::fmt;
use std::ops::Range;

/// A point as `[x, y, z]`.
struct P<'a>(&'a [f64; 3]);

impl fmt::Display for P<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}, {}, {}]", self.0[0], self.0[1], self.0[2])
    }
}

/// The mission box as the placement messages name it.
struct Area<'a>(&'a [[f64; 3]; 2]);

impl fmt::Display for Area<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [lo, hi] = self.0;
        write!(
            f,
            "the mission area [{}, {}] x [{}, {}] x [{}, {}] (mission.area_min, mission.area_max)",
            lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]
        )
    }
}

/// Why a scenario could not be loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// Not TOML, or a value of the wrong type or an unknown field.
    #[error("{}", .message.trim_end())]
    Parse {
        /// What is wrong.
        message: String,
        /// Byte span in the source, when known.
        span: Option<Range<usize>>,
    },
    /// A vehicle parameter out of range.
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
    /// A lower-layer setting out of range.
    #[error(transparent)]
    Lower(#[from] LmpcError),
    /// A `[faults]` entry out of range.
    #[error(transparent)]
    Fault(#[from] super::faults::FaultError),
    /// A point or vector with a NaN or infinite entry.
    #[error("{field} must be finite")]
    NotFinite {
        /// The key (`mission.target`, `tetrahedron.a[2]`, ...).
        field: String,
    },
    /// A value that must be finite and positive.
    #[error("{field} = {value} must be finite and positive")]
    NotPositive {
        /// The key.
        field: String,
        /// Its value.
        value: f64,
    },
    /// A value that must be finite and not negative.
    #[error("{field} = {value} must be finite and >= 0")]
    Negative {
        /// The key.
        field: String,
        /// Its value.
        value: f64,
    },
    /// `hybrid.thyb` not a whole multiple of `lower.ts`.
    #[error("hybrid.thyb = {thyb} must be a whole multiple of lower.ts = {ts}")]
    ThybMultiple {
        /// `hybrid.thyb`.
        thyb: f64,
        /// `lower.ts`.
        ts: f64,
    },
    /// `hybrid.horizon` outside 1..=200 (its value).
    #[error("hybrid.horizon = {0} must be in 1..=200")]
    Horizon(usize),
    /// `hybrid.z_min` not below `hybrid.z_max` (or not finite).
    #[error("hybrid.z_min must be below hybrid.z_max")]
    AltitudeRange,
    /// A model path given as an empty string (the key).
    #[error("{0} must not be empty (leave it out for the built-in model)")]
    EmptyModelPath(&'static str),
    /// `tetrahedron.a` and `tetrahedron.b` of different lengths, or empty.
    #[error("tetrahedron.a has {rows} rows and tetrahedron.b {entries} entries; they must match")]
    TetrahedronShape {
        /// Rows of `a`.
        rows: usize,
        /// Entries of `b`.
        entries: usize,
    },
    /// A zero row of `tetrahedron.a` (its index).
    #[error("tetrahedron.a[{0}] is a zero row")]
    ZeroFace(usize),
    /// A NaN or infinite entry of `tetrahedron.b`.
    #[error("tetrahedron.b must be finite")]
    TetrahedronOffsets,
    /// Follower lists of different lengths.
    #[error(
        "mission: {starts} follower_starts but {offsets} follower_offsets and {delays} \
         takeoff_delays"
    )]
    FollowerCounts {
        /// Length of `follower_starts`.
        starts: usize,
        /// Length of `follower_offsets`.
        offsets: usize,
        /// Length of `takeoff_delays`.
        delays: usize,
    },
    /// `mission.area_min` not below `mission.area_max` on some axis.
    #[error(
        "mission.area_min = {} must be below mission.area_max = {} on every axis",
        P(.min),
        P(.max)
    )]
    AreaOrder {
        /// `mission.area_min`.
        min: [f64; 3],
        /// `mission.area_max`.
        max: [f64; 3],
    },
    /// More than 1e8 lower-layer samples.
    #[error("mission.duration is too long (over 1e8 samples)")]
    DurationTooLong,
    /// `metrics.first_sample` after `metrics.last_sample`.
    #[error("metrics.first_sample must not exceed metrics.last_sample")]
    MetricsWindow,
    /// `identify.steps` outside 3..=1000000 (its value).
    #[error("identify.steps = {0} must be in 3..=1000000")]
    IdentifySteps(usize),
    /// A NaN or infinite value in `[identified]` (the axis).
    #[error("identified.{0} must be finite")]
    IdentifiedNotFinite(&'static str),
    /// `hybrid.abstraction = "identified"` without an `[identified]` table.
    #[error(
        "hybrid.abstraction = \"identified\" needs an [identified] table (run \
         `hysc identify --write`)"
    )]
    NoIdentified,
    /// The `[identified]` table could not be rewritten alone.
    #[error(
        "could not rewrite the [identified] table without changing other values (is \
         `identified` set inline elsewhere?)"
    )]
    IdentifiedRewrite,
    /// A start, the target or an obstacle outside the mission box.
    #[error("{name} = {} is outside {}", P(.point), Area(.area))]
    OutsideArea {
        /// The key of the point.
        name: String,
        /// The point.
        point: [f64; 3],
        /// `mission.area_min`, `mission.area_max`.
        area: [[f64; 3]; 2],
    },
    /// An obstacle whose velocity takes it out of the mission box.
    #[error(
        "obstacles[{obstacle}].velocity = {} takes obstacles[{obstacle}] outside {} (its \
         position at the end of the mission, t = {duration} s, is {})",
        P(.velocity),
        Area(.area),
        P(.end)
    )]
    ObstacleLeavesArea {
        /// The obstacle's index.
        obstacle: usize,
        /// Its velocity.
        velocity: [f64; 3],
        /// `mission.duration`.
        duration: f64,
        /// Its position at the end of the mission.
        end: [f64; 3],
        /// `mission.area_min`, `mission.area_max`.
        area: [[f64; 3]; 2],
    },
    /// A start or the target inside an obstacle.
    #[error(
        "{name} = {} is inside obstacles[{obstacle}] (position {}, scale {scale})",
        P(.point),
        P(.position)
    )]
    InsideObstacle {
        /// The key of the point.
        name: String,
        /// The point.
        point: [f64; 3],
        /// The obstacle's index.
        obstacle: usize,
        /// Its position.
        position: [f64; 3],
        /// Its scale.
        scale: f64,
    },
    /// Two starts closer than `metrics.vehicle_collision_distance`.
    #[error(
        "{first} = {} and {second} = {} overlap: {distance} m apart, closer than \
         metrics.vehicle_collision_distance = {min} m",
        P(.first_point),
        P(.second_point)
    )]
    StartsOverlap {
        /// The key of the first start.
        first: String,
        /// The first start.
        first_point: [f64; 3],
        /// The key of the second start.
        second: String,
        /// The second start.
        second_point: [f64; 3],
        /// Their distance (m).
        distance: f64,
        /// `metrics.vehicle_collision_distance` (m).
        min: f64,
    },
    /// A start inside the shape of another vehicle at its start.
    #[error(
        "{name} = {} is inside the shape of the vehicle at {other} = {} (T0 / \
         hybrid.vehicle_scale around it): the hybrid planners keep vehicles outside each \
         other's shape, so every hybrid step would be infeasible",
        P(.point),
        P(.other_point)
    )]
    InsideVehicle {
        /// The key of the start inside.
        name: String,
        /// That start.
        point: [f64; 3],
        /// The key of the other vehicle's start.
        other: String,
        /// That start.
        other_point: [f64; 3],
    },
}

impl ScenarioError {
    /// The `(line, column)` of the error in `source` (from 1) when its span is known.
    pub fn line_col(&self, source: &str) -> Option<(usize, usize)> {
        match self {
            ScenarioError::Parse {
                span: Some(span), ..
            } => {
                let upto = &source[..span.start.min(source.len())];
                let line = upto.matches('\n').count() + 1;
                let col = upto.len() - upto.rfind('\n').map(|i| i + 1).unwrap_or(0) + 1;
                Some((line, col))
            }
            _ => None,
        }
    }

    /// The message with `line:column` prefixed when the span is known in `source`.
    pub fn located(&self, source: &str) -> String {
        match self.line_col(source) {
            Some((line, col)) => format!("{line}:{col}: {self}"),
            None => self.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placement_messages_name_points_and_area() {
        let area = [[0.0, 0.0, 0.0], [10.0, 10.0, 5.0]];
        let e = ScenarioError::OutsideArea {
            name: "mission.target".into(),
            point: [11.0, 1.0, 2.5],
            area,
        };
        assert_eq!(
            e.to_string(),
            "mission.target = [11, 1, 2.5] is outside the mission area [0, 10] x [0, 10] x \
             [0, 5] (mission.area_min, mission.area_max)"
        );
        let e = ScenarioError::Parse {
            message: "bad\n".into(),
            span: Some(4..5),
        };
        assert_eq!(e.located("a\nb = c"), "2:3: bad");
    }
}
