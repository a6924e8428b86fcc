//! The expectation grammar's lexer and recursive-descent parser.
//!
//! What it does: turns one rule's text into a [`Rule`], or a [`ParseError`]
//! at the byte position of the first token that does not fit.
//!
//! What it must not know: which signals exist (the scenario checks names
//! against the body) or what `summary.json` holds.
//!
//! Invariants: never panics on any input (positions are byte offsets at
//! char boundaries, slicing goes through `get`); every number it accepts is
//! finite; every window has `from_s <= to_s`; durations are `>= 0`
//! (`> 0` for `rose for`).

use core::fmt;

use super::{Comparison, Condition, EventName, Op, Rule, Window};

/// Why a rule did not parse, and where.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    /// Byte offset into the rule's text of the token at fault (the text's
    /// length when the rule ended too early).
    pub position: usize,
    /// What was expected or what is wrong.
    pub message: String,
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "at byte {}: {}", self.position, self.message)
    }
}

impl std::error::Error for ParseError {}

/// Words the grammar reserves; none of them can be a signal.
const KEYWORDS: [&str; 9] = [
    "always",
    "eventually",
    "within",
    "held",
    "for",
    "rose",
    "after",
    "and",
    "or",
];

#[derive(Clone, Debug, PartialEq)]
enum Token {
    Word(String),
    Number(f64),
    Op(Op),
    Open,
    Close,
    Comma,
}

impl Token {
    fn describe(&self) -> String {
        match self {
            Token::Word(w) => format!("`{w}`"),
            Token::Number(n) => format!("the number {}", super::number_text(*n)),
            Token::Op(o) => format!("`{}`", o.as_str()),
            Token::Open => "`[`".into(),
            Token::Close => "`]`".into(),
            Token::Comma => "`,`".into(),
        }
    }
}

fn err(position: usize, message: impl Into<String>) -> ParseError {
    ParseError {
        position,
        message: message.into(),
    }
}

fn lex(text: &str) -> Result<Vec<(usize, Token)>, ParseError> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let digit_at = |j: usize| bytes.get(j).is_some_and(u8::is_ascii_digit);
    while i < bytes.len() {
        let b = bytes[i];
        let start = i;
        if b.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        if b.is_ascii_alphabetic() || b == b'_' {
            while i < bytes.len()
                && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_' || bytes[i] == b'.')
            {
                i += 1;
            }
            let word = text.get(start..i).unwrap_or_default();
            out.push((start, Token::Word(word.to_owned())));
            continue;
        }
        let signed = (b == b'-' || b == b'+') && digit_at(i + 1);
        if b.is_ascii_digit() || signed {
            if signed {
                i += 1;
            }
            while digit_at(i) {
                i += 1;
            }
            if bytes.get(i) == Some(&b'.') && digit_at(i + 1) {
                i += 1;
                while digit_at(i) {
                    i += 1;
                }
            }
            if matches!(bytes.get(i), Some(b'e' | b'E')) {
                let sign = usize::from(matches!(bytes.get(i + 1), Some(b'-' | b'+')));
                if digit_at(i + 1 + sign) {
                    i += 1 + sign;
                    while digit_at(i) {
                        i += 1;
                    }
                }
            }
            let literal = text.get(start..i).unwrap_or_default();
            let value: f64 = literal
                .parse()
                .map_err(|_| err(start, format!("`{literal}` is not a number")))?;
            if !value.is_finite() {
                return Err(err(start, format!("`{literal}` is too large")));
            }
            out.push((start, Token::Number(value)));
            continue;
        }
        let two = bytes.get(i + 1) == Some(&b'=');
        let (token, len) = match b {
            b'<' if two => (Token::Op(Op::Le), 2),
            b'<' => (Token::Op(Op::Lt), 1),
            b'>' if two => (Token::Op(Op::Ge), 2),
            b'>' => (Token::Op(Op::Gt), 1),
            b'=' if two => (Token::Op(Op::Eq), 2),
            b'!' if two => (Token::Op(Op::Ne), 2),
            b'[' => (Token::Open, 1),
            b']' => (Token::Close, 1),
            b',' => (Token::Comma, 1),
            b'=' => return Err(err(start, "`=` is not an operator; write `==`")),
            _ => {
                let shown = text
                    .get(start..)
                    .and_then(|s| s.chars().next())
                    .unwrap_or('?');
                return Err(err(start, format!("unexpected character `{shown}`")));
            }
        };
        out.push((start, token));
        i += len;
    }
    Ok(out)
}

