//! `hysc fly SCENARIO.toml --vehicle I --bus zenoh [--endpoint E] [--clock ...]`: one
//! vehicle's controller (its hybrid MPC from the `.hys` model and its linear MPC) as a process,
//! until the world ends the run.

use super::mission::load_scenario;
use super::mission::mission_failure;
use super::world::BusArgs;
use super::Failure;
use crate::bus::fly::{fly, FlyError, FlyFaults};
use crate::bus::schema::Keys;
use crate::bus::transport::{Bus, Role};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Arguments of `hysc fly`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML; see models/formation.toml).
    scenario: PathBuf,
    /// The vehicle flown: 1 is the leader.
    #[arg(long)]
    vehicle: usize,
    #[command(flatten)]
    bus: BusArgs,
    /// Test hook: drop this fraction of the vehicle's commands (0..1).
    #[arg(long, hide = true, default_value_t = 0.0)]
    test_drop: f64,
    /// Test hook: delay every command by this many milliseconds.
    #[arg(long, hide = true, default_value_t = 0)]
    test_delay_ms: u64,
    /// Test hook: send no beacon to the neighbours over FROM:FOR simulated seconds.
    #[arg(long, hide = true, value_name = "FROM:FOR")]
    test_silent: Option<String>,
    /// Test hook: seed of the drop draws.
    #[arg(long, hide = true, default_value_t = 0)]
    test_seed: u64,
}

fn silent(s: &Option<String>) -> Result<Option<(f64, f64)>, Failure> {
    let Some(s) = s else { return Ok(None) };
    let bad = || Failure::user(format!("--test-silent {s}: expected FROM:FOR in seconds"));
    let (a, d) = s.split_once(':').ok_or_else(bad)?;
    let (a, d): (f64, f64) = (a.parse().map_err(|_| bad())?, d.parse().map_err(|_| bad())?);
    Ok(Some((a, d)))
}

/// Run `hysc fly`.
pub fn run(a: Args) -> Result<(), Failure> {
    let (sc, _) = load_scenario(&a.scenario)?;
    let nv = sc.starts().len();
    if a.vehicle == 0 || a.vehicle > nv {
        eprintln!(
            "error: --vehicle {}: the scenario has vehicles 1..={nv}",
            a.vehicle
        );
        return Err(Failure { code: 2 });
    }
    if !(0.0..=1.0).contains(&a.test_drop) {
        return Err(Failure::user("--test-drop must be within 0..1"));
    }
    let faults = FlyFaults {
        drop_commands: a.test_drop,
        delay: Duration::from_millis(a.test_delay_ms),
        silent: silent(&a.test_silent)?,
        seed: a.test_seed,
    };
    let bus = Bus::open(&Role::Client(a.bus.endpoint.clone())).map_err(Failure::user)?;
    let keys = Keys::new(&a.bus.namespace);
    let base = a.scenario.parent().map(Path::to_path_buf);
    let r = fly(
        &sc,
        a.vehicle - 1,
        base.as_deref(),
        &bus,
        &keys,
        a.bus.clock,
        &faults,
    )
    .map_err(|e| match e {
        FlyError::Mission(m) => mission_failure(&a.scenario, *m),
        other => Failure::user(format!("vehicle {}: {other}", a.vehicle)),
    })?;
    eprintln!(
        "vehicle {}: answered {} samples ({} with a neighbour's position from an earlier sample, {} commands dropped by the test hook)",
        a.vehicle, r.answered, r.stale_samples, r.dropped
    );
    Ok(())
}
