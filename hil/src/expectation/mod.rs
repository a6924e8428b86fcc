//! Expectations: short temporal predicates a scenario asserts over a run.
//!
//! What it does: parses one rule of a small grammar into an [`Expectation`]
//! ([`parse`]), prints it back in canonical form (`Display`), and checks it
//! tick by tick over the observed records ([`checker`]).
//!
//! What it must not know: how a run is driven, recorded or reported, or what
//! any signal means. It asks [`crate::signals::SignalNames`] for values by
//! name and reads `summary.json` fields through a caller-supplied lookup.
//!
//! Invariants: [`Expectation::parse`] never panics, whatever the text, and
//! `parse(display(parse(x))) == parse(x)` for every accepted `x`; a
//! [`Checker`] keeps O(expectations) state (a `rose for` rule keeps at most
//! [`checker::MAX_PENDING_EVENTS`] pending events), never the run's history.
//!
//! # Grammar
//!
//! ```text
//! rule       := "always" cond
//!             | "eventually" cond "within" "[" time "," time "]"
//!             | cond "held for" dur [ "within" "[" time "," time "]" ]
//!             | signal "rose for" dur "after" event
//!             | "summary." field op number
//! cond       := comparison { ("and" | "or") comparison }   -- "and" binds tighter than "or"
//! comparison := signal op number
//! op         := "<" | "<=" | ">" | ">=" | "==" | "!="
//! dur        := number ("s" | "min" | "h")
//! time       := number [ "s" | "min" | "h" ]               -- seconds of virtual time if no unit
//! event      := "dock_contact" | "dock_release" | "brownout" | "boot"
//!             | "rescue" | "collision" | "perturbation"
//! signal     := a name `SignalNames` knows: a sensor channel (`battery_mv`),
//!               `action.<actuator>`, `physiology.<variable>`,
//!               `drive.<variable>`, `fuzz`, `truth.<field>`
//! number     := [ "-" | "+" ] digits [ "." digits ] [ ("e" | "E") [ "-" | "+" ] digits ]
//! ```
//!
//! Words are separated by whitespace; a unit may touch its number (`30s`).
//! There are no parentheses: `a and b or c` means `(a and b) or c`.
//!
//! # Semantics
//!
//! Times are the `sim_s` of the observed tick records.
//!
//! - A comparison whose signal has no value on a tick (unknown name, or a
//!   sensor or action channel while the firmware is unpowered) is **false**
//!   on that tick. Physiology, drives, fuzz and truth always have values.
//! - `always c`: `c` is true on every observed tick. A run with no ticks
//!   fails (nothing was checked).
//! - `eventually c within [t0, t1]`: `c` is true on at least one tick with
//!   `t0 <= sim_s <= t1`.
//! - `c held for d [within [t0, t1]]`: there are ticks at times `a <= b`
//!   with `b - a >= d`, `c` true on every tick from `a` to `b`, and (with a
//!   window) all of them inside `[t0, t1]`. The span is measured between
//!   tick times, so at 20 Hz `held for 1 s` needs 21 consecutive true ticks.
//! - `x rose for d after e`: for each occurrence of event `e`, the value of
//!   `x` on the first tick at or after `t_e + d` is strictly greater than
//!   its value on the tick the event was reported with (`t_e` is that tick's
//!   `sim_s`). A missing value at either end fails that occurrence.
//!   Occurrences whose `t_e + d` falls after the last tick are not judged
//!   (the verdict says how many); with no judged occurrence the rule passes
//!   vacuously and says so. At most [`checker::MAX_PENDING_EVENTS`]
//!   occurrences wait at once; further ones are skipped and counted.
//! - `summary.f op n`: compares field `f` of the run's `summary.json` (a
//!   dotted path for nested fields) at the end; a missing field fails.
//!
//! # Example
//!
//! ```
//! use emergent_hil::expectation::Expectation;
//! let e = Expectation::parse("truth.contact == 1 held for 0.5 min within [0, 600]").unwrap();
//! assert_eq!(e.to_string(), "truth.contact == 1 held for 30 s within [0, 600]");
//! assert_eq!(e.signals(), vec!["truth.contact"]);
//! ```

pub mod checker;
pub mod parse;

use core::fmt;

pub use checker::{Checker, Verdict};
pub use parse::ParseError;

