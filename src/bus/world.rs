//! The world's end of the bus: a [`Formation`] whose controllers are other processes. It
//! publishes every vehicle's measurement, collects their commands and hands them to the one
//! mission loop ([`runtime::mission::run_mission`]).

use super::schema::{now_ns, Beacon, Command, Control, Keys, Measured, VERSION};
use super::transport::{Bus, BusError, Pub, Sub};
use super::Clock;
use runtime::mission::{Commands, Formation, LinkLog, Measurement, MissionError, Observer};
use runtime::planner::{PlannerKind, SolveReport};
use runtime::plant::quadcopter::QuadInput;
use serde_json::json;
use std::time::{Duration, Instant};

/// How long the world waits for a vehicle: its hello before the start, and in lockstep each
/// answer (a hybrid solve in a debug build on a loaded machine can take seconds).
#[derive(Debug, Clone, Copy)]
pub struct Waits {
    /// For every vehicle's hello.
    pub hello: Duration,
    /// For each answer in lockstep.
    pub answer: Duration,
}

impl Default for Waits {
    fn default() -> Self {
        Waits {
            hello: Duration::from_secs(120),
            answer: Duration::from_secs(120),
        }
    }
}

/// The last command heard from a vehicle.
#[derive(Debug, Clone)]
struct Last {
    voltages: QuadInput,
    setpoint: [f64; 3],
}

/// The world's side of the bus, one instance per run.
pub struct BusWorld {
    clock: Clock,
    ts: f64,
    waits: Waits,
    measured: Vec<Pub>,
    control: Pub,
    commands: Sub,
    hellos: Sub,
    last: Vec<Last>,
    /// Whether each vehicle missed the last sample (for episodes in the log).
    missing: Vec<bool>,
    /// Whether each vehicle has answered a sample, and whether it said hello since (restarted).
    answered: Vec<bool>,
    restarted: Vec<bool>,
    /// Neighbours each vehicle reported stale at the last sample.
    stale: Vec<Vec<usize>>,
    start: Option<Instant>,
    log: LinkLog,
    command_latency_s: Vec<f64>,
    measured_latency_s: Vec<f64>,
    round_trip_s: Vec<f64>,
    published_at: Instant,
}

impl BusWorld {
    /// Declare the world's keys on `bus` for vehicles starting at `starts`, hovering at `hover`
    /// volts until they answer.
    pub fn new(
        bus: &Bus,
        keys: &Keys,
        starts: &[[f64; 3]],
        hover: f64,
        ts: f64,
        clock: Clock,
        waits: Waits,
    ) -> Result<BusWorld, BusError> {
        let vehicles = starts.len();
        let measured = (1..=vehicles)
            .map(|i| bus.publisher(keys.measured(i)))
            .collect::<Result<_, _>>()?;
        Ok(BusWorld {
            clock,
            ts,
            waits,
            measured,
            control: bus.publisher(keys.control())?,
            commands: bus.subscriber(keys.commands())?,
            hellos: bus.subscriber(keys.beacons())?,
            last: starts
                .iter()
                .map(|s| Last {
                    voltages: QuadInput::repeat(hover),
                    setpoint: *s,
                })
                .collect(),
            missing: vec![false; vehicles],
            answered: vec![false; vehicles],
            restarted: vec![false; vehicles],
            stale: vec![Vec::new(); vehicles],
            start: None,
            log: LinkLog::default(),
            command_latency_s: Vec::new(),
            measured_latency_s: Vec::new(),
            round_trip_s: Vec::new(),
            published_at: Instant::now(),
        })
    }

