//! One vehicle's process: its controller ([`VehicleController`]) fed by its own measurement
//! and its neighbours' beacons, answering every sample with a command.

use super::schema::{now_ns, Beacon, Command, Control, Keys, Measured, Solve, VERSION};
use super::transport::{Bus, BusError};
use super::Clock;
use runtime::mission::{MissionError, Scenario, VehicleController, VehicleView};
use runtime::plant::quadcopter::{idx, QuadState};
use runtime::scenario::Vec3;
use std::path::Path;
use std::time::{Duration, Instant};

/// Test hooks of a vehicle process: faults of the bus, injected on purpose.
#[derive(Debug, Clone, Default)]
pub struct FlyFaults {
    /// Fraction of this vehicle's commands dropped before sending (0..1).
    pub drop_commands: f64,
    /// Delay added before sending each command.
    pub delay: Duration,
    /// The vehicle stays silent to its neighbours (sends no beacon) over `[from, from + for)`
    /// simulated seconds.
    pub silent: Option<(f64, f64)>,
    /// Seed of the drop draws.
    pub seed: u64,
}

/// Why a vehicle process stopped early.
#[derive(Debug, thiserror::Error)]
pub enum FlyError {
    /// The controller could not be built.
    #[error("{0}")]
    Mission(Box<MissionError>),
    /// The bus failed.
    #[error("{0}")]
    Bus(#[from] BusError),
    /// The world went quiet.
    #[error("no measurement from the world for {0:.0} s")]
    WorldSilent(f64),
}

impl From<MissionError> for FlyError {
    fn from(e: MissionError) -> Self {
        FlyError::Mission(Box::new(e))
    }
}

/// What a vehicle process did.
#[derive(Debug, Clone, Default)]
pub struct FlyReport {
    /// Samples answered.
    pub answered: usize,
    /// Samples planned with at least one neighbour's position from an earlier sample.
    pub stale_samples: usize,
    /// Commands dropped by the test hook.
    pub dropped: usize,
}

/// How long to wait for the neighbours' beacons of a sample in real time: a fraction of `Ts`
/// (the rest is for the solve).
const BEACON_WINDOW: f64 = 0.2;

/// A small deterministic generator for the drop hook (splitmix64).
struct Draw(u64);
impl Draw {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn pos(s: &QuadState) -> Vec3 {
    [s[idx::X], s[idx::Y], s[idx::Z]]
}

fn vel(s: &QuadState) -> Vec3 {
    [s[idx::DX], s[idx::DY], s[idx::DZ]]
}

/// Fly vehicle `me` (0 = leader) of the scenario `sc` (models relative to `base`) over the bus
/// at `endpoint` until the world ends the run.
pub fn fly(
    sc: &Scenario,
    me: usize,
    base: Option<&Path>,
    bus: &Bus,
    keys: &Keys,
    clock: Clock,
    faults: &FlyFaults,
) -> Result<FlyReport, FlyError> {
    let starts = sc.starts();
    let nv = starts.len();
    let mut ctl = VehicleController::new(sc, me, starts[me], base)?;
    let measured = bus.subscriber(keys.measured(me + 1))?;
    let beacons = bus.subscriber(keys.beacons())?;
    let control = bus.subscriber(keys.control())?;
    let beacon = bus.publisher(keys.beacon(me + 1))?;
    let command = bus.publisher(keys.command(me + 1))?;
    let ts = sc.lower.ts;
    let mut positions = starts.clone();
    let mut velocities = vec![[0.0; 3]; nv];
    let mut active = vec![false; nv];
    let mut heard: Vec<Option<usize>> = vec![None; nv];
    let mut report = FlyReport::default();
    let mut draw = Draw(faults.seed ^ (me as u64 + 1).wrapping_mul(0x2545_F491_4F6C_DD1D));
    let mut first = true;
    let world_silence = Duration::from_secs(300);
    let mut last_heard = Instant::now();
    let mut last_hello = None::<Instant>;
    loop {
        // the run's end, or (before the first sample) a hello every 100 ms
        if let Some(c) = control.try_recv::<Control>()? {
            if c.event == "end" {
                return Ok(report);
            }
        }
        if first && last_hello.is_none_or(|t| t.elapsed() > Duration::from_millis(100)) {
            beacon.send(&Beacon {
                v: VERSION,
                vehicle: me + 1,
                sample: None,
                position: positions[me],
                velocity: velocities[me],
                active: false,
                sent_ns: now_ns(),
            })?;
            last_hello = Some(Instant::now());
        }
        let Some(mut m) = measured.recv::<Measured>(Duration::from_millis(50))? else {
            if last_heard.elapsed() > world_silence {
                return Err(FlyError::WorldSilent(world_silence.as_secs_f64()));
            }
            continue;
        };
        // in real time, answer the newest measurement (older ones are past their deadline)
        if clock == Clock::Realtime {
            while let Some(n) = measured.try_recv::<Measured>()? {
                m = n;
            }
        }
        let latency = now_ns().saturating_sub(m.sent_ns) as f64 * 1e-9;
        last_heard = Instant::now();
        let state = QuadState::from_column_slice(&m.state);
        positions[me] = pos(&state);
        velocities[me] = vel(&state);
        active[me] = m.active;
        heard[me] = Some(m.sample);
        if first {
            if m.sample > 0 && m.active {
                // a restart in flight: resume from the measured state
                ctl.resume(positions[me]);
            }
            first = false;
        }
        let silent = faults
            .silent
            .is_some_and(|(a, d)| m.time_s >= a && m.time_s < a + d);
        if !silent {
            beacon.send(&Beacon {
                v: VERSION,
                vehicle: me + 1,
                sample: Some(m.sample),
                position: positions[me],
                velocity: velocities[me],
                active: m.active,
                sent_ns: now_ns(),
            })?;
        }
        // the neighbours' beacons of this sample: all of them in lockstep, in real time what
        // arrives within the window (the others at their last known positions)
        let window = Instant::now() + Duration::from_secs_f64(BEACON_WINDOW * ts);
        loop {
            let fresh = (0..nv).all(|v| heard[v] == Some(m.sample));
            if fresh {
                break;
            }
            let wait = match clock {
                Clock::Lockstep => Duration::from_millis(200),
                Clock::Realtime => window.saturating_duration_since(Instant::now()),
            };
            if wait.is_zero() {
                break;
            }
            match beacons.recv::<Beacon>(wait)? {
                Some(b) => {
                    let (Some(k), true) = (b.sample, (1..=nv).contains(&b.vehicle)) else {
                        continue;
                    };
                    let v = b.vehicle - 1;
                    if v != me && heard[v].is_none_or(|h| k >= h) {
                        positions[v] = b.position;
                        velocities[v] = b.velocity;
                        active[v] = b.active;
                        heard[v] = Some(k);
                    }
                }
                None if clock == Clock::Lockstep => {
                    if let Some(c) = control.try_recv::<Control>()? {
                        if c.event == "end" {
                            return Ok(report);
                        }
                    }
                    if last_heard.elapsed() > world_silence {
                        return Err(FlyError::WorldSilent(world_silence.as_secs_f64()));
                    }
                }
                None => {}
            }
        }
        let stale: Vec<usize> = (0..nv)
            .filter(|v| heard[*v] != Some(m.sample))
            .map(|v| v + 1)
            .collect();
        if !stale.is_empty() {
            report.stale_samples += 1;
        }
        let view = VehicleView {
            sample: m.sample,
            time_s: m.time_s,
            hybrid_step: m.hybrid_step,
            state: &state,
            positions: &positions,
            velocities: &velocities,
            active: &active,
            obstacles: &m.obstacles,
        };
        let c = ctl.step(&view);
        if !faults.delay.is_zero() {
            std::thread::sleep(faults.delay);
        }
        if faults.drop_commands > 0.0 && draw.next() < faults.drop_commands {
            report.dropped += 1;
            continue;
        }
        let mut voltages = [0.0; 4];
        voltages.copy_from_slice(c.voltages.as_slice());
        command.send(&Command {
            v: VERSION,
            vehicle: me + 1,
            sample: m.sample,
            voltages,
            setpoint: c.setpoint,
            plan: c.plan,
            lmpc: c.lmpc,
            hybrid: c.hybrid.map(|r| Solve {
                status: r.status,
                nodes: r.nodes,
                solve_time_s: r.solve_time_s,
                fallback: r.fallback,
                note: r.note,
            }),
            stale,
            measured_latency_s: latency,
            sent_ns: now_ns(),
        })?;
        report.answered += 1;
    }
}