/// A comparison operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Op {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
    /// `==`
    Eq,
    /// `!=`
    Ne,
}

impl Op {
    /// Whether `left op right` holds. Float equality is exact on purpose:
    /// the flags it is meant for (`truth.contact == 1`) are exact.
    pub fn holds(self, left: f64, right: f64) -> bool {
        match self {
            Op::Lt => left < right,
            Op::Le => left <= right,
            Op::Gt => left > right,
            Op::Ge => left >= right,
            #[allow(clippy::float_cmp)]
            Op::Eq => left == right,
            #[allow(clippy::float_cmp)]
            Op::Ne => left != right,
        }
    }

    /// The operator's text.
    pub const fn as_str(self) -> &'static str {
        match self {
            Op::Lt => "<",
            Op::Le => "<=",
            Op::Gt => ">",
            Op::Ge => ">=",
            Op::Eq => "==",
            Op::Ne => "!=",
        }
    }
}

/// `signal op number`.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Signal name, as [`crate::signals::SignalNames`] knows it.
    pub signal: String,
    /// Operator.
    pub op: Op,
    /// Right-hand side.
    pub value: f64,
}

/// A condition in its grammar's own shape: an `or` of `and`s of
/// comparisons, which is exactly what "`and` binds tighter" produces.
#[derive(Clone, Debug, PartialEq)]
pub struct Condition {
    /// Alternatives; each is a non-empty conjunction. Never empty.
    pub any: Vec<Vec<Comparison>>,
}

impl Condition {
    /// Every comparison, in text order.
    pub fn comparisons(&self) -> impl Iterator<Item = &Comparison> {
        self.any.iter().flatten()
    }
}

/// A closed window of virtual time, seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    /// Start, seconds (inclusive).
    pub from_s: f64,
    /// End, seconds (inclusive), `>= from_s`.
    pub to_s: f64,
}

impl Window {
    /// Whether `t_s` lies inside.
    pub fn contains(&self, t_s: f64) -> bool {
        self.from_s <= t_s && t_s <= self.to_s
    }
}

/// Events a `rose for` rule can follow; each is one
/// [`crate::signals::EventKind`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventName {
    /// Electrical contact with the dock began.
    DockContact,
    /// Electrical contact with the dock ended.
    DockRelease,
    /// The cell browned out.
    Brownout,
    /// The firmware booted.
    Boot,
    /// A caretaker helped.
    Rescue,
    /// The bumper closed.
    Collision,
    /// A scenario perturbation took effect.
    Perturbation,
}

impl EventName {
    /// All event names, in grammar order.
    pub const ALL: [EventName; 7] = [
        EventName::DockContact,
        EventName::DockRelease,
        EventName::Brownout,
        EventName::Boot,
        EventName::Rescue,
        EventName::Collision,
        EventName::Perturbation,
    ];

    /// The event's word in the grammar.
    pub const fn as_str(self) -> &'static str {
        match self {
            EventName::DockContact => "dock_contact",
            EventName::DockRelease => "dock_release",
            EventName::Brownout => "brownout",
            EventName::Boot => "boot",
            EventName::Rescue => "rescue",
            EventName::Collision => "collision",
            EventName::Perturbation => "perturbation",
        }
    }

    /// The event named `word`, if any.
    pub fn from_word(word: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|e| e.as_str() == word)
    }

    /// Whether `kind` is an occurrence of this event.
    pub fn matches(self, kind: &crate::signals::EventKind) -> bool {
        use crate::signals::EventKind as K;
        matches!(
            (self, kind),
            (EventName::DockContact, K::DockContact)
                | (EventName::DockRelease, K::DockRelease)
                | (EventName::Brownout, K::Brownout)
                | (EventName::Boot, K::Boot { .. })
                | (EventName::Rescue, K::Rescue { .. })
                | (EventName::Collision, K::Collision)
                | (EventName::Perturbation, K::Perturbation { .. })
        )
    }
}