    /// Wait until every vehicle has said hello, then tell them all to start.
    pub fn wait_for_vehicles(&mut self) -> Result<(), BusError> {
        let nv = self.last.len();
        let mut heard = vec![false; nv];
        let t0 = Instant::now();
        while heard.iter().any(|h| !h) {
            let left = self.waits.hello.saturating_sub(t0.elapsed());
            if left.is_zero() {
                let who: Vec<String> = (0..nv)
                    .filter(|v| !heard[*v])
                    .map(|v| (v + 1).to_string())
                    .collect();
                return Err(BusError::Silent(format!(
                    "vehicles {} did not say hello within {:.0} s",
                    who.join(", "),
                    self.waits.hello.as_secs_f64()
                )));
            }
            if let Some(b) = self.hellos.recv::<Beacon>(left)? {
                if (1..=nv).contains(&b.vehicle) {
                    heard[b.vehicle - 1] = true;
                }
            }
        }
        self.control.send(&Control {
            v: VERSION,
            event: "start".into(),
        })
    }

    /// Tell every process that the run is over.
    pub fn finish(&self) -> Result<(), BusError> {
        self.control.send(&Control {
            v: VERSION,
            event: "end".into(),
        })
    }

    fn event(&mut self, t: f64, v: Option<usize>, kind: &str, what: String) {
        *self.log.counts.entry(kind.into()).or_insert(0) += 1;
        self.log.events.push((t, v, what));
    }

    fn count(&mut self, kind: &str) {
        *self.log.counts.entry(kind.into()).or_insert(0) += 1;
    }

    /// Later hellos are restarted vehicles; other beacons are for the vehicles only.
    fn drain_hellos(&mut self, t: f64) -> Result<(), BusError> {
        while let Some(b) = self.hellos.try_recv::<Beacon>()? {
            let v = b.vehicle.wrapping_sub(1);
            if b.sample.is_none() && v < self.last.len() && self.answered[v] && !self.restarted[v] {
                self.restarted[v] = true;
                self.event(
                    t,
                    Some(v),
                    "vehicle_restart",
                    "said hello again (restarted)".into(),
                );
            }
        }
        Ok(())
    }
}

fn link(e: BusError) -> MissionError {
    MissionError::Link(e.to_string())
}

fn solve_report(v: usize, s: &super::schema::Solve) -> SolveReport {
    SolveReport {
        vehicle: Some(v),
        status: s.status.clone(),
        nodes: s.nodes,
        solve_time_s: s.solve_time_s,
        fallback: s.fallback,
        note: s.note.clone(),
    }
}

/// Median and 99th percentile (ms) of times in seconds.
fn percentiles_ms(xs: &[f64]) -> serde_json::Value {
    if xs.is_empty() {
        return json!({"median": null, "p99": null, "max": null, "count": 0});
    }
    let mut v: Vec<f64> = xs.iter().map(|x| x * 1e3).collect();
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    json!({"median": at(0.5), "p99": at(0.99), "max": v[v.len() - 1], "count": v.len()})
}

impl Formation for BusWorld {
    fn kind(&self) -> PlannerKind {
        PlannerKind::Decentralized
    }

