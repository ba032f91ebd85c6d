//! The CPLEX LP file format: write any `Miqp`, read LP files back.
//!
//! Written files use only what CPLEX, Gurobi, SCIP and HiGHS all read: `Minimize` with the
//! quadratic part as `[ ... ] / 2` and the constant as `c Constant` with the bound
//! `Constant = 1` (Gurobi's own form: Gurobi drops a bare constant; the reader folds such a
//! variable back into the constant), `Subject To` with one-sided rows (a
//! two-sided row becomes `NAME_lo` and `NAME_hi`), `Bounds`, `Binaries` (a binary with bounds
//! other than [0, 1] is written as a bounded `Generals` entry), `End`. Names are sanitized to
//! letters, digits, `_` and `.` (not starting with a digit, `.`, or an exponent-like `e`), and
//! made unique. Numbers are written in the shortest form that reads back to the same `f64`.
//!
//! The reader accepts the syntax CPLEX, Gurobi, SCIP and HiGHS write: `\` comments;
//! `Minimize`/`Maximize` (`min`, `max`, `minimise`, `minimum`, ...) with an optional objective
//! name; `Subject To` (`st`, `s.t.`, `such that`); `Bounds`; `Binaries`/`Binary`/`Bin`;
//! `Generals`/`General`/`Gen`/`Integers` (accepted only when the bounds make the variable binary);
//! `End`. Expressions may span lines; the objective may hold `[ ... ] / 2` (`x ^2`, `x ^ 2`,
//! `x * y`; without `/ 2` the bracket is the plain quadratic) and a constant; rows use `<=`,
//! `=<`, `<`, `>=`, `=>`, `>`, `=`; bounds like `-2 <= x <= 2`, `x >= 0`, `x free`, `x = 3`,
//! with `-inf`, `+inf`, `infinity`. Names may hold brackets as Gurobi writes them (`x[0]`,
//! `p[0,1]`): a `[` opens a quadratic part only where a name cannot continue, and a `]` belongs
//! to a name only when it closes a `[` of that name. Variables without bounds are in `[0, +inf)`.
//! Bounds and right-hand sides of magnitude 1e20 or more are infinite, as CPLEX, Gurobi, SCIP and
//! HiGHS read them. Sections of other kinds (`semi`, `sos`, `pwl`, ...) are refused with their location when
//! they have entries; empty ones, as HiGHS writes, are skipped. A malformed
//! file gives an `LpError` with the line number, the byte span of the offending token and what
//! was expected; [`LpError::render`] shows it like a `.hys` diagnostic. Numbers that overflow to
//! infinity are accepted only where CPLEX reads infinity (right-hand sides and bounds, in the
//! direction that leaves the row or variable satisfiable); an infinite coefficient or constant is
//! a located error.
use super::Miqp;
use dsl::ast::Span;
use dsl::diagnostic::Diagnostic;
use std::fmt;

mod lex;
mod read;
mod write;

pub use read::read_lp;
pub use write::write_lp;

/// A located LP-file syntax error.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LpError {
    /// 1-based line number.
    pub line: usize,
    /// Byte span in the file's text: the offending token, or the end of the last line when the
    /// file ended too early.
    pub span: Span,
    /// What was wrong or expected.
    pub message: String,
}

impl LpError {
    /// The error as a diagnostic at [`LpError::span`].
    pub fn diagnostic(&self) -> Diagnostic {
        Diagnostic::error(self.message.clone(), self.span)
    }

    /// The error rendered by [`dsl::diagnostic::render`] against the file's text `source`
    /// (named `file` in the location line), as `hysc` prints `.hys` diagnostics.
    pub fn render(&self, file: &str, source: &str, color: bool) -> String {
        dsl::diagnostic::render(&[self.diagnostic()], file, source, color)
    }
}

impl fmt::Display for LpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

impl std::error::Error for LpError {}

/// A problem read from an LP file.
#[derive(Debug, Clone)]
pub struct LpProblem {
    /// The problem as a minimization (a `Maximize` objective is negated).
    pub miqp: Miqp,
    /// The file's objective sense was `Maximize`.
    pub maximize: bool,
    /// The objective's name (`obj` when absent).
    pub objective_name: String,
}

impl LpProblem {
    /// The objective in the file's own sense, from the value of the minimization.
    pub fn file_objective(&self, min_value: f64) -> f64 {
        if self.maximize {
            -min_value
        } else {
            min_value
        }
    }
}
