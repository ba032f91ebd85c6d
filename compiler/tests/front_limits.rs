//! Size limits of the expansion: a huge declaration, a huge range and a runaway pair of loops
//! each give one located error in bounded time and memory, and the limits are options.

use compiler::expand::Limits;
use compiler::{compile_source, Options};

fn errors(src: &str, limits: Limits) -> Vec<String> {
    let opts = Options {
        limits,
        ..Default::default()
    };
    match compile_source(src, "t.hys", &opts) {
        Ok(_) => Vec::new(),
        Err(e) => e
            .diagnostics
            .iter()
            .filter(|d| d.is_error())
            .map(|d| dsl::diagnostic::render(std::slice::from_ref(d), "t.hys", src, false))
            .collect(),
    }
}

const HUGE_STATE: &str = "SYSTEM t {
  INTERFACE {
    STATE { REAL x(1000000000) [-1, 1]; }
    INPUT { REAL u [-1, 1]; }
  }
  IMPLEMENTATION { CONTINUOUS { x(1) = u; } }
}
";

const LOOPS: &str = "SYSTEM t {
  INTERFACE {
    STATE { REAL x [-1, 1]; }
    INPUT { REAL u [-1, 1]; }
    PARAMETER { REAL n = 100; }
  }
  IMPLEMENTATION {
    MUST { FOR (i = 1:n) { FOR (j = 1:n) { x + u <= i + j; } } }
    CONTINUOUS { x = u; }
  }
}
";

#[test]
fn a_huge_declaration_is_a_located_error() {
    let e = errors(HUGE_STATE, Limits::default());
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(e[0].contains("past the limit of 1000000"), "{}", e[0]);
    assert!(e[0].contains("t.hys:3:"), "{}", e[0]);
}

#[test]
fn ranges_and_items_are_bounded_by_the_options() {
    // the same model compiles within the default limits
    assert!(errors(LOOPS, Limits::default()).is_empty());
    let small_range = Limits {
        max_elements: 50,
        ..Limits::default()
    };
    let e = errors(LOOPS, small_range);
    assert!(
        !e.is_empty() && e.iter().all(|m| m.contains("more than 50 values")),
        "{e:?}"
    );
    let few_items = Limits {
        max_items: 500,
        ..Limits::default()
    };
    let e = errors(LOOPS, few_items);
    assert_eq!(e.len(), 1, "reported once: {e:?}");
    assert!(
        e[0].contains("past the limit of 500 scalar variables and items"),
        "{}",
        e[0]
    );
    assert!(e[0].contains("t.hys:8:"), "{}", e[0]);
}

/// A flood of never-defined entries is named after the first few, then counted.
#[test]
fn a_long_list_of_undefined_entries_is_cut() {
    let src = "SYSTEM t {
  INTERFACE {
    STATE { REAL x [-1, 1]; }
    INPUT { REAL u [-1, 1]; }
  }
  IMPLEMENTATION {
    AUX { REAL z(4, 5); }
    DA { z(1, 1) = { IF x >= 0 THEN u ELSE 0 }; }
    CONTINUOUS { x = u; }
  }
}
";
    let c = compile_source(src, "t.hys", &Options::default()).expect("compiles");
    let w: Vec<&str> = c.warnings.iter().map(|d| d.message.as_str()).collect();
    let msg = w
        .iter()
        .find(|m| m.contains("never defined"))
        .unwrap_or_else(|| panic!("{w:?}"));
    assert!(
        msg.contains("`z(1,2)`") && msg.contains(" and 11 more"),
        "{msg}"
    );
    assert_eq!(msg.matches('`').count(), 2 * 8, "{msg}");
}
