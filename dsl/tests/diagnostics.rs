//! Snapshot tests of the rendered messages for malformed (and warned-about) inputs.
//! Create or update snapshots with `INSTA_UPDATE=always cargo test -p dsl --test diagnostics`;
//! under `CI=true` a missing snapshot fails.

/// A small valid model; cases replace one marked line.
const BASE: &str = "SYSTEM demo {
  INTERFACE {
    STATE { REAL x [-10, 10]; BOOL mode; }
    INPUT { REAL u [-1, 1]; }
    OUTPUT { REAL y; }
    PARAMETER { REAL a = 0.5; }
  }
  IMPLEMENTATION {
    AUX { REAL z; BOOL d; }
    AD { d = x - 1 <= 0; }
    DA { z = { IF d THEN a*x + u ELSE -x }; }
    CONTINUOUS { x = 0.9*x + z; }
    AUTOMATA { mode = mode | d; }
    MUST { x + u <= 5; }
    OUTPUT { y = x; }
  }
}
";

/// `BASE` with the line containing `find` replaced by `with`.
fn edit(find: &str, with: &str) -> String {
    assert!(BASE.contains(find), "{find}");
    BASE.replacen(find, with, 1)
}

fn render_bytes(bytes: &[u8]) -> String {
    let out = dsl::parse_bytes(bytes, "demo.hys");
    let text = String::from_utf8_lossy(bytes);
    let mut s = dsl::diagnostic::render(&out.diagnostics, "demo.hys", &text, false);
    s.push_str(&format!(
        "ast: {}\n",
        if out.ast.is_some() { "yes" } else { "no" }
    ));
    s
}

fn render(src: &str) -> String {
    render_bytes(src.as_bytes())
}

macro_rules! case {
    ($name:ident, $src:expr, errors: $errs:expr) => {
        #[test]
        fn $name() {
            let src: String = $src;
            let out = dsl::parse(&src, "demo.hys");
            let n = out.diagnostics.iter().filter(|d| d.is_error()).count();
            assert_eq!(
                n,
                $errs,
                "error count for {}:\n{}",
                stringify!($name),
                render(&src)
            );
            assert_eq!(out.ast.is_some(), n == 0);
            insta::assert_snapshot!(stringify!($name), render(&src));
        }
    };
}

#[test]
fn base_is_valid() {
    let out = dsl::parse(BASE, "demo.hys");
    assert!(out.diagnostics.is_empty(), "{}", render(BASE));
    assert!(out.ast.is_some());
}

case!(missing_semicolon_in_declaration,
      edit("REAL x [-10, 10]; BOOL mode;", "REAL x [-10, 10] BOOL mode;"), errors: 1);
case!(missing_semicolon_before_brace,
      edit("CONTINUOUS { x = 0.9*x + z; }", "CONTINUOUS {\n      x = 0.9*x + z\n    }"), errors: 1);
case!(missing_semicolon_between_items,
      edit("AD { d = x - 1 <= 0; }", "AD {\n      d = x - 1 <= 0\n      d2 = x >= 3;\n    }"), errors: 1);
case!(missing_semicolon_in_must,
      edit("MUST { x + u <= 5; }", "MUST { x + u <= 5 x >= -9; }"), errors: 1);
case!(missing_closing_brace_of_section,
      edit("STATE { REAL x [-10, 10]; BOOL mode; }", "STATE { REAL x [-10, 10]; BOOL mode;"), errors: 1);
case!(extra_closing_brace,
      edit("STATE { REAL x [-10, 10]; BOOL mode; }", "STATE { REAL x [-10, 10]; BOOL mode; } }"), errors: 1);
