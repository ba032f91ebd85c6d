//! The spanned abstract syntax tree of a `.hys` file: our own serde types, every node with a byte
//! [`Span`] into the source. pest's types never appear here.
//!
//! This module is the contract between the parser (dsl) and the compiler: change it only by
//! adding (new variants or fields documented here), never by renaming. It owns the language's
//! vocabulary: keywords ([`SectionKind::keyword`]), operator symbols ([`BinaryOp::symbol`]),
//! the text of an expression ([`display`]) and walks over expressions ([`walk`]).

use serde::{Deserialize, Serialize};

pub mod display;
mod summary;
pub mod walk;

pub use display::{ExprStyle, Styled};

/// A half-open byte range `start..end` into the source text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct Span {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

impl Span {
    /// A span from `start` to `end`.
    pub fn new(start: usize, end: usize) -> Self {
        Span { start, end }
    }
    /// The smallest span covering both.
    pub fn join(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }
}

/// A name as written, with its span.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ident {
    /// The identifier text (`[A-Za-z][A-Za-z0-9_]*`, case-sensitive).
    pub name: String,
    /// Where it stands.
    pub span: Span,
}

/// A whole `.hys` file: one system plus the comments found anywhere in it (kept for `fmt`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ast {
    /// The `SYSTEM name { ... }` block.
    pub system: System,
    /// Every comment in source order.
    pub comments: Vec<Comment>,
}

/// A comment, `/* ... */` or `// ...`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comment {
    /// The full comment text including its delimiters.
    pub text: String,
    /// Block (`/* */`) or line (`//`).
    pub kind: CommentKind,
    /// Where it stands.
    pub span: Span,
}

/// The two comment forms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CommentKind {
    /// `/* ... */` (HYSDEL).
    Block,
    /// `// ...` to the end of the line (ours).
    Line,
}

/// `SYSTEM name { INTERFACE { ... } IMPLEMENTATION { ... } }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct System {
    /// The system's name.
    pub name: Ident,
    /// INTERFACE subsections in source order (they may repeat and come in any order).
    pub interface: Vec<InterfaceSection>,
    /// IMPLEMENTATION sections in source order.
    pub implementation: Vec<ImplSection>,
    /// The whole block.
    pub span: Span,
}

/// Which INTERFACE subsection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum InterfaceKind {
    /// `STATE { ... }`
    State,
    /// `INPUT { ... }`
    Input,
    /// `OUTPUT { ... }`
    Output,
    /// `PARAMETER { ... }`
    Parameter,
}

/// One INTERFACE subsection such as `STATE { REAL x [-1, 1]; }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InterfaceSection {
    /// STATE, INPUT, OUTPUT or PARAMETER.
    pub kind: InterfaceKind,
    /// Its declarations.
    pub decls: Vec<Decl>,
    /// The whole subsection.
    pub span: Span,
}

/// The two scalar types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ScalarType {
    /// `REAL`
    Real,
    /// `BOOL`
    Bool,
}

/// `REAL a [0, 1], b(3) [..];` or `BOOL d, e;` or `REAL p = 2*q;`: one type, several names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decl {
    /// The declared type.
    pub ty: ScalarType,
    /// The names declared, each with its own dimensions, bounds or value.
    pub vars: Vec<DeclVar>,
    /// The whole declaration including the `;`.
    pub span: Span,
}

/// One declared name: `x`, `x(3)`, `A(2,2)`, with optional bounds `[lo, hi; ...]` (variables)
/// or value `= expr` (parameters).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DeclVar {
    /// The name.
    pub name: Ident,
    /// Dimensions in parentheses after the name (empty for a scalar; HYSDEL 3).
    pub dims: Vec<Expr>,
    /// Bounds `[lo, hi]`, or one row per element `[lo1, hi1; lo2, hi2]`.
    pub bounds: Option<Bounds>,
    /// A parameter's value (`= expr`); `None` for variables and symbolic parameters.
    pub value: Option<Expr>,
    /// From the name to the end of its bounds or value.
    pub span: Span,
}