/// The forms of the grammar.
#[derive(Clone, Debug, PartialEq)]
pub enum Rule {
    /// `always c`.
    Always(Condition),
    /// `eventually c within [t0, t1]`.
    Eventually {
        /// The condition.
        condition: Condition,
        /// Where it must become true.
        within: Window,
    },
    /// `c held for d [within [t0, t1]]`.
    HeldFor {
        /// The condition.
        condition: Condition,
        /// Least continuous span, seconds (`>= 0`).
        duration_s: f64,
        /// Where the span must lie, if restricted.
        within: Option<Window>,
    },
    /// `x rose for d after e`.
    RoseFor {
        /// The signal.
        signal: String,
        /// Delay after each event, seconds (`> 0`).
        duration_s: f64,
        /// The event.
        after: EventName,
    },
    /// `summary.f op n`.
    Summary {
        /// Field path inside `summary.json`, without the `summary.` prefix.
        field: String,
        /// Operator.
        op: Op,
        /// Right-hand side.
        value: f64,
    },
}

/// A parsed rule. `Display` gives the canonical text back.
#[derive(Clone, Debug, PartialEq)]
pub struct Expectation {
    rule: Rule,
}

impl Expectation {
    /// Parses one rule (see the module doc for the grammar).
    ///
    /// # Errors
    ///
    /// A [`ParseError`] with the byte position of the first token that does
    /// not fit.
    pub fn parse(text: &str) -> Result<Expectation, ParseError> {
        parse::parse_rule(text).map(|rule| Expectation { rule })
    }

    /// The rule's form and parts.
    pub fn rule(&self) -> &Rule {
        &self.rule
    }

    /// Signals the rule reads, in text order, each once.
    pub fn signals(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        match &self.rule {
            Rule::Always(c)
            | Rule::Eventually { condition: c, .. }
            | Rule::HeldFor { condition: c, .. } => {
                for cmp in c.comparisons() {
                    if !out.contains(&cmp.signal.as_str()) {
                        out.push(cmp.signal.as_str());
                    }
                }
            }
            Rule::RoseFor { signal, .. } => out.push(signal.as_str()),
            Rule::Summary { .. } => {}
        }
        out
    }

    /// `summary.json` fields the rule reads (without the `summary.` prefix).
    pub fn summary_fields(&self) -> Vec<&str> {
        match &self.rule {
            Rule::Summary { field, .. } => vec![field.as_str()],
            _ => Vec::new(),
        }
    }
}

/// A number as the grammar writes it: Rust's shortest round-trip form,
/// which never uses an exponent, so it always parses back to the same `f64`.
pub(crate) fn number_text(v: f64) -> String {
    format!("{v}")
}

/// A duration in the largest unit that keeps it whole, else seconds.
fn duration_text(seconds: f64) -> String {
    let whole = |unit_s: f64| {
        let n = seconds / unit_s;
        n >= 1.0 && n.fract() == 0.0 && n * unit_s == seconds
    };
    if whole(3600.0) {
        format!("{} h", number_text(seconds / 3600.0))
    } else if whole(60.0) {
        format!("{} min", number_text(seconds / 60.0))
    } else {
        format!("{} s", number_text(seconds))
    }
}

impl fmt::Display for Comparison {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} {} {}",
            self.signal,
            self.op.as_str(),
            number_text(self.value)
        )
    }
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, all) in self.any.iter().enumerate() {
            if i > 0 {
                f.write_str(" or ")?;
            }
            for (j, c) in all.iter().enumerate() {
                if j > 0 {
                    f.write_str(" and ")?;
                }
                write!(f, "{c}")?;
            }
        }
        Ok(())
    }
}

impl fmt::Display for Window {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "[{}, {}]",
            number_text(self.from_s),
            number_text(self.to_s)
        )
    }
}

impl fmt::Display for Expectation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.rule {
            Rule::Always(c) => write!(f, "always {c}"),
            Rule::Eventually { condition, within } => {
                write!(f, "eventually {condition} within {within}")
            }
            Rule::HeldFor {
                condition,
                duration_s,
                within,
            } => {
                write!(f, "{condition} held for {}", duration_text(*duration_s))?;
                if let Some(w) = within {
                    write!(f, " within {w}")?;
                }
                Ok(())
            }
            Rule::RoseFor {
                signal,
                duration_s,
                after,
            } => write!(
                f,
                "{signal} rose for {} after {}",
                duration_text(*duration_s),
                after.as_str()
            ),
            Rule::Summary { field, op, value } => {
                write!(f, "summary.{field} {} {}", op.as_str(), number_text(*value))
            }
        }
    }
}
