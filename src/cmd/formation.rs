//! `hysc formation SCENARIO.toml --bus zenoh [--clock lockstep|realtime] [--duration S]
//! [--out DIR]`: start the world and one `hysc fly` per vehicle on a free loopback port, wait
//! for them; the world prints the summary.

use super::mission::load_scenario;
use super::world::BusArg;
use super::Failure;
use crate::bus::schema::{Control, Keys};
use crate::bus::transport::{free_port, Bus, Role};
use crate::bus::Clock;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Arguments of `hysc formation`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML; see models/formation.toml).
    scenario: PathBuf,
    /// The bus.
    #[arg(long, value_enum)]
    bus: BusArg,
    /// Lockstep (equals `hysc simulate`) or real time (14 Hz wall clock).
    #[arg(long, value_enum, default_value = "lockstep")]
    clock: Clock,
    /// Simulated time (s); overrides the scenario's `mission.duration`.
    #[arg(long)]
    duration: Option<f64>,
    /// Output directory (created if missing).
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Test hook: kill vehicle I's process AT seconds after the start and restart it DOWN
    /// seconds later (wall clock).
    #[arg(long, hide = true, value_name = "I:AT:DOWN")]
    test_kill: Option<String>,
    /// Test hook: extra arguments for vehicle I's process, as I:ARG (repeatable), e.g.
    /// `2:--test-drop=0.2`.
    #[arg(long, hide = true, value_name = "I:ARG")]
    test_fly_arg: Vec<String>,
}

struct Kill {
    vehicle: usize,
    at: Duration,
    down: Duration,
}

fn parse_kill(s: &str, nv: usize) -> Result<Kill, Failure> {
    let bad = || {
        Failure::user(format!(
            "--test-kill {s}: expected I:AT:DOWN (vehicle, seconds)"
        ))
    };
    let p: Vec<&str> = s.split(':').collect();
    let [i, at, down] = p[..] else {
        return Err(bad());
    };
    let vehicle: usize = i.parse().map_err(|_| bad())?;
    let secs = |x: &str| {
        x.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v >= 0.0)
            .map(Duration::from_secs_f64)
            .ok_or_else(bad)
    };
    if vehicle == 0 || vehicle > nv {
        return Err(bad());
    }
    Ok(Kill {
        vehicle,
        at: secs(at)?,
        down: secs(down)?,
    })
}

/// Run `hysc formation`.
pub fn run(a: Args) -> Result<(), Failure> {
    super::mission::check_duration(a.duration)?;
    let (sc, _) = load_scenario(&a.scenario)?;
    let nv = sc.starts().len();
    let kill = a
        .test_kill
        .as_deref()
        .map(|k| parse_kill(k, nv))
        .transpose()?;
    let exe = std::env::current_exe()
        .map_err(|e| Failure::user(format!("cannot find this program: {e}")))?;
    let port = free_port().map_err(Failure::user)?;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let ns = format!("hysc-{}", std::process::id());
    let clock = a.clock.as_str();
    let common = |c: &mut Command| {
        c.arg(&a.scenario)
            .args(["--bus", "zenoh", "--endpoint", &endpoint, "--clock", clock])
            .args(["--namespace", &ns]);
    };
    let mut w = Command::new(&exe);
    w.arg("world");
    common(&mut w);
    if let Some(d) = a.duration {
        w.args(["--duration", &d.to_string()]);
    }
    w.arg("--out").arg(&a.out);
    let mut world = w
        .spawn()
        .map_err(|e| Failure::user(format!("cannot start the world: {e}")))?;
    let spawn_fly = |i: usize| -> Result<Child, Failure> {
        let mut c = Command::new(&exe);
        c.args(["fly", "--vehicle", &i.to_string()]);
        common(&mut c);
        for x in &a.test_fly_arg {
            if let Some((v, arg)) = x.split_once(':') {
                if v == i.to_string() {
                    c.arg(arg);
                }
            }
        }
        c.stdout(Stdio::null())
            .spawn()
            .map_err(|e| Failure::user(format!("cannot start vehicle {i}: {e}")))
    };
    let mut flies = Vec::with_capacity(nv);
    for i in 1..=nv {
        match spawn_fly(i) {
            Ok(c) => flies.push(c),
            Err(e) => {
                stop(&mut world, &mut flies);
                return Err(e);
            }
        }
    }
    if let Some(k) = kill {
        if let Err(e) = kill_and_restart(&k, &endpoint, &ns, &mut flies, &spawn_fly) {
            stop(&mut world, &mut flies);
            return Err(e);
        }
    }
    // a vehicle process that fails on its own (a bad model, the bus) ends the run
    let status = loop {
        match world.try_wait() {
            Ok(Some(s)) => break s,
            Ok(None) => {}
            Err(e) => return Err(Failure::user(format!("the world: {e}"))),
        }
        let failed = flies
            .iter_mut()
            .position(|f| matches!(f.try_wait(), Ok(Some(s)) if !s.success()));
        if let Some(i) = failed {
            stop(&mut world, &mut flies);
            return Err(Failure::user(format!(
                "vehicle {} failed (see above)",
                i + 1
            )));
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    // the vehicles end on the world's `end`; one that does not within 10 s is stopped
    let t0 = Instant::now();
    for f in &mut flies {
        while matches!(f.try_wait(), Ok(None)) && t0.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(50));
        }
        if matches!(f.try_wait(), Ok(None)) {
            let _ = f.kill();
            let _ = f.wait();
        }
    }
    if status.success() {
        Ok(())
    } else {
        Err(Failure::user("the world failed (see above)"))
    }
}

/// Stop every child we started (after a failure to start the rest).
fn stop(world: &mut Child, flies: &mut [Child]) {
    for c in flies.iter_mut().chain(std::iter::once(world)) {
        let _ = c.kill();
        let _ = c.wait();
    }
}

/// Wait for the world's start, then kill one vehicle's process and start it again.
fn kill_and_restart(
    k: &Kill,
    endpoint: &str,
    ns: &str,
    flies: &mut [Child],
    spawn: &dyn Fn(usize) -> Result<Child, Failure>,
) -> Result<(), Failure> {
    let bus = Bus::open(&Role::Client(endpoint.into())).map_err(Failure::user)?;
    let control = bus
        .subscriber(Keys::new(ns).control())
        .map_err(Failure::user)?;
    let t0 = Instant::now();
    loop {
        if t0.elapsed() > Duration::from_secs(300) {
            return Err(Failure::user("the world did not start within 300 s"));
        }
        if let Ok(Some(c)) = control.recv::<Control>(Duration::from_millis(200)) {
            if c.event == "start" {
                break;
            }
        }
    }
    std::thread::sleep(k.at);
    let f = &mut flies[k.vehicle - 1];
    let _ = f.kill();
    let _ = f.wait();
    eprintln!("formation: killed vehicle {}", k.vehicle);
    std::thread::sleep(k.down);
    *f = spawn(k.vehicle)?;
    eprintln!("formation: restarted vehicle {}", k.vehicle);
    Ok(())
}
