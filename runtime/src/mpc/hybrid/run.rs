//! A closed-loop run of a [`RunSpec`] (the configuration file of `hysc mpc`) on its MLD: the
//! controller and the initial values built from the file, then the receding-horizon loop.

use super::closed_loop::{run_closed_loop, ClosedLoopResult};
use super::error::HybridError;
use super::spec::{RunSpec, SpecError};
use super::HybridMpc;
use compiler::mld::Mld;

/// Why a run could not be prepared: the file does not fit the model, or the controller refused
/// it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// The configuration does not fit the model (`x0`).
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The hybrid MPC refused the model or the configuration.
    #[error(transparent)]
    Hybrid(#[from] HybridError),
}

/// A run ready to start: the controller, the initial state and the previous input.
#[derive(Debug)]
pub struct PreparedRun {
    spec: RunSpec,
    mpc: HybridMpc,
    x0: Vec<f64>,
    u0: Vec<f64>,
}

impl RunSpec {
    /// The controller of this file on `mld` and the run's initial values.
    pub fn prepare(&self, mld: &Mld) -> Result<PreparedRun, RunError> {
        let x0 = self.x0.resolve(mld)?;
        let u0 = self.u0.clone().unwrap_or_else(|| vec![0.0; mld.nu]);
        let mpc = HybridMpc::new(mld, self.controller().to_config())?;
        Ok(PreparedRun {
            spec: self.clone(),
            mpc,
            x0,
            u0,
        })
    }
}

impl PreparedRun {
    /// The controller.
    pub fn mpc(&self) -> &HybridMpc {
        &self.mpc
    }

    /// One line on the problem: model, horizon and the MIQP's size.
    pub fn header(&self) -> String {
        let p = self.mpc.miqp();
        format!(
            "{}: horizon {}, MIQP {} variables ({} binary), {} rows",
            self.mpc.mld().name,
            self.spec.horizon,
            p.n(),
            p.binaries().len(),
            p.m()
        )
    }

    /// The closed loop over the file's steps, with its reference schedule and hold input.
    pub fn run(&mut self) -> Result<ClosedLoopResult, HybridError> {
        let spec = &self.spec;
        let (n, out_from) = (spec.horizon, self.mpc.first_output_step());
        let refs = |k: usize| spec.reference.at(k, n, out_from);
        run_closed_loop(
            &mut self.mpc,
            &self.x0,
            &self.u0,
            spec.steps,
            &refs,
            spec.hold.as_deref(),
        )
    }
}