/// Declared bounds `[lo, hi]` or `[lo1, hi1; lo2, hi2; ...]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    /// One `(lo, hi)` pair per row.
    pub rows: Vec<(Expr, Expr)>,
    /// The brackets and what is between them.
    pub span: Span,
}

/// The deprecated HYSDEL 2 list `[min, max, eps]` (the `eps` entry is optional).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LegacyBounds {
    /// Lower bound of the expression.
    pub min: Expr,
    /// Upper bound of the expression.
    pub max: Expr,
    /// Tolerance (AD's epsilon), if given.
    pub eps: Option<Expr>,
    /// The brackets and what is between them.
    pub span: Span,
}

/// Which IMPLEMENTATION section.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SectionKind {
    /// `AUX { declarations }`
    Aux,
    /// `AD { d = f <= g; }`
    Ad,
    /// `DA { z = { IF c THEN f ELSE g }; }`
    Da,
    /// `LOGIC { d = c; }`
    Logic,
    /// `LINEAR { z = f; }`
    Linear,
    /// `CONTINUOUS { x = f; }`
    Continuous,
    /// `AUTOMATA { xb = c; }`
    Automata,
    /// `MUST { f <= g; c; }`
    Must,
    /// `OUTPUT { y = f; }`
    Output,
}

/// One IMPLEMENTATION section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImplSection {
    /// Which section.
    pub kind: SectionKind,
    /// Its contents.
    pub body: SectionBody,
    /// From the keyword to the closing `}`.
    pub span: Span,
    /// A stray `;` after the closing `}` (accepted with a warning).
    pub stray_semicolon: Option<Span>,
}

/// What a section holds: declarations (AUX) or items.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum SectionBody {
    /// AUX: declarations of auxiliary variables.
    Decls(Vec<Decl>),
    /// Every other section: items and FOR loops.
    Stmts(Vec<Stmt>),
}

/// An item or a FOR loop of items.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(clippy::large_enum_variant)]
pub enum Stmt {
    /// One item ending in `;`.
    Item(Item),
    /// `FOR (i = range) { stmts }` (HYSDEL 3; nestable).
    For(ForLoop),
}

/// `FOR (i = 1:N) { ... }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForLoop {
    /// The loop variable.
    pub var: Ident,
    /// The range expression (normally an [`ExprKind::Range`]).
    pub range: Expr,
    /// The loop body.
    pub body: Vec<Stmt>,
    /// The whole loop.
    pub span: Span,
}

/// One item of a section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(clippy::large_enum_variant)]
pub enum Item {
    /// `lhs = rhs [min, max, eps];` (AD, DA, LOGIC, LINEAR, CONTINUOUS, AUTOMATA, OUTPUT).
    Assign(Assign),
    /// A MUST item: a relation (possibly chained) or a Boolean expression.
    Must(MustItem),
}

/// `lhs = rhs;` with, in AD only, an optional deprecated `[min, max, eps]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Assign {
    /// The assigned variable, possibly indexed.
    pub lhs: LValue,
    /// The right-hand side. In DA it is an [`ExprKind::IfThenElse`].
    pub rhs: Expr,
    /// AD's deprecated `[min, max, eps]` after the condition.
    pub legacy_bounds: Option<LegacyBounds>,
    /// The whole item including the `;`.
    pub span: Span,
}

/// A MUST item.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MustItem {
    /// The constraint expression.
    pub expr: Expr,
    /// The whole item including the `;`.
    pub span: Span,
}

/// An assigned variable: `x`, `x(2)`, `d(i, j)`, `x(1:3)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LValue {
    /// The variable's name.
    pub name: Ident,
    /// Indices (empty for a whole variable).
    pub indices: Vec<Expr>,
    /// The whole left-hand side.
    pub span: Span,
}

/// An expression with its span.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Expr {
    /// What it is.
    pub kind: ExprKind,
    /// Where it stands.
    pub span: Span,
}

