//! `hysc identify SCENARIO.toml [--json] [--write]`: fit the hybrid abstraction's alpha, beta per
//! axis on the closed loop of linear MPC and nonlinear plant.

use super::{read_file, write_atomic, Failure};
use runtime::identify::identify;
use runtime::mission::scenario::write_identified;
use runtime::mission::Scenario;
use std::path::{Path, PathBuf};

/// Arguments of `hysc identify`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML; see models/formation.toml).
    scenario: PathBuf,
    /// Print exactly `{"x": {"alpha", "beta", "rmse"}, "y": {...}, "z": {...}}`.
    #[arg(long)]
    json: bool,
    /// Store the fitted values in the scenario file's `[identified]` table (the rest of the file
    /// is kept as it is; the file is replaced whole or not at all).
    #[arg(long)]
    write: bool,
}

/// Read and validate a scenario file; errors name the file and, for syntax, the line.
pub fn load_scenario(path: &Path) -> Result<(Scenario, String), Failure> {
    let bytes = read_file(path)?;
    let text = String::from_utf8(bytes)
        .map_err(|_| Failure::user(format!("{}: not UTF-8 text", path.display())))?;
    let sc = Scenario::from_toml(&text)
        .map_err(|e| Failure::user(format!("{}:{}", path.display(), e.located(&text))))?;
    Ok((sc, text))
}

/// Run `hysc identify`.
pub fn run(a: Args) -> Result<(), Failure> {
    let (sc, text) = load_scenario(&a.scenario)?;
    let (r, _trace) = identify(&sc).map_err(|e| Failure::in_file(a.scenario.display(), e))?;
    let f = &r.fit;
    if a.json {
        let v = serde_json::json!({
            "x": {"alpha": f.x.alpha, "beta": f.x.beta, "rmse": f.x.rmse},
            "y": {"alpha": f.y.alpha, "beta": f.y.beta, "rmse": f.y.rmse},
            "z": {"alpha": f.z.alpha, "beta": f.z.beta, "rmse": f.z.rmse},
        });
        println!("{v}");
    } else {
        println!(
            "identify: {} setpoint steps held {} s each ({} samples of {:.4} s), seed {}, \
             amplitude {} m",
            r.steps,
            sc.hybrid.thyb,
            r.samples,
            sc.lower.ts,
            sc.identify.seed,
            sc.identify.amplitude
        );
        println!("model a(k+1) = alpha a(k) + beta a_d(k), least squares per axis");
        println!(
            "axis   alpha    beta   alpha+beta  rmse [m]   | scenario alpha/beta  rmse [m]   | step rms [m]"
        );
        for (i, (n, fit)) in [("x", f.x), ("y", f.y), ("z", f.z)].iter().enumerate() {
            let [pa, pb] = r.settings_alpha_beta[i];
            println!(
                "{n:<4} {:>7.4} {:>7.4} {:>11.4} {:>9.4}   | {pa:>8.3} / {pb:<8.3} {:>9.4}   | {:>8.3}",
                fit.alpha,
                fit.beta,
                fit.alpha + fit.beta,
                fit.rmse,
                r.settings_rmse[i],
                r.step_rms[i]
            );
        }
        println!(
            "closed loop: {} QP fallbacks, max |pitch|,|roll| {:.4} rad, voltages in [{:.3}, {:.3}] V",
            r.fallbacks, r.max_tilt, r.voltage_range[0], r.voltage_range[1]
        );
    }
    if a.write {
        let out =
            write_identified(&text, f).map_err(|e| Failure::in_file(a.scenario.display(), e))?;
        write_atomic(&a.scenario, out.as_bytes())?;
        eprintln!(
            "wrote the fit to [identified] in {} (use it with hybrid.abstraction = \"identified\")",
            a.scenario.display()
        );
    }
    Ok(())
}
