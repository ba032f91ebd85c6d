//! `hysc world SCENARIO.toml --bus zenoh [--endpoint E] [--clock lockstep|realtime]
//! [--duration S] [--out DIR]`: the plants and obstacles of the mission as a process; the
//! vehicles' controllers are `hysc fly` processes on the bus. Writes what `simulate` writes.

use super::mission::load_scenario;
use super::mission::{check_duration, mission_failure, write_run, CliObserver};
use super::Failure;
use crate::bus::schema::Keys;
use crate::bus::transport::{Bus, Role};
use crate::bus::world::{BusWorld, Waits};
use crate::bus::Clock;
use runtime::mission::report::summary_text;
use runtime::mission::simulate::effective_scenario;
use runtime::mission::{run_mission, MissionError, SimOptions};
use std::path::PathBuf;
use std::time::Instant;

/// The bus the processes talk over (one for now).
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum BusArg {
    /// Zenoh over TCP.
    Zenoh,
}

/// The bus options every process of a formation shares.
#[derive(clap::Args, Clone)]
pub struct BusArgs {
    /// The bus.
    #[arg(long, value_enum)]
    pub bus: BusArg,
    /// The world's Zenoh endpoint (the world listens, the vehicles connect).
    #[arg(long, default_value = "tcp/127.0.0.1:7447")]
    pub endpoint: String,
    /// Lockstep (equals `hysc simulate`) or real time (14 Hz wall clock).
    #[arg(long, value_enum, default_value = "lockstep")]
    pub clock: Clock,
    /// Prefix of every key, so that several runs can share a router.
    #[arg(long, default_value = "hysc")]
    pub namespace: String,
}

/// Arguments of `hysc world`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML; see models/formation.toml).
    scenario: PathBuf,
    #[command(flatten)]
    bus: BusArgs,
    /// Simulated time (s); overrides the scenario's `mission.duration`.
    #[arg(long)]
    duration: Option<f64>,
    /// Output directory (created if missing).
    #[arg(long, default_value = "out")]
    out: PathBuf,
}

/// Run `hysc world`.
pub fn run(a: Args) -> Result<(), Failure> {
    check_duration(a.duration)?;
    let (sc, _) = load_scenario(&a.scenario)?;
    let opts = SimOptions {
        duration_s: a.duration,
        ..Default::default()
    };
    let flown = effective_scenario(&sc, &opts).map_err(|e| mission_failure(&a.scenario, e))?;
    let wall = Instant::now();
    let bus = Bus::open(&Role::Router(a.bus.endpoint.clone())).map_err(Failure::user)?;
    let keys = Keys::new(&a.bus.namespace);
    let mut world = BusWorld::new(
        &bus,
        &keys,
        &flown.starts(),
        flown.vehicle.hover_voltage(),
        flown.lower.ts,
        a.bus.clock,
        Waits::default(),
    )
    .map_err(Failure::user)?;
    let run = match world.wait_for_vehicles() {
        Ok(()) => {
            let mut obs = CliObserver::new("world", None);
            run_mission(&flown, &mut world, &mut obs, wall)
        }
        Err(e) => Err(MissionError::Link(e.to_string())),
    };
    // the vehicles stop either way
    let _ = world.finish();
    let r = run.map_err(|e| mission_failure(&a.scenario, e))?;
    write_run(&a.out, &sc, &r)?;
    out!("{}", summary_text(&r))?;
    if let Some(s) = &r.links.stats {
        let ms = |k: &str, q: &str| s[k][q].as_f64().unwrap_or(f64::NAN);
        outln!(
            "  bus ({}): command latency ms median {:.3}, p99 {:.3}; round trip ms median {:.2}, p99 {:.2}; {} deadline misses",
            a.bus.clock.as_str(),
            ms("command_latency_ms", "median"),
            ms("command_latency_ms", "p99"),
            ms("round_trip_ms", "median"),
            ms("round_trip_ms", "p99"),
            s["deadline_misses"].as_u64().unwrap_or(0),
        )?;
    }
    for (t, v, what) in &r.links.events {
        let who = v.map_or("world".to_string(), |v| format!("vehicle {}", v + 1));
        outln!("  bus at {t:.2} s: {who} {what}")?;
    }
    for (t, v, what) in &r.contacts.events {
        outln!("  contact at {t:.2} s: vehicle {} {what}", v + 1)?;
    }
    outln!("  wrote {}/{{summary.json, trajectories.csv, trajectories_3d.svg, top_view.svg, positions.svg, voltages.svg}}", a.out.display())?;
    Ok(())
}