case!(missing_closing_brace_at_end, BASE.trim_end().trim_end_matches('}').to_string(), errors: 1);
case!(unbalanced_parenthesis, edit("x = 0.9*x + z;", "x = 0.9*(x + z;"), errors: 1);
case!(bounds_on_bool, edit("BOOL mode;", "BOOL mode [0, 1];"), errors: 1);
case!(unknown_section, edit("AUTOMATA {", "TRANSITIONS {"), errors: 1);
case!(misspelled_section, edit("CONTINUOUS {", "CONTINOUS {"), errors: 1);
case!(misspelled_interface_section, edit("INPUT {", "INPTU {"), errors: 1);
case!(misspelled_type_keyword, edit("REAL a = 0.5;", "REEL a = 0.5;"), errors: 1);
case!(lower_case_keyword, edit("REAL a = 0.5;", "real a = 0.5;"), errors: 1);
case!(equality_in_ad, edit("d = x - 1 <= 0;", "d = x - 1 == 0;"), errors: 1);
case!(equality_in_continuous, edit("x = 0.9*x + z;", "x = 0.9*x + (z == 1);"), errors: 1);
case!(double_equals_as_assignment, edit("x = 0.9*x + z;", "x == 0.9*x + z;"), errors: 1);
case!(strict_inequality_in_must, edit("x + u <= 5;", "x + u < 5;"), errors: 1);
case!(unterminated_comment, edit("MUST { x + u <= 5; }", "MUST { x + u <= 5; } /* the end"), errors: 1);
case!(empty_file, String::new(), errors: 1);
case!(only_comments, "// nothing here\n/* at all */\n".to_string(), errors: 1);
case!(trailing_text_after_system, format!("{BASE}SYSTEM other {{ }}\n"), errors: 1);
case!(bound_list_without_comma, edit("REAL u [-1, 1];", "REAL u [-1 1];"), errors: 1);
case!(missing_operand, edit("x = 0.9*x + z;", "x = 0.9*x + ;"), errors: 1);
case!(missing_then, edit("IF d THEN a*x", "IF d a*x"), errors: 1);
case!(nested_if, edit("ELSE -x", "ELSE { IF d THEN x ELSE u }"), errors: 1);
case!(if_outside_da, edit("x = 0.9*x + z;", "x = { IF d THEN x ELSE u };"), errors: 1);
case!(value_on_a_state, edit("BOOL mode;", "BOOL mode = TRUE;"), errors: 1);
case!(bounds_on_a_parameter, edit("REAL a = 0.5;", "REAL a [0, 1];"), errors: 1);
case!(unexpected_character, edit("x = 0.9*x + z;", "x = 0.9*x # z;"), errors: 1);
case!(missing_system_header, BASE.replacen("SYSTEM demo {\n", "", 1), errors: 1);
case!(legacy_bounds_outside_ad, edit("x = 0.9*x + z;", "x = 0.9*x + z [-1, 1];"), errors: 1);
case!(number_out_of_range, edit("REAL a = 0.5;", "REAL a = 1e999;"), errors: 1);
case!(section_in_the_wrong_block, edit("PARAMETER {", "MUST { x <= 1; }\n    PARAMETER {"), errors: 1);
case!(several_broken_items_one_message_each,
      edit("AD { d = x - 1 <= 0; }", "AD { d = x - <= 0; }")
          .replace("x = 0.9*x + z;", "x = 0.9*x + z")
          .replace("BOOL mode;", "BOOL mode [0, 1];")
          .replace("y = x;", "y = (x;"),
      errors: 4);
case!(precedence_warning, edit("mode = mode | d;", "mode = mode | d -> ~mode;"), errors: 0);
case!(stray_semicolon_warning, edit("OUTPUT { y = x; }", "OUTPUT { y = x; };"), errors: 0);
case!(hysdel_exponent_warning, edit("REAL a = 0.5;", "REAL a = 5E-1;"), errors: 0);

#[test]
fn not_utf8() {
    let mut bytes = edit("REAL a = 0.5;", "REAL a = 0.5; /* caf\u{e9} */").into_bytes();
    // Latin-1 é instead of UTF-8.
    let at = bytes.windows(2).position(|w| w == [0xc3, 0xa9]).expect("é");
    bytes.splice(at..at + 2, [0xe9]);
    let out = dsl::parse_bytes(&bytes, "demo.hys");
    assert!(out.ast.is_none());
    assert_eq!(out.diagnostics.len(), 1);
    insta::assert_snapshot!("not_utf8", render_bytes(&bytes));
}

/// An unclosed `{ IF ... }`: the expected tokens are in words, without the byte-order mark the
/// grammar accepts as white space.
#[test]
fn unclosed_if_lists_no_byte_order_mark() {
    let src = edit(
        "DA { z = { IF d THEN a*x + u ELSE -x }; }",
        "DA { z = { IF d THEN a*x + u ELSE -x ; }",
    );
    let text = render(&src);
    assert!(text.contains("expected `}`"), "{text}");
    assert!(!text.contains('\u{feff}'), "{text}");
}

/// A 20,000-character line is shown as a window around the span, its cut ends marked `…`; the
/// header keeps the line and column in the file.
#[test]
fn long_line_is_windowed() {
    let terms = vec!["x"; 5000].join(" + ");
    let src = edit(
        "CONTINUOUS { x = 0.9*x + z; }",
        &format!("CONTINUOUS {{ x = {terms} + ) + {terms}; }}"),
    );
    let at = src.find(')').unwrap();
    let line_start = src[..at].rfind('\n').unwrap() + 1;
    let text = render(&src);
    let header = format!("demo.hys:12:{}", at - line_start + 1);
    assert!(text.contains(&header), "{header}\n{text}");
    let longest = text.lines().map(|l| l.chars().count()).max().unwrap();
    assert!(longest < 140, "a line of {longest} characters:\n{text}");
    assert!(text.contains("… x + x"), "{text}");
    assert!(text.contains("+ x …"), "{text}");
}
