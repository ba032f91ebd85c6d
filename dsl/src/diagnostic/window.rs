//! Long source lines in messages: a line longer than [`LONG_LINE`] characters is shown as a
//! window of about [`WINDOW`] characters around the spans on it, cut ends marked `…`; line and
//! column numbers stay those of the file.

use codespan_reporting::files::{Error, Files, SimpleFile};
use std::ops::Range;

/// Lines longer than this (in characters) are windowed.
pub const LONG_LINE: usize = 160;
/// About how many characters of a long line are shown around its spans.
pub const WINDOW: usize = 100;
const MARK: &str = "…";

/// A kept piece of the source: `orig` in the file, starting at `at` in the windowed text.
#[derive(Debug, Clone, Copy)]
struct Piece {
    orig: (usize, usize),
    at: usize,
}

/// The source with its long lines cut to windows around the given ranges.
pub struct Windowed<'s> {
    name: &'s str,
    orig: SimpleFile<&'s str, &'s str>,
    text: SimpleFile<&'s str, String>,
    pieces: Vec<Piece>,
}

impl<'s> Windowed<'s> {
    /// `None` when no line holding one of `ranges` is long (render the source as it is).
    pub fn new(name: &'s str, source: &'s str, ranges: &[Range<usize>]) -> Option<Self> {
        let mut cuts: Vec<(usize, usize)> = Vec::new(); // kept (start, end) of long lines
        let line_of = |p: usize| {
            let start = source[..p].rfind('\n').map_or(0, |i| i + 1);
            let end = source[p..].find('\n').map_or(source.len(), |i| p + i);
            (start, end)
        };
        let mut lines: Vec<(usize, usize)> = ranges
            .iter()
            .flat_map(|r| [line_of(r.start), line_of(r.end)])
            .collect();
        lines.sort_unstable();
        lines.dedup();
        for (ls, le) in lines {
            if source[ls..le].chars().count() <= LONG_LINE {
                continue;
            }
            let inside = |p: usize| (ls..=le).contains(&p).then_some(p);
            let pts: Vec<usize> = ranges
                .iter()
                .flat_map(|r| [inside(r.start), inside(r.end)])
                .flatten()
                .collect();
            let (lo, hi) = (pts.iter().min().copied()?, pts.iter().max().copied()?);
            let context = WINDOW.saturating_sub(source[lo..hi].chars().count()) / 2;
            let ws = match context {
                0 => lo,
                n => source[ls..lo]
                    .char_indices()
                    .rev()
                    .nth(n - 1)
                    .map_or(ls, |(i, _)| ls + i),
            };
            let we = source[hi..le]
                .char_indices()
                .nth(context)
                .map_or(le, |(i, _)| hi + i);
            cuts.push((ws, we));
        }
        if cuts.is_empty() {
            return None;
        }
        let mut text = String::new();
        let mut pieces = Vec::new();
        let mut pos = 0;
        for (ws, we) in cuts {
            let (ls, le) = line_of(ws);
            pieces.push(Piece {
                orig: (pos, ls),
                at: text.len(),
            });
            text.push_str(&source[pos..ls]);
            if ws > ls {
                text.push_str(MARK);
            }
            pieces.push(Piece {
                orig: (ws, we),
                at: text.len(),
            });
            text.push_str(&source[ws..we]);
            if we < le {
                text.push_str(MARK);
            }
            pos = le;
        }
        pieces.push(Piece {
            orig: (pos, source.len()),
            at: text.len(),
        });
        text.push_str(&source[pos..]);
        Some(Windowed {
            name,
            orig: SimpleFile::new(name, source),
            text: SimpleFile::new(name, text),
            pieces,
        })
    }

    /// A range of the file in the windowed text.
    pub fn map(&self, r: Range<usize>) -> Range<usize> {
        let to = |p: usize| {
            self.pieces
                .iter()
                .find(|k| (k.orig.0..=k.orig.1).contains(&p))
                .map_or(self.text.source().len(), |k| k.at + (p - k.orig.0))
        };
        let (a, b) = (to(r.start), to(r.end));
        a..b.max(a)
    }

    /// A byte of the windowed text back in the file.
    fn back(&self, q: usize) -> usize {
        self.pieces
            .iter()
            .find(|k| (k.at..=k.at + (k.orig.1 - k.orig.0)).contains(&q))
            .map_or(q, |k| k.orig.0 + (q - k.at))
    }
}

impl<'a, 's: 'a> Files<'a> for Windowed<'s> {
    type FileId = ();
    type Name = &'s str;
    type Source = &'a str;

    fn name(&'a self, (): ()) -> Result<&'s str, Error> {
        Ok(self.name)
    }
    fn source(&'a self, (): ()) -> Result<&'a str, Error> {
        Ok(self.text.source().as_str())
    }
    fn line_index(&'a self, (): (), byte_index: usize) -> Result<usize, Error> {
        self.text.line_index((), byte_index)
    }
    fn line_range(&'a self, (): (), line_index: usize) -> Result<Range<usize>, Error> {
        self.text.line_range((), line_index)
    }
    /// The column in the file, not in the window.
    fn column_number(&'a self, (): (), line_index: usize, byte: usize) -> Result<usize, Error> {
        self.orig.column_number((), line_index, self.back(byte))
    }
}