    fn command(
        &mut self,
        m: &Measurement,
        _observer: &mut dyn Observer,
        out: &mut Commands,
    ) -> Result<(), MissionError> {
        let nv = self.last.len();
        let start = *self.start.get_or_insert_with(Instant::now);
        let deadline = start + Duration::from_secs_f64((m.sample + 1) as f64 * self.ts);
        if self.clock == Clock::Realtime {
            // the world keeps the wall clock: sample k goes out at k Ts
            let due = start + Duration::from_secs_f64(m.sample as f64 * self.ts);
            if let Some(d) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(d);
            }
        }
        self.drain_hellos(m.time_s).map_err(link)?;
        let obstacles: Vec<[f64; 3]> = m.obstacles.to_vec();
        self.published_at = Instant::now();
        for (v, p) in self.measured.iter().enumerate() {
            let mut state = [0.0; 12];
            state.copy_from_slice(m.states[v].as_slice());
            p.send(&Measured {
                v: VERSION,
                vehicle: v + 1,
                sample: m.sample,
                time_s: m.time_s,
                hybrid_step: m.hybrid_step,
                active: m.active[v],
                state,
                obstacles: obstacles.clone(),
                sent_ns: now_ns(),
            })
            .map_err(link)?;
        }
        let mut got: Vec<Option<Command>> = vec![None; nv];
        while got.iter().any(Option::is_none) {
            let wait = match self.clock {
                Clock::Lockstep => self.waits.answer,
                Clock::Realtime => deadline.saturating_duration_since(Instant::now()),
            };
            if wait.is_zero() && self.clock == Clock::Realtime {
                break;
            }
            let Some(c) = self.commands.recv::<Command>(wait).map_err(link)? else {
                if self.clock == Clock::Lockstep {
                    let v = got.iter().position(Option::is_none).unwrap_or(0);
                    return Err(MissionError::Link(format!(
                        "vehicle {} did not answer sample {} within {:.0} s (lockstep)",
                        v + 1,
                        m.sample,
                        self.waits.answer.as_secs_f64()
                    )));
                }
                break;
            };
            if !(1..=nv).contains(&c.vehicle) {
                continue;
            }
            let v = c.vehicle - 1;
            if c.sample != m.sample {
                // an answer to an earlier sample, after its deadline
                self.count("late_command");
                continue;
            }
            self.command_latency_s
                .push(now_ns().saturating_sub(c.sent_ns) as f64 * 1e-9);
            self.measured_latency_s.push(c.measured_latency_s);
            self.round_trip_s
                .push(self.published_at.elapsed().as_secs_f64());
            got[v] = Some(c);
        }
        out.voltages.clear();
        out.setpoints.clear();
        out.lmpc.clear();
        out.solves.clear();
        for (v, c) in got.into_iter().enumerate() {
            match c {
                Some(c) => {
                    if self.missing[v] {
                        self.event(
                            m.time_s,
                            Some(v),
                            "vehicle_answering_again",
                            format!("answered again at sample {}", m.sample),
                        );
                    }
                    self.missing[v] = false;
                    self.answered[v] = true;
                    self.restarted[v] = false;
                    let stale: Vec<usize> = c.stale.clone();
                    if stale != self.stale[v] {
                        let new: Vec<usize> = stale
                            .iter()
                            .copied()
                            .filter(|n| !self.stale[v].contains(n))
                            .collect();
                        for n in new {
                            self.event(
                                m.time_s,
                                Some(v),
                                "neighbour_silent",
                                format!(
                                    "vehicle {n} silent: planning with its last known position"
                                ),
                            );
                        }
                        self.stale[v] = stale;
                    }
                    if !c.stale.is_empty() {
                        self.count("stale_neighbour_samples");
                    }
                    self.last[v] = Last {
                        voltages: QuadInput::from_column_slice(&c.voltages),
                        setpoint: c.setpoint,
                    };
                    out.lmpc.push(c.lmpc);
                    if let Some(s) = &c.hybrid {
                        out.solves.push(solve_report(v, s));
                    }
                }
                None => {
                    self.count("deadline_miss");
                    if !self.missing[v] {
                        self.event(
                            m.time_s,
                            Some(v),
                            "vehicle_silent",
                            format!(
                                "missed the deadline of sample {}: keeping its last voltages",
                                m.sample
                            ),
                        );
                    }
                    self.missing[v] = true;
                    out.lmpc.push(None);
                }
            }
            out.voltages.push(self.last[v].voltages);
            out.setpoints.push(self.last[v].setpoint);
        }
        Ok(())
    }

    fn links(&mut self) -> LinkLog {
        let (n, last) = self.commands.malformed();
        if n > 0 {
            self.log.counts.insert("malformed_message".into(), n);
            self.log.events.push((
                0.0,
                None,
                format!(
                    "{n} malformed commands skipped, the last: {}",
                    last.unwrap_or_default()
                ),
            ));
        }
        let mut log = std::mem::take(&mut self.log);
        log.stats = Some(json!({
            "clock": self.clock.as_str(),
            "deadline_misses": log.counts.get("deadline_miss").copied().unwrap_or(0),
            "command_latency_ms": percentiles_ms(&self.command_latency_s),
            "measured_latency_ms": percentiles_ms(&self.measured_latency_s),
            "round_trip_ms": percentiles_ms(&self.round_trip_s),
        }));
        log
    }
}
