//! The formation as separate processes over Zenoh: the message schema ([`schema`]), the one
//! module that speaks Zenoh ([`transport`]), the world's end ([`world`]) and a vehicle's
//! ([`fly`]). The mission loop and the controllers are the runtime's, as in `hysc simulate`.

pub mod fly;
pub mod schema;
pub mod transport;
pub mod world;

/// How the world paces the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Clock {
    /// A sample advances when every vehicle has answered (equals `hysc simulate`).
    Lockstep,
    /// 14 Hz wall clock: a late vehicle keeps its last voltages; the world never waits.
    Realtime,
}

impl Clock {
    /// The name on the command line and in `summary.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            Clock::Lockstep => "lockstep",
            Clock::Realtime => "realtime",
        }
    }
}
