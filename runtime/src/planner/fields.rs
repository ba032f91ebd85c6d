//! The potential-field scheme as a [`Planner`]: each vehicle's setpoint is its position plus the
//! field at it ([`super::potential::potential_setpoint`]), the targets as in the hybrid schemes.

use super::decentralized::vehicle_target;
use super::potential::{potential_setpoint, FieldObstacle};
use super::{MiqpSink, Plan, PlanInput, Planner, PlannerKind, SolveReport};
use crate::scenario::{PotentialSettings, Scenario, Vec3};

/// The potential-field planner of the paper (section 3, Table 2).
#[derive(Debug, Clone)]
pub struct PotentialFields {
    settings: PotentialSettings,
    /// Sphere radius of each real obstacle and the offset from its reference point to the
    /// centroid of its tetrahedron (the sphere's centre).
    spheres: Vec<(f64, Vec3)>,
    starts: Vec<Vec3>,
    target: Vec3,
    offsets: Vec<Vec3>,
    obstacles: Vec<FieldObstacle>,
}

impl PotentialFields {
    /// The planner of the scenario's `[potential]` table.
    pub fn new(sc: &Scenario) -> PotentialFields {
        let g0 = sc.reference_centroid();
        let spheres = sc
            .obstacles
            .iter()
            .map(|o| (o.radius, [0, 1, 2].map(|a| g0[a] / o.scale)))
            .collect();
        PotentialFields {
            settings: sc.potential.clone(),
            spheres,
            starts: sc.starts(),
            target: sc.mission.target,
            offsets: sc.mission.follower_offsets.clone(),
            obstacles: Vec::with_capacity(sc.obstacles.len()),
        }
    }
}

impl Planner for PotentialFields {
    fn kind(&self) -> PlannerKind {
        PlannerKind::Potential
    }

    fn plan(&mut self, input: &PlanInput, _sink: Option<MiqpSink>) -> Plan {
        let t0 = std::time::Instant::now();
        self.obstacles.clear();
        for ((radius, off), q) in self.spheres.iter().zip(input.obstacles) {
            self.obstacles.push(FieldObstacle {
                centre: [q[0] + off[0], q[1] + off[1], q[2] + off[2]],
                radius: *radius,
            });
        }
        let mut out = Plan::default();
        let leader = input.positions[0];
        for i in 0..self.starts.len() {
            if !input.active[i] {
                out.setpoints.push(self.starts[i]);
                continue;
            }
            let t = vehicle_target(i, self.target, &self.offsets, leader);
            let seen = input.seen_by.map_or(input.positions, |s| &s[i][..]);
            out.setpoints.push(potential_setpoint(
                &self.settings,
                i,
                seen,
                input.velocities,
                input.active,
                &t,
                &self.obstacles,
            ));
        }
        out.solves.push(SolveReport {
            vehicle: None,
            status: "potential".into(),
            nodes: 0,
            solve_time_s: t0.elapsed().as_secs_f64(),
            fallback: false,
            note: None,
        });
        out
    }

    fn reset(&mut self, sc: &Scenario) -> Result<(), super::PlannerError> {
        *self = PotentialFields::new(sc);
        Ok(())
    }
}
