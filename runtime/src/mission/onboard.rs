//! What runs on one vehicle: its linear MPC ([`LowerLayer`]) and, for the decentralized scheme,
//! its hybrid planner ([`VehicleController`]). The in-process [`super::simulate()`] and a
//! vehicle's own process (`hysc fly`) call the same pieces, so both fly the same numbers.

use super::error::MissionError;
use crate::mpc::linear::{LinearMpc, LmpcSettings};
use crate::planner::decentralized::vehicle_target;
use crate::planner::model::ModelSource;
use crate::planner::{PlanInput, PlannerKind, SolveReport, VehiclePlanner};
use crate::plant::quadcopter::{QuadInput, QuadState};
use crate::scenario::{Scenario, Vec3};
use std::path::Path;
use std::time::Instant;

/// The lower layer's settings for the scheme `kind` (the potential-field scheme adds its
/// altitude limit).
fn lower_settings(sc: &Scenario, kind: PlannerKind) -> LmpcSettings {
    let mut l = sc.lower.clone();
    if kind == PlannerKind::Potential {
        l.z_max = Some(sc.potential.z_max);
    }
    l
}

/// One vehicle's linear MPC and the voltages it holds.
pub struct LowerLayer {
    mpc: LinearMpc,
    hover: QuadInput,
    flying: bool,
    volts: QuadInput,
}

/// One linear MPC sample: the voltages and, in flight, the solve's time and fallback flag.
#[derive(Debug, Clone, Copy)]
pub struct LowerStep {
    /// Voltages over the next sample.
    pub voltages: QuadInput,
    /// Solve time (s) and whether the QP fell back; `None` on the ground.
    pub solve: Option<(f64, bool)>,
}

impl LowerLayer {
    /// The linear MPC of the scenario for the scheme `kind`, at hover.
    pub fn new(sc: &Scenario, kind: PlannerKind) -> Result<LowerLayer, MissionError> {
        let mut mpc = LinearMpc::new(&sc.vehicle, &lower_settings(sc, kind))?;
        let hover = QuadInput::repeat(sc.vehicle.hover_voltage());
        mpc.reset(&hover);
        Ok(LowerLayer {
            mpc,
            hover,
            flying: false,
            volts: hover,
        })
    }

    /// One sample: hover on the ground; in flight, track `setpoint` from the measured `state`
    /// (the MPC starts from the voltages held at take-off).
    pub fn step(&mut self, active: bool, state: &QuadState, setpoint: Vec3) -> LowerStep {
        if !active {
            self.volts = self.hover;
            return LowerStep {
                voltages: self.volts,
                solve: None,
            };
        }
        if !self.flying {
            self.mpc.reset(&self.volts);
            self.flying = true;
        }
        let t0 = Instant::now();
        let (u, info) = self.mpc.step(state, setpoint);
        let dt = t0.elapsed().as_secs_f64();
        self.volts = u;
        LowerStep {
            voltages: u,
            solve: Some((dt, info.fallback)),
        }
    }
}

/// What one vehicle knows at a sample: its own measured state and the measured positions of
/// all vehicles (its own included, the neighbours' as last heard).
#[derive(Debug, Clone, Copy)]
pub struct VehicleView<'a> {
    /// Sample index `k`.
    pub sample: usize,
    /// Time `k Ts` (s).
    pub time_s: f64,
    /// The hybrid step index when `k` is one (every `Thyb`).
    pub hybrid_step: Option<usize>,
    /// The vehicle's own measured state.
    pub state: &'a QuadState,
    /// Measured position of every vehicle (leader first).
    pub positions: &'a [Vec3],
    /// Measured velocity of every vehicle.
    pub velocities: &'a [Vec3],
    /// Whether each vehicle has taken off.
    pub active: &'a [bool],
    /// Measured reference point of every real obstacle.
    pub obstacles: &'a [Vec3],
}

/// One vehicle's answer to a sample.
#[derive(Debug, Clone)]
pub struct VehicleCommand {
    /// Voltages over the next sample.
    pub voltages: QuadInput,
    /// The setpoint tracked.
    pub setpoint: Vec3,
    /// The plan's setpoints for the following hybrid steps (empty when none).
    pub plan: Vec<Vec3>,
    /// Linear MPC solve time (s) and fallback flag; `None` on the ground.
    pub lmpc: Option<(f64, bool)>,
    /// The hybrid solve's report at a hybrid step in flight.
    pub hybrid: Option<SolveReport>,
}

/// One vehicle's whole controller in the decentralized scheme: its hybrid planner (its target
/// from the leader's measured position) and its linear MPC.
pub struct VehicleController {
    me: usize,
    start: Vec3,
    target: Vec3,
    offsets: Vec<Vec3>,
    planner: VehiclePlanner,
    lower: LowerLayer,
    setpoint: Vec3,
}

impl VehicleController {
    /// Vehicle `me`'s controller (0 = leader), compiled from the scenario's vehicle model
    /// (relative to `base`), starting at `start` (its first setpoint).
    pub fn new(
        sc: &Scenario,
        me: usize,
        start: Vec3,
        base: Option<&Path>,
    ) -> Result<VehicleController, MissionError> {
        let nv = sc.starts().len();
        if me >= nv {
            return Err(MissionError::NoVehicle {
                vehicle: me,
                vehicles: nv,
            });
        }
        let src = ModelSource::vehicle(sc, base)?;
        let planner = VehiclePlanner::new(sc, &src, me, nv, start)?;
        Ok(VehicleController {
            me,
            start,
            target: sc.mission.target,
            offsets: sc.mission.follower_offsets.clone(),
            planner,
            lower: LowerLayer::new(sc, PlannerKind::Decentralized)?,
            setpoint: start,
        })
    }

    /// Resume in flight at the measured position `p` (a restarted process): hold it until the
    /// next hybrid step plans from there.
    pub fn resume(&mut self, p: Vec3) {
        self.planner.hold(p);
        self.setpoint = p;
    }

    /// One sample: plan at a hybrid step, then track the setpoint.
    pub fn step(&mut self, view: &VehicleView) -> VehicleCommand {
        let mut hybrid = None;
        if let Some(step) = view.hybrid_step {
            let input = PlanInput {
                step,
                time_s: view.time_s,
                positions: view.positions,
                velocities: view.velocities,
                active: view.active,
                obstacles: view.obstacles,
                seen_by: None,
            };
            let target = vehicle_target(self.me, self.target, &self.offsets, view.positions[0]);
            let (s, rep) = self.planner.hybrid_step(&input, self.start, target, None);
            self.setpoint = s;
            hybrid = rep;
        }
        let low = self
            .lower
            .step(view.active[self.me], view.state, self.setpoint);
        VehicleCommand {
            voltages: low.voltages,
            setpoint: self.setpoint,
            plan: self.planner.plan_ahead().to_vec(),
            lmpc: low.solve,
            hybrid,
        }
    }
}
