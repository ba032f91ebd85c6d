//! One module per subcommand.

/// `print!` to standard output, as `Result<(), Failure>`: a closed pipe (`hysc solve F | head`)
/// ends the command quietly instead of panicking (see [`write_stdout`]).
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cmd::write_stdout(format_args!($($arg)*))
    };
}

/// `println!` to standard output, as `Result<(), Failure>` (see [`out!`]).
macro_rules! outln {
    () => {
        $crate::cmd::write_stdout(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::cmd::write_stdout(format_args!("{}\n", format_args!($($arg)*)))
    };
}

pub mod check;
pub mod compare;
pub mod compile;
#[cfg(feature = "bus")]
pub mod fly;
pub mod fmt;
#[cfg(feature = "bus")]
pub mod formation;
pub mod identify;
pub mod mission;
pub mod mpc;
pub mod parse;
pub mod pwa;
pub mod simulate;
pub mod solve;
pub mod step;
pub mod sweep;
#[cfg(feature = "bus")]
pub mod world;

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

/// Why a command failed: its message is printed already (a closed pipe has none).
pub struct Failure {
    /// Process exit code (1 user error, 2 bad arguments).
    pub code: u8,
}

impl Failure {
    /// A user error (exit 1) whose message is printed now to stderr.
    pub fn user(msg: impl std::fmt::Display) -> Self {
        eprintln!("error: {msg}");
        Failure { code: 1 }
    }
    /// A library error about `file` (exit 1), printed now as `error: FILE: MESSAGE`.
    pub fn in_file(file: impl std::fmt::Display, e: impl std::fmt::Display) -> Self {
        Failure::user(format!("{file}: {e}"))
    }
    /// A user error (exit 1) whose diagnostics were already printed.
    pub fn reported() -> Self {
        Failure { code: 1 }
    }
    /// A user error (exit 1) rendered by [`dsl::diagnostic::render`] (it ends in a newline),
    /// printed now to stderr as it is.
    pub fn rendered(text: impl std::fmt::Display) -> Self {
        eprint!("{text}");
        Failure { code: 1 }
    }
    /// Standard output was closed by its reader (`| head`): nothing more to say, exit 141 as a
    /// process stopped by `SIGPIPE` would.
    pub fn closed_pipe() -> Self {
        Failure { code: 141 }
    }
    /// The process exit code.
    pub fn exit_code(&self) -> ExitCode {
        ExitCode::from(self.code)
    }
}

/// Write to standard output (every command's output goes through here): a closed pipe is
/// [`Failure::closed_pipe`], any other write error a user error.
pub fn write_stdout(args: std::fmt::Arguments) -> Result<(), Failure> {
    std::io::stdout()
        .lock()
        .write_fmt(args)
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::BrokenPipe => Failure::closed_pipe(),
            _ => Failure::user(format!("cannot write to standard output: {e}")),
        })
}

/// Write `contents` to `path` whole or not at all: write a temporary file beside it, then rename.
#[allow(dead_code)]
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), Failure> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    std::fs::write(&tmp, contents)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            Failure::user(format!("cannot write {}: {e}", path.display()))
        })
}

/// Read a file as bytes, with a located message on failure.
#[allow(dead_code)]
pub fn read_file(path: &Path) -> Result<Vec<u8>, Failure> {
    std::fs::read(path).map_err(|e| Failure::user(format!("cannot read {}: {e}", path.display())))
}