struct Parser {
    tokens: Vec<(usize, Token)>,
    next: usize,
    end: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.next).map(|(_, t)| t)
    }

    fn peek_at(&self, ahead: usize) -> Option<&Token> {
        self.tokens.get(self.next + ahead).map(|(_, t)| t)
    }

    /// Position of the next token, or the end of the text.
    fn here(&self) -> usize {
        self.tokens.get(self.next).map_or(self.end, |(p, _)| *p)
    }

    fn found(&self) -> String {
        self.peek()
            .map_or_else(|| "the end of the rule".into(), Token::describe)
    }

    fn bump(&mut self) -> Option<Token> {
        let t = self.tokens.get(self.next).map(|(_, t)| t.clone());
        if t.is_some() {
            self.next += 1;
        }
        t
    }

    fn at_word(&self, word: &str) -> bool {
        matches!(self.peek(), Some(Token::Word(w)) if w == word)
    }

    fn expect_word(&mut self, word: &str, after: &str) -> Result<(), ParseError> {
        if self.at_word(word) {
            self.next += 1;
            Ok(())
        } else {
            Err(err(
                self.here(),
                format!("expected `{word}` {after}, found {}", self.found()),
            ))
        }
    }

    fn expect_end(&self) -> Result<(), ParseError> {
        match self.peek() {
            None => Ok(()),
            Some(t) => Err(err(
                self.here(),
                format!("unexpected {} after a complete rule", t.describe()),
            )),
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, ParseError> {
        match self.peek() {
            Some(Token::Number(n)) => {
                let n = *n;
                self.next += 1;
                Ok(n)
            }
            _ => Err(err(
                self.here(),
                format!("expected {what}, found {}", self.found()),
            )),
        }
    }

    fn op(&mut self, after: &str) -> Result<Op, ParseError> {
        match self.peek() {
            Some(Token::Op(o)) => {
                let o = *o;
                self.next += 1;
                Ok(o)
            }
            _ => Err(err(
                self.here(),
                format!(
                    "expected an operator (<, <=, >, >=, ==, !=) after {after}, found {}",
                    self.found()
                ),
            )),
        }
    }

    /// A unit word's length in seconds, if the next token is one.
    fn unit(&self) -> Option<f64> {
        match self.peek() {
            Some(Token::Word(w)) => match w.as_str() {
                "s" => Some(1.0),
                "min" => Some(60.0),
                "h" => Some(3600.0),
                _ => None,
            },
            _ => None,
        }
    }

    fn duration(&mut self) -> Result<f64, ParseError> {
        let at = self.here();
        let n = self.number("a duration (e.g. `30 s`, `5 min`, `2 h`)")?;
        let Some(unit_s) = self.unit() else {
            return Err(err(
                self.here(),
                format!(
                    "expected a duration unit (s, min, h) after the number, found {}",
                    self.found()
                ),
            ));
        };
        self.next += 1;
        let seconds = n * unit_s;
        if n < 0.0 || !seconds.is_finite() {
            return Err(err(at, "a duration must be zero or more, and finite"));
        }
        Ok(seconds)
    }

    fn time(&mut self) -> Result<f64, ParseError> {
        let at = self.here();
        let n = self.number("a time in seconds")?;
        let unit_s = self.unit().unwrap_or(1.0);
        if self.unit().is_some() {
            self.next += 1;
        }
        let seconds = n * unit_s;
        if !seconds.is_finite() {
            return Err(err(at, "a time must be finite"));
        }
        Ok(seconds)
    }

    fn window(&mut self) -> Result<Window, ParseError> {
        let at = self.here();
        if self.peek() != Some(&Token::Open) {
            return Err(err(
                at,
                format!(
                    "expected `[` to open the window `[t0, t1]`, found {}",
                    self.found()
                ),
            ));
        }
        self.next += 1;
        let from_s = self.time()?;
        if self.peek() != Some(&Token::Comma) {
            return Err(err(
                self.here(),
                format!(
                    "expected `,` between the window's times, found {}",
                    self.found()
                ),
            ));
        }
        self.next += 1;
        let to_s = self.time()?;
        if self.peek() != Some(&Token::Close) {
            return Err(err(
                self.here(),
                format!("expected `]` to close the window, found {}", self.found()),
            ));
        }
        self.next += 1;
        if from_s > to_s {
            return Err(err(
                at,
                format!(
                    "the window starts after it ends ({} s > {} s)",
                    super::number_text(from_s),
                    super::number_text(to_s)
                ),
            ));
        }
        Ok(Window { from_s, to_s })
    }

    fn signal(&mut self) -> Result<String, ParseError> {
        let at = self.here();
        match self.peek() {
            Some(Token::Word(w)) if KEYWORDS.contains(&w.as_str()) => Err(err(
                at,
                format!("expected a signal name, found the keyword `{w}`"),
            )),
            Some(Token::Word(w)) if w.starts_with("summary.") => Err(err(
                at,
                "summary fields are checked once at the end: write the whole rule as \
                 `summary.<field> <op> <number>`",
            )),
            Some(Token::Word(w)) if w.ends_with('.') || w.contains("..") => {
                Err(err(at, format!("`{w}` is not a signal name")))
            }
            Some(Token::Word(w)) => {
                let w = w.clone();
                self.next += 1;
                Ok(w)
            }
            _ => Err(err(
                at,
                format!("expected a signal name, found {}", self.found()),
            )),
        }
    }

    fn comparison(&mut self) -> Result<Comparison, ParseError> {
        let signal = self.signal()?;
        let op = self.op(&format!("`{signal}`"))?;
        let value = self.number(&format!("a number after `{signal} {}`", op.as_str()))?;
        Ok(Comparison { signal, op, value })
    }

    fn condition(&mut self) -> Result<Condition, ParseError> {
        let mut any = vec![vec![self.comparison()?]];
        loop {
            if self.at_word("and") {
                self.next += 1;
                let c = self.comparison()?;
                if let Some(last) = any.last_mut() {
                    last.push(c);
                }
            } else if self.at_word("or") {
                self.next += 1;
                any.push(vec![self.comparison()?]);
            } else {
                return Ok(Condition { any });
            }
        }
    }

    fn rule(&mut self) -> Result<Rule, ParseError> {
        if self.peek().is_none() {
            return Err(err(
                self.end,
                "empty rule; start with `always`, `eventually`, a condition or `summary.`",
            ));
        }
        if self.at_word("always") {
            self.next += 1;
            let c = self.condition()?;
            self.expect_end()?;
            return Ok(Rule::Always(c));
        }
        if self.at_word("eventually") {
            self.next += 1;
            let condition = self.condition()?;
            self.expect_word("within", "after the condition of `eventually`")?;
            let within = self.window()?;
            self.expect_end()?;
            return Ok(Rule::Eventually { condition, within });
        }
        if let Some(Token::Word(w)) = self.peek()
            && let Some(field) = w.strip_prefix("summary.")
        {
            let at = self.here();
            if field.is_empty() || field.ends_with('.') || field.contains("..") {
                return Err(err(
                    at,
                    format!("`{w}` names no field; write `summary.<field>`"),
                ));
            }
            let field = field.to_owned();
            self.next += 1;
            let op = self.op(&format!("`summary.{field}`"))?;
            let value =
                self.number(&format!("a number after `summary.{field} {}`", op.as_str()))?;
            self.expect_end()?;
            return Ok(Rule::Summary { field, op, value });
        }
        if matches!(self.peek_at(1), Some(Token::Word(w)) if w == "rose") {
            let signal = self.signal()?;
            self.next += 1;
            self.expect_word("for", "after `rose`")?;
            let at = self.here();
            let duration_s = self.duration()?;
            if duration_s <= 0.0 {
                return Err(err(at, "`rose for` needs a duration above zero"));
            }
            self.expect_word("after", "after the duration of `rose for`")?;
            let at = self.here();
            let event = match self.bump() {
                Some(Token::Word(w)) => EventName::from_word(&w),
                _ => None,
            };
            let Some(after) = event else {
                let valid: Vec<&str> = EventName::ALL.iter().map(|e| e.as_str()).collect();
                return Err(err(
                    at,
                    format!("expected an event, one of: {}", valid.join(", ")),
                ));
            };
            self.expect_end()?;
            return Ok(Rule::RoseFor {
                signal,
                duration_s,
                after,
            });
        }
        let condition = self.condition()?;
        if self.peek().is_none() {
            return Err(err(
                self.end,
                "a bare condition is not a rule: add `held for <dur>`, or start with \
                 `always` or `eventually`",
            ));
        }
        self.expect_word("held", "after the condition (`held for <dur>`)")?;
        self.expect_word("for", "after `held`")?;
        let duration_s = self.duration()?;
        let within = if self.at_word("within") {
            self.next += 1;
            Some(self.window()?)
        } else {
            None
        };
        self.expect_end()?;
        Ok(Rule::HeldFor {
            condition,
            duration_s,
            within,
        })
    }
}

/// Parses one rule.
pub(super) fn parse_rule(text: &str) -> Result<Rule, ParseError> {
    let tokens = lex(text)?;
    let mut p = Parser {
        tokens,
        next: 0,
        end: text.len(),
    };
    p.rule()
}

#[cfg(test)]
mod tests {
    use super::super::Expectation;
    use super::*;
    use proptest::prelude::*;

    fn rule(text: &str) -> Rule {
        match Expectation::parse(text) {
            Ok(e) => e.rule().clone(),
            Err(e) => panic!("`{text}` should parse: {e}"),
        }
    }

    fn error(text: &str) -> ParseError {
        match Expectation::parse(text) {
            Ok(e) => panic!("`{text}` should not parse, got {e}"),
            Err(e) => e,
        }
    }

    fn cmp(signal: &str, op: Op, value: f64) -> Comparison {
        Comparison {
            signal: signal.into(),
            op,
            value,
        }
    }

    #[test]
    fn always_takes_a_single_comparison() {
        assert_eq!(
            rule("always truth.soc >= 0.0"),
            Rule::Always(Condition {
                any: vec![vec![cmp("truth.soc", Op::Ge, 0.0)]]
            })
        );
    }

    #[test]
    fn every_operator_is_recognised() {
        for (text, op) in [
            ("<", Op::Lt),
            ("<=", Op::Le),
            (">", Op::Gt),
            (">=", Op::Ge),
            ("==", Op::Eq),
            ("!=", Op::Ne),
        ] {
            assert_eq!(
                rule(&format!("always fuzz {text} 1")),
                Rule::Always(Condition {
                    any: vec![vec![cmp("fuzz", op, 1.0)]]
                })
            );
        }
    }

    #[test]
    fn and_binds_tighter_than_or() {
        assert_eq!(
            rule("always a > 1 or b > 2 and c > 3 or d > 4"),
            Rule::Always(Condition {
                any: vec![
                    vec![cmp("a", Op::Gt, 1.0)],
                    vec![cmp("b", Op::Gt, 2.0), cmp("c", Op::Gt, 3.0)],
                    vec![cmp("d", Op::Gt, 4.0)],
                ]
            })
        );
    }

    #[test]
    fn eventually_needs_a_window_in_seconds_or_units() {
        assert_eq!(
            rule("eventually truth.x_m < -0.5 within [0, 2 min]"),
            Rule::Eventually {
                condition: Condition {
                    any: vec![vec![cmp("truth.x_m", Op::Lt, -0.5)]]
                },
                within: Window {
                    from_s: 0.0,
                    to_s: 120.0
                },
            }
        );
        let e = error("eventually truth.x_m < -0.5");
        assert_eq!(e.position, 27);
        assert!(e.message.contains("`within`"), "{e}");
    }

    #[test]
    fn held_for_accepts_every_unit_and_an_optional_window() {
        let held = |d: f64, w: Option<Window>| Rule::HeldFor {
            condition: Condition {
                any: vec![vec![cmp("truth.contact", Op::Eq, 1.0)]],
            },
            duration_s: d,
            within: w,
        };
        assert_eq!(rule("truth.contact == 1 held for 30 s"), held(30.0, None));
        assert_eq!(rule("truth.contact == 1 held for 30s"), held(30.0, None));
        assert_eq!(rule("truth.contact == 1 held for 2 min"), held(120.0, None));
        assert_eq!(
            rule("truth.contact == 1 held for 1.5 h"),
            held(5400.0, None)
        );
        assert_eq!(
            rule("truth.contact == 1 held for 10 s within [60, 120]"),
            held(
                10.0,
                Some(Window {
                    from_s: 60.0,
                    to_s: 120.0
                })
            )
        );
    }

    #[test]
    fn rose_for_names_a_signal_a_delay_and_an_event() {
        assert_eq!(
            rule("truth.soc rose for 5 min after dock_contact"),
            Rule::RoseFor {
                signal: "truth.soc".into(),
                duration_s: 300.0,
                after: EventName::DockContact,
            }
        );
        for e in EventName::ALL {
            let r = rule(&format!(
                "physiology.energy rose for 1 s after {}",
                e.as_str()
            ));
            assert!(matches!(r, Rule::RoseFor { after, .. } if after == e));
        }
    }

    #[test]
    fn summary_rules_compare_a_field_path() {
        assert_eq!(
            rule("summary.brownouts <= 20"),
            Rule::Summary {
                field: "brownouts".into(),
                op: Op::Le,
                value: 20.0
            }
        );
        assert_eq!(
            rule("summary.power.brownouts < 3"),
            Rule::Summary {
                field: "power.brownouts".into(),
                op: Op::Lt,
                value: 3.0
            }
        );
    }

    #[test]
    fn an_unknown_event_is_refused_with_the_valid_ones() {
        let e = error("truth.soc rose for 5 s after docked");
        assert_eq!(e.position, 29);
        assert!(e.message.contains("dock_contact, dock_release"), "{e}");
    }

    #[test]
    fn a_missing_operator_is_reported_at_the_token_that_follows_the_signal() {
        let e = error("always truth.soc 0.5");
        assert_eq!(e.position, 17);
        assert!(e.message.contains("expected an operator"), "{e}");
    }

    #[test]
    fn a_single_equals_sign_suggests_the_double_one() {
        let e = error("always truth.contact = 1");
        assert_eq!(e.position, 21);
        assert!(e.message.contains("=="), "{e}");
    }

    #[test]
    fn a_bare_condition_asks_for_held_for_or_a_quantifier() {
        let e = error("truth.soc > 0.2");
        assert_eq!(e.position, 15);
        assert!(e.message.contains("held for"), "{e}");
    }

    #[test]
    fn a_duration_without_unit_is_refused_where_the_unit_should_be() {
        let e = error("fuzz < 1 held for 30");
        assert_eq!(e.position, 20);
        assert!(e.message.contains("unit"), "{e}");
        let e = error("fuzz < 1 held for 30 days");
        assert_eq!(e.position, 21);
    }

    #[test]
    fn negative_durations_and_reversed_windows_are_refused() {
        assert_eq!(error("fuzz < 1 held for -3 s").position, 18);
        let e = error("eventually fuzz < 1 within [60, 10]");
        assert_eq!(e.position, 27);
        assert!(e.message.contains("starts after it ends"), "{e}");
        assert!(
            error("x rose for 0 s after boot")
                .message
                .contains("above zero")
        );
    }

    #[test]
    fn trailing_tokens_after_a_complete_rule_are_refused() {
        let e = error("always fuzz < 1 held for 3 s");
        assert_eq!(e.position, 16);
        assert!(e.message.contains("`held`"), "{e}");
    }

    #[test]
    fn keywords_and_summary_fields_are_not_signals() {
        assert!(error("always and > 1").message.contains("keyword"));
        assert!(error("always summary.x > 1").message.contains("summary"));
        assert!(error("summary. > 1").message.contains("names no field"));
    }

    #[test]
    fn an_empty_rule_and_stray_characters_are_errors_not_panics() {
        assert_eq!(error("").position, 0);
        assert_eq!(error("   ").position, 3);
        assert_eq!(error("always fuzz < 1 é").position, 16);
        assert!(error("always fuzz < 1e999").message.contains("too large"));
    }

    #[test]
    fn display_gives_the_canonical_text() {
        for (text, canonical) in [
            ("always   truth.soc>=0.0", "always truth.soc >= 0"),
            (
                "eventually truth.x_m<-0.5 within [0,2 min]",
                "eventually truth.x_m < -0.5 within [0, 120]",
            ),
            (
                "a > 1 or b>2 and c>3 held for 7200 s within [1 min, 1 h]",
                "a > 1 or b > 2 and c > 3 held for 2 h within [60, 3600]",
            ),
            (
                "truth.soc rose for 90 s after rescue",
                "truth.soc rose for 90 s after rescue",
            ),
            ("summary.brownouts<=20", "summary.brownouts <= 20"),
        ] {
            let e = Expectation::parse(text).map(|e| e.to_string());
            assert_eq!(e.as_deref(), Ok(canonical), "{text}");
        }
    }

    #[test]
    fn signals_and_summary_fields_are_listed_once_in_text_order() {
        let e = Expectation::parse("always b > 1 and a > 2 or b < 9").expect("parses");
        assert_eq!(e.signals(), vec!["b", "a"]);
        assert!(e.summary_fields().is_empty());
        let s = Expectation::parse("summary.brownouts < 3").expect("parses");
        assert_eq!(s.summary_fields(), vec!["brownouts"]);
        assert!(s.signals().is_empty());
    }

    fn signal() -> impl Strategy<Value = String> {
        prop_oneof![
            Just("truth.soc".to_owned()),
            Just("battery_mv".to_owned()),
            Just("physiology.energy".to_owned()),
            Just("action.motor_l".to_owned()),
            "[a-z][a-z0-9_]{0,6}(\\.[a-z_][a-z0-9_]{0,5})?".prop_filter("not a keyword", |s| {
                !KEYWORDS.contains(&s.as_str()) && !s.starts_with("summary")
            }),
        ]
    }

    fn number() -> impl Strategy<Value = f64> {
        prop_oneof![
            (-1000i32..1000).prop_map(f64::from),
            (-1.0e6f64..1.0e6),
            Just(0.1),
            Just(1.0e-9),
        ]
    }

    fn op() -> impl Strategy<Value = &'static str> {
        prop::sample::select(vec!["<", "<=", ">", ">=", "==", "!="])
    }

    fn condition() -> impl Strategy<Value = String> {
        prop::collection::vec((signal(), op(), number(), prop::bool::ANY), 1..5).prop_map(|parts| {
            let mut text = String::new();
            for (i, (s, o, n, and)) in parts.into_iter().enumerate() {
                if i > 0 {
                    text.push_str(if and { " and " } else { " or " });
                }
                text.push_str(&format!("{s} {o} {n}"));
            }
            text
        })
    }

    fn duration() -> impl Strategy<Value = String> {
        (0.0f64..1.0e4, prop::sample::select(vec!["s", "min", "h"]))
            .prop_map(|(n, u)| format!("{n} {u}"))
    }

    fn window() -> impl Strategy<Value = String> {
        (0.0f64..1.0e4, 0.0f64..1.0e4).prop_map(|(a, b)| format!("[{}, {}]", a.min(b), a.max(b)))
    }

    fn valid_rule() -> impl Strategy<Value = String> {
        prop_oneof![
            condition().prop_map(|c| format!("always {c}")),
            (condition(), window()).prop_map(|(c, w)| format!("eventually {c} within {w}")),
            (condition(), duration(), prop::option::of(window())).prop_map(|(c, d, w)| {
                match w {
                    Some(w) => format!("{c} held for {d} within {w}"),
                    None => format!("{c} held for {d}"),
                }
            }),
            (
                signal(),
                (0.001f64..1.0e4, prop::sample::select(vec!["s", "min", "h"])),
                prop::sample::select(EventName::ALL.to_vec())
            )
                .prop_map(|(s, (n, u), e)| format!("{s} rose for {n} {u} after {}", e.as_str())),
            ("[a-z_]{1,8}(\\.[a-z_]{1,8})?", op(), number())
                .prop_map(|(f, o, n)| format!("summary.{f} {o} {n}")),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn parse_never_panics_on_any_text(text in "\\PC{0,80}") {
            let _ = Expectation::parse(&text);
        }

        #[test]
        fn parse_never_panics_on_grammar_shaped_noise(
            words in prop::collection::vec(
                prop::sample::select(vec![
                    "always", "eventually", "within", "held", "for", "rose", "after",
                    "and", "or", "[", "]", ",", "<", "<=", "==", "!=", "1", "-2.5",
                    "1e400", "s", "min", "h", "truth.soc", "summary.x", "boot", "=", "!",
                ]),
                0..12,
            )
        ) {
            let _ = Expectation::parse(&words.join(" "));
        }

        #[test]
        fn display_parses_back_to_the_same_rule(text in valid_rule()) {
            let first = Expectation::parse(&text);
            prop_assert!(first.is_ok(), "{text}: {first:?}");
            if let Ok(first) = first {
                let shown = first.to_string();
                let again = Expectation::parse(&shown);
                prop_assert_eq!(again.as_ref().ok(), Some(&first), "{} -> {}", text, shown);
            }
        }
    }
}
