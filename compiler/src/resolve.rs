//! Symbols: every name declared in INTERFACE and AUX, with its kind and type, in declaration
//! order. Duplicate declarations are reported here; everything else (values, dimensions,
//! bounds) is evaluated by [`crate::expand`].

use crate::ir::VarKind;
use dsl::ast::{
    Ast, DeclVar, ImplSection, InterfaceKind, ScalarType, SectionBody, SectionKind, Span,
};
use dsl::diagnostic::Diagnostic;
use std::collections::HashMap;

/// What a declared name stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SymbolKind {
    /// A state, input, output or auxiliary variable.
    Var(VarKind),
    /// A parameter (with a value, or symbolic).
    Param,
}

/// One declared name.
#[derive(Debug, Clone)]
pub struct Symbol<'a> {
    /// The name.
    pub name: String,
    /// REAL or BOOL.
    pub ty: ScalarType,
    /// Variable or parameter.
    pub kind: SymbolKind,
    /// The declaration (`None` for the predefined `pi` and `MLD_epsilon`).
    pub decl: Option<&'a DeclVar>,
    /// Where the name is declared.
    pub span: Span,
}

/// The symbol table: symbols in declaration order and a name index.
#[derive(Debug, Clone, Default)]
pub struct Symbols<'a> {
    /// Every symbol, in declaration order (predefined ones first).
    pub list: Vec<Symbol<'a>>,
    /// Name to index in `list`.
    pub by_name: HashMap<String, usize>,
}

impl<'a> Symbols<'a> {
    /// The symbol called `name`, if declared.
    pub fn get(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }
}

/// Names predefined by the language (they may be redefined in PARAMETER).
pub const PREDEFINED: [(&str, f64); 2] = [("pi", std::f64::consts::PI), ("MLD_epsilon", 1e-6)];

fn kind_word(kind: SymbolKind) -> &'static str {
    match kind {
        SymbolKind::Var(VarKind::State) => "a state",
        SymbolKind::Var(VarKind::Input) => "an input",
        SymbolKind::Var(VarKind::Output) => "an output",
        SymbolKind::Var(VarKind::Aux) => "an auxiliary variable",
        SymbolKind::Param => "a parameter",
    }
}

/// Collect every declared name of `ast`; duplicate names are errors in `diags`.
pub fn resolve<'a>(ast: &'a Ast, diags: &mut Vec<Diagnostic>) -> Symbols<'a> {
    let mut syms = Symbols::default();
    for (name, _) in PREDEFINED {
        syms.by_name.insert(name.to_string(), syms.list.len());
        syms.list.push(Symbol {
            name: name.to_string(),
            ty: ScalarType::Real,
            kind: SymbolKind::Param,
            decl: None,
            span: Span::default(),
        });
    }
    let mut add = |syms: &mut Symbols<'a>, ty: ScalarType, kind: SymbolKind, v: &'a DeclVar| {
        let name = v.name.name.clone();
        if let Some(&i) = syms.by_name.get(&name) {
            let old = &mut syms.list[i];
            if old.decl.is_none() && kind == SymbolKind::Param {
                // Redefinition of a predefined constant (`REAL MLD_epsilon = 1e-8;`).
                old.decl = Some(v);
                old.ty = ty;
                old.span = v.name.span;
                return;
            }
            let d = if old.decl.is_none() {
                Diagnostic::error(
                    format!("`{name}` is predefined and can only be redefined as a REAL parameter"),
                    v.name.span,
                )
                .with_label("declared here as ".to_string() + kind_word(kind))
            } else {
                Diagnostic::error(format!("`{name}` is declared twice"), v.name.span)
                    .with_label(format!("declared again here as {}", kind_word(kind)))
                    .with_secondary(
                        old.span,
                        format!("first declared here as {}", kind_word(old.kind)),
                    )
            };
            diags.push(d);
            return;
        }
        syms.by_name.insert(name.clone(), syms.list.len());
        syms.list.push(Symbol {
            name,
            ty,
            kind,
            decl: Some(v),
            span: v.name.span,
        });
    };
    for sec in &ast.system.interface {
        let kind = match sec.kind {
            InterfaceKind::State => SymbolKind::Var(VarKind::State),
            InterfaceKind::Input => SymbolKind::Var(VarKind::Input),
            InterfaceKind::Output => SymbolKind::Var(VarKind::Output),
            InterfaceKind::Parameter => SymbolKind::Param,
        };
        for d in &sec.decls {
            for v in &d.vars {
                add(&mut syms, d.ty, kind, v);
            }
        }
    }
    for sec in aux_sections(ast) {
        if let SectionBody::Decls(decls) = &sec.body {
            for d in decls {
                for v in &d.vars {
                    add(&mut syms, d.ty, SymbolKind::Var(VarKind::Aux), v);
                }
            }
        }
    }
    syms
}

/// The AUX sections of the implementation, in source order.
pub fn aux_sections(ast: &Ast) -> impl Iterator<Item = &ImplSection> {
    ast.system
        .implementation
        .iter()
        .filter(|s| s.kind == SectionKind::Aux)
}

/// The declared name closest to `name` (distance at most 2), if any
/// ([`dsl::suggest::name`]).
pub fn suggest<'s>(syms: &'s Symbols<'_>, name: &str) -> Option<&'s str> {
    dsl::suggest::name(name, syms.list.iter().map(|s| s.name.as_str()))
}
