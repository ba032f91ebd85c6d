//! A short account of a model for people (`hysc parse` without `--format`): its interface by
//! kind and type, the items of each implementation section, the number of comments.

use super::{Ast, InterfaceKind, ScalarType, SectionBody, Stmt};
use std::fmt::Write as _;

impl Ast {
    /// `SYSTEM name`, then one line per interface kind (REAL and BOOL names), the sections with
    /// their item counts (FOR bodies counted item by item), and the comments.
    pub fn summary(&self) -> String {
        let sys = &self.system;
        let mut out = format!("SYSTEM {}\n", sys.name.name);
        for (kind, label) in [
            (InterfaceKind::State, "states"),
            (InterfaceKind::Input, "inputs"),
            (InterfaceKind::Output, "outputs"),
            (InterfaceKind::Parameter, "parameters"),
        ] {
            let (mut real, mut boolean) = (Vec::new(), Vec::new());
            for sec in sys.interface.iter().filter(|s| s.kind == kind) {
                for d in &sec.decls {
                    let names = d.vars.iter().map(|v| v.name.name.clone());
                    match d.ty {
                        ScalarType::Real => real.extend(names),
                        ScalarType::Bool => boolean.extend(names),
                    }
                }
            }
            let _ = writeln!(
                out,
                "  {label:<11} {} REAL [{}], {} BOOL [{}]",
                real.len(),
                real.join(", "),
                boolean.len(),
                boolean.join(", ")
            );
        }
        let sections: Vec<String> = sys
            .implementation
            .iter()
            .map(|sec| {
                let n = match &sec.body {
                    SectionBody::Decls(d) => d.iter().map(|d| d.vars.len()).sum(),
                    SectionBody::Stmts(s) => count_items(s),
                };
                format!("{} {n}", sec.kind.keyword())
            })
            .collect();
        let _ = writeln!(out, "  sections    {}", sections.join(", "));
        let _ = writeln!(out, "  comments    {}", self.comments.len());
        out
    }
}

/// Items of `stmts`, those in FOR bodies included.
fn count_items(stmts: &[Stmt]) -> usize {
    stmts
        .iter()
        .map(|s| match s {
            Stmt::Item(_) => 1,
            Stmt::For(f) => count_items(&f.body),
        })
        .sum()
}

#[cfg(test)]
mod tests {
    #[test]
    fn summary_counts_names_items_and_comments() {
        let src = "SYSTEM s {\n INTERFACE {\n  STATE { REAL x; BOOL b; }\n  INPUT { REAL u; }\n \
                   }\n IMPLEMENTATION {\n  AUX { REAL z; }\n  DA { z = { IF b THEN x ELSE u }; \
                   }\n  CONTINUOUS { x = z; } /* one */\n }\n}\n";
        let out = crate::parse(src, "s.hys");
        let ast = out.ast.expect("parses");
        assert_eq!(
            ast.summary(),
            "SYSTEM s\n  states      1 REAL [x], 1 BOOL [b]\n  inputs      1 REAL [u], 0 BOOL \
             []\n  outputs     0 REAL [], 0 BOOL []\n  parameters  0 REAL [], 0 BOOL []\n  \
             sections    AUX 1, DA 1, CONTINUOUS 1\n  comments    1\n"
        );
    }
}
