//! The parsed TOML document with its spans: turns key paths into file
//! positions and positions into key paths, for error messages.
//!
//! What it must not know: what any key means. It only walks tables and
//! arrays.
//!
//! Invariants: lookups never panic; a path that does not exist falls back
//! to its nearest existing ancestor, and then to no position at all.

use core::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::error::{InvalidValue, Location, ScenarioError};

/// One step of a key path: a table key or an array index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Seg<'a> {
    /// A table key.
    Key(&'a str),
    /// An array element.
    Index(usize),
}

/// `run.tick_hz`, `perturbations[2].id`.
pub(crate) fn path_text(path: &[Seg<'_>]) -> String {
    let mut out = String::new();
    for s in path {
        match s {
            Seg::Key(k) => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(k);
            }
            Seg::Index(i) => out.push_str(&format!("[{i}]")),
        }
    }
    out
}

/// A scenario's text, its origin and its span tree.
pub(crate) struct Document<'i> {
    pub origin: &'i str,
    pub text: &'i str,
    pub root: Spanned<DeTable<'i>>,
}

impl<'i> Document<'i> {
    /// Parses `text`; a syntax error names its line and the key around it.
    pub fn parse(text: &'i str, origin: &'i str) -> Result<Self, ScenarioError> {
        match DeTable::parse(text) {
            Ok(root) => Ok(Document { origin, text, root }),
            Err(e) => {
                let at = Location {
                    origin: origin.to_owned(),
                    line_col: e.span().map(|s| line_col(text, s.start)),
                };
                Err(ScenarioError::from(InvalidValue {
                    at,
                    key: "(syntax)".into(),
                    message: first_line(e.message()),
                    hint: Some("the file must be valid TOML (https://toml.io)".into()),
                    source: Some(Box::new(e)),
                }))
            }
        }
    }

