//! The LP reader's fuzz check: any text reads to a valid problem or to a located error
//! (line and byte span inside the file), never a panic; a problem read back from its written
//! form has as many variables and binaries; small problems solve by branch-and-bound under a node limit to
//! a status, with an incumbent whose binaries are exactly 0 or 1.
//!
//! Shared by `fuzz/fuzz_targets/lp.rs` and the corpus replay in `tests/fuzz_replay.rs`.

use runtime::miqp::lp_format::{read_lp, write_lp};
use runtime::miqp::{solve, MiqpSettings};

/// Problems at most this large are solved (a node limit bounds the rest of the work).
const SOLVE_MAX_VARS: usize = 12;
/// Most rows of a problem that is solved.
const SOLVE_MAX_ROWS: usize = 24;

/// Check the LP reader (and the solver on small problems) on `data`; panics (the fuzzer's
/// finding) when an invariant fails.
pub fn run(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let p = match read_lp(text) {
        Err(e) => {
            let lines = text.lines().count().max(1);
            assert!(
                e.line >= 1 && e.line <= lines + 1,
                "line {} of {lines}",
                e.line
            );
            assert!(
                e.span.start <= e.span.end && e.span.end <= text.len(),
                "span {:?} outside the text ({} bytes): {}",
                e.span,
                text.len(),
                e.message
            );
            let _ = e.render("fuzz.lp", text, false);
            return;
        }
        Ok(p) => p,
    };
    let m = &p.miqp;
    if let Err(e) = m.validate() {
        panic!("read_lp gave an invalid problem: {e}");
    }
    let written = write_lp(m);
    let back = match read_lp(&written) {
        Ok(b) => b,
        Err(e) => panic!("the written file does not read back: {e}\n{written}"),
    };
    assert_eq!(back.miqp.n(), m.n(), "variables changed:\n{written}");
    // The written file may list the variables in another order and sanitizes names (`a"b` is
    // a name to CPLEX and to the reader, `a_b` when written): compare counts.
    assert_eq!(
        back.miqp.binaries().len(),
        m.binaries().len(),
        "binaries changed:\n{written}"
    );
    if m.n() > SOLVE_MAX_VARS || m.m() > SOLVE_MAX_ROWS {
        return;
    }
    let settings = MiqpSettings {
        node_limit: 64,
        time_limit_s: 2.0,
        ..MiqpSettings::default()
    };
    let Ok(res) = solve(m, &settings) else {
        return;
    };
    if let Some(x) = &res.x {
        assert_eq!(x.len(), m.n());
        for j in m.binaries() {
            assert!(x[j] == 0.0 || x[j] == 1.0, "binary {j} = {}", x[j]);
        }
        assert!(
            res.objective.is_finite(),
            "incumbent with objective {}",
            res.objective
        );
    }
}
