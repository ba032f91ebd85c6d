//! `hysc solve FILE.lp [--json] [--time-limit S]`: our branch-and-bound on a CPLEX-LP MIQP.

use super::parse::stderr_color;
use super::{read_file, Failure};
use runtime::miqp::lp_format::read_lp;
use runtime::miqp::{MiqpSettings, MiqpSolver, MiqpStatus};
use std::path::PathBuf;

/// Arguments of `hysc solve`.
#[derive(clap::Args)]
pub struct Args {
    /// The CPLEX LP file (convex quadratic objective, linear rows, binary variables).
    file: PathBuf,
    /// Print exactly `{"status", "objective", "gap", "nodes", "qp_solves", "solve_time_s"}`.
    #[arg(long)]
    json: bool,
    /// Wall-clock limit of the branch-and-bound in seconds.
    #[arg(long, value_name = "S")]
    time_limit: Option<f64>,
    /// No root cuts (`MiqpSettings::cuts`), to compare with the default.
    #[arg(long)]
    no_cuts: bool,
}

/// A JSON number, or `null` for NaN and infinities.
fn jnum(v: f64) -> serde_json::Value {
    serde_json::Number::from_f64(v)
        .map(serde_json::Value::Number)
        .unwrap_or(serde_json::Value::Null)
}

/// Run `hysc solve`.
pub fn run(a: Args) -> Result<(), Failure> {
    let mut settings = MiqpSettings::default();
    if let Some(t) = a.time_limit {
        if !(t.is_finite() && t >= 0.0) {
            eprintln!("error: --time-limit must be a nonnegative number of seconds, got {t}");
            return Err(Failure { code: 2 });
        }
        settings.time_limit_s = t;
    }
    if a.no_cuts {
        settings.cuts.rounds = 0;
    }
    let bytes = read_file(&a.file)?;
    let text = String::from_utf8(bytes)
        .map_err(|_| Failure::user(format!("{}: not UTF-8 text", a.file.display())))?;
    let name = a.file.display().to_string();
    let lp =
        read_lp(&text).map_err(|e| Failure::rendered(e.render(&name, &text, stderr_color())))?;
    let r = MiqpSolver::new(settings)
        .solve(&lp.miqp, None)
        .map_err(|e| Failure::in_file(a.file.display(), e))?;
    let objective = lp.file_objective(r.objective);
    let bound = lp.file_objective(r.best_bound);
    if a.json {
        // keys in the order of the contract (serde_json maps would sort them)
        outln!(
            "{{\"status\":{},\"objective\":{},\"gap\":{},\"nodes\":{},\"qp_solves\":{},\"solve_time_s\":{}}}",
            serde_json::Value::from(r.status.as_str()),
            jnum(objective),
            jnum(r.gap),
            r.nodes,
            r.qp_solves,
            jnum(r.solve_time_s)
        )?;
    } else {
        let p = &lp.miqp;
        outln!(
            "{}: {} variables ({} binary), {} rows",
            a.file.display(),
            p.n(),
            p.binaries().len(),
            p.m()
        )?;
        outln!("status:     {}", r.status.as_str())?;
        if r.x.is_some() {
            outln!("objective:  {objective:.10e}")?;
        }
        if !matches!(r.status, MiqpStatus::Infeasible) {
            outln!("best bound: {bound:.10e}")?;
            outln!("gap:        {:.3e}", r.gap)?;
        }
        outln!("nodes:      {}", r.nodes)?;
        outln!("qp solves:  {}", r.qp_solves)?;
        outln!("qp iters:   {}", r.qp_iterations)?;
        if let Some(ps) = &r.presolve {
            outln!(
                "presolve:   {} binaries and {} continuous fixed, {} aggregated, {} rows removed",
                ps.fixed_binaries,
                ps.fixed_continuous,
                ps.aggregated,
                ps.removed_rows
            )?;
        }
        if let Some(cs) = &r.cuts {
            outln!(
                "cuts:       {} kept of {} in {} rounds, root bound {:.6e} -> {:.6e}",
                cs.kept,
                cs.separated,
                cs.rounds,
                lp.file_objective(cs.root_bound_before),
                lp.file_objective(cs.root_bound_after)
            )?;
        }
        outln!("propagated: {} fixings", r.propagated_fixings)?;
        outln!("time:       {:.6} s", r.solve_time_s)?;
    }
    Ok(())
}