/// The expression forms. Arithmetic, relational and logic operators share one tree; the
/// compiler decides what is allowed where. Every tree the parser returns is at most
/// `dsl::MAX_EXPR_DEPTH` (10,000) deep (a sum of that many terms is a left-deep chain), so
/// recursive walks over it are safe on a thread with a large stack (`hysc` runs on one).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ExprKind {
    /// A number, with its text exactly as written (`8.004140180802870e+02`).
    Number {
        /// The value as read by Rust's float parser.
        value: f64,
        /// The source text.
        text: String,
    },
    /// `TRUE` or `FALSE`.
    Bool(bool),
    /// A plain name: variable, parameter, loop variable, `pi`, `MLD_epsilon`.
    Name(Ident),
    /// `name(args)`: indexing of a variable or parameter, or a function call (`sqrt(x)`,
    /// `SUM(x)`); the compiler tells which from the name.
    Call {
        /// The name before the parentheses.
        name: Ident,
        /// The arguments or indices.
        args: Vec<Expr>,
    },
    /// A prefix operator.
    Unary {
        /// The operator.
        op: UnaryOp,
        /// The operand.
        expr: Box<Expr>,
    },
    /// An infix operator (all left-associative; precedence per language.md). A chained
    /// comparison `a <= x <= b` is the left-deep tree `Binary(Le, Binary(Le, a, x), b)` with no
    /// [`ExprKind::Paren`] between them (with parentheses, `(a <= x) <= b`, a Paren node stands
    /// there), so the compiler can tell a chain from a comparison of a comparison.
    Binary {
        /// The operator.
        op: BinaryOp,
        /// Left operand.
        lhs: Box<Expr>,
        /// Right operand.
        rhs: Box<Expr>,
    },
    /// `(REAL expr)` (HYSDEL's Boolean-to-0/1 cast) or `(BOOL expr)`.
    Cast {
        /// Target type.
        ty: ScalarType,
        /// The cast expression.
        expr: Box<Expr>,
    },
    /// Parentheses as written, kept so `fmt` and the precedence warning see them.
    Paren(Box<Expr>),
    /// A matrix or vector literal `[1, 0; 0.5, 1]`: rows separated by `;`, entries by `,`.
    Matrix(Vec<Vec<Expr>>),
    /// A range `start:end` or `start:step:end`.
    Range {
        /// First value.
        start: Box<Expr>,
        /// Step (default 1).
        step: Option<Box<Expr>>,
        /// Last value (inclusive).
        end: Box<Expr>,
    },
    /// DA's `{ IF c THEN f [..] ELSE g [..] }`.
    IfThenElse {
        /// The condition.
        cond: Box<Expr>,
        /// The THEN value.
        then: Box<Expr>,
        /// Deprecated `[min, max, eps]` after THEN.
        then_bounds: Option<Box<LegacyBounds>>,
        /// The ELSE value (`None`: ELSE 0).
        otherwise: Option<Box<Expr>>,
        /// Deprecated `[min, max, eps]` after ELSE.
        else_bounds: Option<Box<LegacyBounds>>,
    },
}

/// Prefix operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum UnaryOp {
    /// Arithmetic `-`.
    Neg,
    /// Arithmetic `+` (no effect).
    Plus,
    /// Logic `~` or `!`.
    Not,
}

/// Infix operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum BinaryOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*` (matrix product on HYSDEL 3 vectors)
    Mul,
    /// `/`
    Div,
    /// `^`
    Pow,
    /// `.*`
    ElemMul,
    /// `./`
    ElemDiv,
    /// `.^`
    ElemPow,
    /// `<=`
    Le,
    /// `>=`
    Ge,
    /// `<`
    Lt,
    /// `>`
    Gt,
    /// `==`
    Eq,
    /// `&` or `&&`
    And,
    /// `|` or `||`
    Or,
    /// `->`
    Implies,
    /// `<-`
    ImpliedBy,
    /// `<->`
    Iff,
}
