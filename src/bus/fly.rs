//! One vehicle's process: its controller ([`VehicleController`]) fed by its own measurement
//! and its neighbours' beacons, answering every sample with a command.

use super::schema::{now_ns, Beacon, Command, Control, Keys, Measured, Solve, VERSION};
use super::transport::{Bus, BusError, Pub, Sub};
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
    let mut f = Flyer {
        me,
        ts: sc.lower.ts,
        clock,
        faults,
        ctl: VehicleController::new(sc, me, starts[me], base)?,
        measured: bus.subscriber(keys.measured(me + 1))?,
        beacons: bus.subscriber(keys.beacons())?,
        control: bus.subscriber(keys.control())?,
        beacon: bus.publisher(keys.beacon(me + 1))?,
        command: bus.publisher(keys.command(me + 1))?,
        positions: starts.clone(),
        velocities: vec![[0.0; 3]; nv],
        active: vec![false; nv],
        heard: vec![None; nv],
        report: FlyReport::default(),
        draw: Draw(faults.seed ^ (me as u64 + 1).wrapping_mul(0x2545_F491_4F6C_DD1D)),
        last_heard: Instant::now(),
    };
    let mut first = true;
    let mut last_hello = None::<Instant>;
    loop {
        // the run's end, or (before the first sample) a hello every 100 ms
        if f.ended()? {
            return Ok(f.report);
        }
        if first && last_hello.is_none_or(|t| t.elapsed() > Duration::from_millis(100)) {
            f.send_beacon(None, false)?;
            last_hello = Some(Instant::now());
        }
        let Some(m) = f.next_measurement()? else {
            continue;
        };
        let latency = now_ns().saturating_sub(m.sent_ns) as f64 * 1e-9;
        let state = QuadState::from_column_slice(&m.state);
        f.take(&m, &state);
        if first {
            if m.sample > 0 && m.active {
                // a restart in flight: resume from the measured state
                f.ctl.resume(f.positions[f.me]);
            }
            first = false;
        }
        let silent = faults
            .silent
            .is_some_and(|(a, d)| m.time_s >= a && m.time_s < a + d);
        if !silent {
            f.send_beacon(Some(m.sample), m.active)?;
        }
        if f.gather_beacons(m.sample)? {
            return Ok(f.report);
        }
        f.answer(&m, &state, latency)?;
    }
}

/// A vehicle process between samples: its controller, its links, and what it knows of the
/// formation (every vehicle's last heard position and the sample it was heard at).
struct Flyer<'a> {
    me: usize,
    ts: f64,
    clock: Clock,
    faults: &'a FlyFaults,
    ctl: VehicleController,
    measured: Sub,
    beacons: Sub,
    control: Sub,
    beacon: Pub,
    command: Pub,
    positions: Vec<Vec3>,
    velocities: Vec<Vec3>,
    active: Vec<bool>,
    heard: Vec<Option<usize>>,
    report: FlyReport,
    draw: Draw,
    last_heard: Instant,
}

/// How long a vehicle waits for the world before it gives up.
const WORLD_SILENCE: Duration = Duration::from_secs(300);

impl Flyer<'_> {
    /// Whether the world has ended the run.
    fn ended(&self) -> Result<bool, FlyError> {
        Ok(self
            .control
            .try_recv::<Control>()?
            .is_some_and(|c| c.event == "end"))
    }

    /// An error once the world has been silent too long.
    fn check_world(&self) -> Result<(), FlyError> {
        if self.last_heard.elapsed() > WORLD_SILENCE {
            return Err(FlyError::WorldSilent(WORLD_SILENCE.as_secs_f64()));
        }
        Ok(())
    }

    /// This vehicle's position to its neighbours (`sample` `None`: a hello before the first).
    fn send_beacon(&self, sample: Option<usize>, active: bool) -> Result<(), FlyError> {
        self.beacon.send(&Beacon {
            v: VERSION,
            vehicle: self.me + 1,
            sample,
            position: self.positions[self.me],
            velocity: self.velocities[self.me],
            active,
            sent_ns: now_ns(),
        })?;
        Ok(())
    }

    /// The next measurement from the world (in real time the newest: older ones are past
    /// their deadline), `None` when none came within 50 ms.
    fn next_measurement(&mut self) -> Result<Option<Measured>, FlyError> {
        let Some(mut m) = self.measured.recv::<Measured>(Duration::from_millis(50))? else {
            self.check_world()?;
            return Ok(None);
        };
        if self.clock == Clock::Realtime {
            while let Some(n) = self.measured.try_recv::<Measured>()? {
                m = n;
            }
        }
        self.last_heard = Instant::now();
        Ok(Some(m))
    }

    /// The vehicle's own measured state.
    fn take(&mut self, m: &Measured, state: &QuadState) {
        let me = self.me;
        self.positions[me] = pos(state);
        self.velocities[me] = vel(state);
        self.active[me] = m.active;
        self.heard[me] = Some(m.sample);
    }

    /// The neighbours' beacons of `sample`: all of them in lockstep, in real time what arrives
    /// within the window (the others at their last known positions). True when the world ended
    /// the run meanwhile.
    fn gather_beacons(&mut self, sample: usize) -> Result<bool, FlyError> {
        let nv = self.heard.len();
        let window = Instant::now() + Duration::from_secs_f64(BEACON_WINDOW * self.ts);
        while !self.heard.iter().all(|h| *h == Some(sample)) {
            let wait = match self.clock {
                Clock::Lockstep => Duration::from_millis(200),
                Clock::Realtime => window.saturating_duration_since(Instant::now()),
            };
            if wait.is_zero() {
                break;
            }
            match self.beacons.recv::<Beacon>(wait)? {
                Some(b) => {
                    let (Some(k), true) = (b.sample, (1..=nv).contains(&b.vehicle)) else {
                        continue;
                    };
                    let v = b.vehicle - 1;
                    if v != self.me && self.heard[v].is_none_or(|h| k >= h) {
                        self.positions[v] = b.position;
                        self.velocities[v] = b.velocity;
                        self.active[v] = b.active;
                        self.heard[v] = Some(k);
                    }
                }
                None if self.clock == Clock::Lockstep => {
                    if self.ended()? {
                        return Ok(true);
                    }
                    self.check_world()?;
                }
                None => {}
            }
        }
        Ok(false)
    }

    /// Step the controller on the measurement (`latency` s on the way) and send its command
    /// (unless the drop hook drops it).
    fn answer(&mut self, m: &Measured, state: &QuadState, latency: f64) -> Result<(), FlyError> {
        let stale: Vec<usize> = (0..self.heard.len())
            .filter(|v| self.heard[*v] != Some(m.sample))
            .map(|v| v + 1)
            .collect();
        if !stale.is_empty() {
            self.report.stale_samples += 1;
        }
        let view = VehicleView {
            sample: m.sample,
            time_s: m.time_s,
            hybrid_step: m.hybrid_step,
            state,
            positions: &self.positions,
            velocities: &self.velocities,
            active: &self.active,
            obstacles: &m.obstacles,
        };
        let c = self.ctl.step(&view);
        if !self.faults.delay.is_zero() {
            std::thread::sleep(self.faults.delay);
        }
        if self.faults.drop_commands > 0.0 && self.draw.next() < self.faults.drop_commands {
            self.report.dropped += 1;
            return Ok(());
        }
        let mut voltages = [0.0; 4];
        voltages.copy_from_slice(c.voltages.as_slice());
        self.command.send(&Command {
            v: VERSION,
            vehicle: self.me + 1,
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
        self.report.answered += 1;
        Ok(())
    }
}