    /// The value at `path`, if present.
    pub fn get(&self, path: &[Seg<'_>]) -> Option<&Spanned<DeValue<'i>>> {
        let (first, rest) = path.split_first()?;
        let Seg::Key(k) = first else { return None };
        let mut v = table_get(self.root.get_ref(), k)?;
        for s in rest {
            v = match (s, v.get_ref()) {
                (Seg::Key(k), DeValue::Table(t)) => table_get(t, k)?,
                (Seg::Index(i), DeValue::Array(a)) => a.get(*i)?,
                _ => return None,
            };
        }
        Some(v)
    }

    /// Whether the file states `path` itself (not just a default).
    pub fn has(&self, path: &[Seg<'_>]) -> bool {
        self.get(path).is_some()
    }

    /// The span of `path`'s value, or of its nearest existing ancestor.
    pub fn span(&self, path: &[Seg<'_>]) -> Option<Range<usize>> {
        (1..=path.len())
            .rev()
            .find_map(|n| self.get(&path[..n]).map(Spanned::span))
            .filter(|s| s.start <= self.text.len())
    }

    /// Where `path` is.
    pub fn locate(&self, path: &[Seg<'_>]) -> Location {
        self.at_offset(self.span(path).map(|s| s.start))
    }

    /// The location of a byte offset.
    pub fn at_offset(&self, offset: Option<usize>) -> Location {
        Location {
            origin: self.origin.to_owned(),
            line_col: offset.map(|o| line_col(self.text, o)),
        }
    }

    /// An error about the value at `path`.
    pub fn error(&self, path: &[Seg<'_>], message: impl Into<String>) -> ScenarioError {
        ScenarioError::from(InvalidValue {
            at: self.locate(path),
            key: path_text(path),
            message: message.into(),
            hint: None,
            source: None,
        })
    }

    /// A deserialisation error of the value at `base`: its own span when it
    /// has one (a deeper key), else `base`'s.
    pub fn serde_error(&self, base: &[Seg<'_>], e: toml::de::Error) -> ScenarioError {
        let offset = e
            .span()
            .map(|s| s.start)
            .filter(|o| *o <= self.text.len())
            .or_else(|| self.span(base).map(|s| s.start));
        let key = offset
            .and_then(|o| self.key_at(o))
            .filter(|k| k.len() > path_text(base).len())
            .unwrap_or_else(|| path_text(base));
        let key = if key.is_empty() {
            "(top level)".into()
        } else {
            key
        };
        ScenarioError::from(InvalidValue {
            at: self.at_offset(offset),
            key,
            message: first_line(e.message()),
            hint: None,
            source: Some(Box::new(e)),
        })
    }

    /// The deepest key path whose key or value covers byte `offset`.
    pub fn key_at(&self, offset: usize) -> Option<String> {
        let mut best: Option<(usize, String)> = None;
        walk(self.root.get_ref(), &mut Vec::new(), offset, &mut best);
        best.map(|(_, p)| p)
    }
}

fn table_get<'a, 'i>(t: &'a DeTable<'i>, key: &str) -> Option<&'a Spanned<DeValue<'i>>> {
    t.iter().find(|(k, _)| k.get_ref() == key).map(|(_, v)| v)
}

#[derive(Clone)]
enum Owned {
    Key(String),
    Index(usize),
}

fn walk(t: &DeTable<'_>, path: &mut Vec<Owned>, offset: usize, best: &mut Option<(usize, String)>) {
    for (k, v) in t.iter() {
        path.push(Owned::Key(k.get_ref().to_string()));
        visit(k.span(), v, path, offset, best);
        path.pop();
    }
}

fn visit(
    key_span: Range<usize>,
    v: &Spanned<DeValue<'_>>,
    path: &mut Vec<Owned>,
    offset: usize,
    best: &mut Option<(usize, String)>,
) {
    let covers = |s: &Range<usize>| s.start <= offset && offset < s.end.max(s.start + 1);
    if (covers(&key_span) || covers(&v.span()))
        && best.as_ref().is_none_or(|(d, _)| path.len() >= *d)
    {
        let segs: Vec<Seg<'_>> = path
            .iter()
            .map(|s| match s {
                Owned::Key(k) => Seg::Key(k.as_str()),
                Owned::Index(i) => Seg::Index(*i),
            })
            .collect();
        *best = Some((path.len(), path_text(&segs)));
    }
    match v.get_ref() {
        DeValue::Table(t) => walk(t, path, offset, best),
        DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                path.push(Owned::Index(i));
                visit(item.span(), item, path, offset, best);
                path.pop();
            }
        }
        _ => {}
    }
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = text.get(..end).unwrap_or_default();
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = before.get(start..).map_or(0, |s| s.chars().count()) + 1;
    (line, col)
}

/// The first line of a parser message (TOML errors can span several).
fn first_line(message: &str) -> String {
    message
        .lines()
        .next()
        .unwrap_or("invalid TOML")
        .trim()
        .to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_count_from_one_in_characters() {
        let text = "a = 1\nbé = 2\n";
        assert_eq!(line_col(text, 0), (1, 1));
        assert_eq!(line_col(text, 6), (2, 1));
        // `=` after `bé ` is the 4th character of line 2, at byte 10.
        assert_eq!(line_col(text, 10), (2, 4));
        assert_eq!(line_col(text, 999), (3, 1));
    }

    #[test]
    fn a_path_resolves_to_its_line_or_its_nearest_ancestor() {
        let text = "[run]\nseed = 1\ntick_hz = 40\n[[perturbations]]\nat_s = 3\n";
        let doc = Document::parse(text, "x.toml").expect("valid");
        let at = doc.locate(&[Seg::Key("run"), Seg::Key("tick_hz")]);
        assert_eq!(at.to_string(), "x.toml:3:11");
        let at = doc.locate(&[Seg::Key("perturbations"), Seg::Index(0), Seg::Key("at_s")]);
        assert_eq!(at.line_col.map(|l| l.0), Some(5));
        let missing = doc.locate(&[Seg::Key("run"), Seg::Key("duration_s")]);
        assert!(missing.line_col.is_some(), "falls back to [run]");
        assert_eq!(doc.locate(&[Seg::Key("nowhere")]).to_string(), "x.toml");
    }

    #[test]
    fn an_offset_maps_back_to_the_deepest_key() {
        let text = "[world.arena]\nsize_x_m = 3.0\n";
        let doc = Document::parse(text, "x.toml").expect("valid");
        let offset = text.find("3.0").expect("there");
        assert_eq!(doc.key_at(offset).as_deref(), Some("world.arena.size_x_m"));
    }

    #[test]
    fn a_syntax_error_names_its_line() {
        let err = Document::parse("[run]\nseed = = 1\n", "bad.toml").err();
        let text = err.map(|e| e.to_string()).unwrap_or_default();
        assert!(text.starts_with("bad.toml:2:"), "{text}");
    }
}
