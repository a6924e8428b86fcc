//! Checking expectations online, one tick record at a time.
//!
//! What it does: keeps, per expectation, just enough state to give a
//! [`Verdict`] at the end of a run, with the time and values that explain it.
//!
//! What it must not know: how records are produced or stored. It sees each
//! tick once, in order, through [`Checker::observe`].
//!
//! Invariants: memory is O(expectations): no history is kept, and a
//! `rose for` rule holds at most [`MAX_PENDING_EVENTS`] waiting occurrences;
//! `observe` and `finish` never panic, whatever the records hold (NaN
//! values make comparisons false, like missing ones).

use std::collections::VecDeque;

use super::{Condition, Expectation, Rule, Window, number_text};
use crate::scenario::ExpectationSpec;
use crate::signals::{Event, SignalNames, TickRecord};

/// Most `rose for` occurrences waiting for their delay at once; later ones
/// are skipped (and counted in the verdict) rather than growing memory.
pub const MAX_PENDING_EVENTS: usize = 256;

/// The outcome of one expectation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Verdict {
    /// The expectation's name, from the scenario.
    pub name: String,
    /// Whether it held.
    pub passed: bool,
    /// Why, with times and values.
    pub detail: String,
}

/// A value as a verdict prints it: up to four decimals, trailing zeros cut.
fn show(v: Option<f64>) -> String {
    match v {
        None => "missing".into(),
        Some(v) if v.fract() == 0.0 && v.abs() < 1e15 => format!("{v:.0}"),
        Some(v) => {
            let s = format!("{v:.4}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            if s == "-0" { "0".into() } else { s.into() }
        }
    }
}

fn seconds(t: f64) -> String {
    format!("{t:.2} s")
}

/// Whether `c` holds on `r`; a missing value makes its comparison false.
fn holds(c: &Condition, names: &SignalNames, r: &TickRecord) -> bool {
    c.any.iter().any(|all| {
        all.iter().all(|cmp| {
            names
                .value(r, &cmp.signal)
                .is_some_and(|v| cmp.op.holds(v, cmp.value))
        })
    })
}

/// Each distinct signal of `c` once, in text order.
fn distinct_signals(c: &Condition) -> Vec<&str> {
    let mut seen: Vec<&str> = Vec::new();
    for cmp in c.comparisons() {
        if !seen.contains(&cmp.signal.as_str()) {
            seen.push(&cmp.signal);
        }
    }
    seen
}

/// The values of `c`'s distinct signals on `r`, into `out` (reused, so a
/// tick that only samples allocates nothing once `out` has grown).
fn sample(c: &Condition, names: &SignalNames, r: &TickRecord, out: &mut Vec<Option<f64>>) {
    out.clear();
    for s in distinct_signals_iter(c) {
        out.push(names.value(r, s));
    }
}

/// Like [`distinct_signals`] without collecting.
fn distinct_signals_iter(c: &Condition) -> impl Iterator<Item = &str> {
    c.comparisons().enumerate().filter_map(move |(i, cmp)| {
        let first = c
            .comparisons()
            .take(i)
            .all(|earlier| earlier.signal != cmp.signal);
        first.then_some(cmp.signal.as_str())
    })
}

/// `signal = value, ...` for sampled values.
fn describe(c: &Condition, values: &[Option<f64>]) -> String {
    distinct_signals(c)
        .iter()
        .zip(values)
        .map(|(s, v)| format!("{s} = {}", show(*v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `signal = value` for every signal of `c` on `r`, for details.
fn values(c: &Condition, names: &SignalNames, r: &TickRecord) -> String {
    let mut v = Vec::new();
    sample(c, names, r, &mut v);
    describe(c, &v)
}

#[derive(Clone, Debug)]
struct Pending {
    at_s: f64,
    due_s: f64,
    baseline: Option<f64>,
}

#[derive(Clone, Debug)]
enum State {
    Always {
        first_false: Option<(f64, String)>,
    },
    Eventually {
        first_true: Option<(f64, String)>,
        /// The last tick checked in the window and its values.
        last_seen: Option<(f64, Vec<Option<f64>>)>,
    },
    Held {
        streak_from_s: Option<f64>,
        /// Longest span so far and where it started.
        longest: Option<(f64, f64)>,
        achieved_from_s: Option<f64>,
    },
    Rose {
        pending: VecDeque<Pending>,
        judged: u32,
        failed: u32,
        skipped: u32,
        first_failure: Option<String>,
    },
    Summary,
}

#[derive(Clone, Debug)]
struct Item {
    name: String,
    expectation: Expectation,
    state: State,
}

/// Checks a scenario's expectations over a run.
#[derive(Clone, Debug)]
pub struct Checker {
    names: SignalNames,
    items: Vec<Item>,
    ticks: u64,
    last_s: Option<f64>,
}

impl Checker {
    /// A checker for `specs`, reading signals of the body `names` describes.
    pub fn new(specs: &[ExpectationSpec], names: &SignalNames) -> Checker {
        let items = specs
            .iter()
            .map(|s| Item {
                name: s.name.clone(),
                state: match s.rule.rule() {
                    Rule::Always(_) => State::Always { first_false: None },
                    Rule::Eventually { .. } => State::Eventually {
                        first_true: None,
                        last_seen: None,
                    },
                    Rule::HeldFor { .. } => State::Held {
                        streak_from_s: None,
                        longest: None,
                        achieved_from_s: None,
                    },
                    Rule::RoseFor { .. } => State::Rose {
                        pending: VecDeque::new(),
                        judged: 0,
                        failed: 0,
                        skipped: 0,
                        first_failure: None,
                    },
                    Rule::Summary { .. } => State::Summary,
                },
                expectation: s.rule.clone(),
            })
            .collect();
        Checker {
            names: names.clone(),
            items,
            ticks: 0,
            last_s: None,
        }
    }

    /// Takes one tick's record and the events reported with it. Call once
    /// per tick, in order.
    pub fn observe(&mut self, record: &TickRecord, events: &[Event]) {
        self.ticks += 1;
        self.last_s = Some(record.sim_s);
        let names = &self.names;
        let t = record.sim_s;
        for item in &mut self.items {
            match (item.expectation.rule(), &mut item.state) {
                (Rule::Always(c), State::Always { first_false })
                    if first_false.is_none() && !holds(c, names, record) =>
                {
                    *first_false = Some((t, values(c, names, record)));
                }
                (
                    Rule::Eventually { condition, within },
                    State::Eventually {
                        first_true,
                        last_seen,
                    },
                ) if first_true.is_none() && within.contains(t) => {
                    if holds(condition, names, record) {
                        *first_true = Some((t, values(condition, names, record)));
                    } else {
                        let (at, vals) = last_seen.get_or_insert_with(|| (t, Vec::new()));
                        *at = t;
                        sample(condition, names, record, vals);
                    }
                }
                (
                    Rule::HeldFor {
                        condition,
                        duration_s,
                        within,
                    },
                    State::Held {
                        streak_from_s,
                        longest,
                        achieved_from_s,
                    },
                ) => {
                    let inside = within.as_ref().is_none_or(|w: &Window| w.contains(t));
                    if inside && holds(condition, names, record) {
                        let from = *streak_from_s.get_or_insert(t);
                        let span = t - from;
                        if longest.is_none_or(|(l, _)| span > l) {
                            *longest = Some((span, from));
                        }
                        if achieved_from_s.is_none() && span >= *duration_s {
                            *achieved_from_s = Some(from);
                        }
                    } else {
                        *streak_from_s = None;
                    }
                }
                (
                    Rule::RoseFor {
                        signal,
                        duration_s,
                        after,
                    },
                    State::Rose {
                        pending,
                        judged,
                        failed,
                        skipped,
                        first_failure,
                    },
                ) => {
                    let now = names.value(record, signal);
                    while pending.front().is_some_and(|p| p.due_s <= t) {
                        let Some(p) = pending.pop_front() else { break };
                        *judged += 1;
                        let rose = matches!((p.baseline, now), (Some(b), Some(n)) if n > b);
                        if !rose {
                            *failed += 1;
                            if first_failure.is_none() {
                                *first_failure = Some(format!(
                                    "after {} at {}: {signal} {} -> {} at {}, not higher",
                                    after.as_str(),
                                    seconds(p.at_s),
                                    show(p.baseline),
                                    show(now),
                                    seconds(t)
                                ));
                            }
                        }
                    }
                    for _ in events.iter().filter(|e| after.matches(&e.kind)) {
                        if pending.len() >= MAX_PENDING_EVENTS {
                            *skipped += 1;
                        } else {
                            pending.push_back(Pending {
                                at_s: t,
                                due_s: t + *duration_s,
                                baseline: now,
                            });
                        }
                    }
                }
                _ => {}
            }
        }
    }

    /// The verdicts, in the scenario's order. `summary` looks up a
    /// `summary.json` field by its dotted path.
    pub fn finish(self, summary: &dyn Fn(&str) -> Option<f64>) -> Vec<Verdict> {
        let ticks = self.ticks;
        let last_s = self.last_s;
        self.items
            .into_iter()
            .map(|item| {
                let (passed, detail) = judge(&item, ticks, last_s, summary);
                Verdict {
                    name: item.name,
                    passed,
                    detail,
                }
            })
            .collect()
    }
}

fn judge(
    item: &Item,
    ticks: u64,
    last_s: Option<f64>,
    summary: &dyn Fn(&str) -> Option<f64>,
) -> (bool, String) {
    let temporal = !matches!(item.state, State::Summary);
    if temporal && ticks == 0 {
        return (false, "no ticks observed, nothing was checked".into());
    }
    let ended = last_s.map_or_else(|| "never".into(), seconds);
    match (item.expectation.rule(), &item.state) {
        (_, State::Always { first_false }) => match first_false {
            None => (true, format!("held on all {ticks} ticks")),
            Some((t, v)) => (false, format!("first false at {}: {v}", seconds(*t))),
        },
        (
            Rule::Eventually { condition, within },
            State::Eventually {
                first_true,
                last_seen,
            },
        ) => match (first_true, last_seen) {
            (Some((t, v)), _) => (true, format!("true at {}: {v}", seconds(*t))),
            (None, seen) => {
                let mut d = format!(
                    "never true within [{}, {}]",
                    seconds(within.from_s),
                    seconds(within.to_s)
                );
                if let Some((t, v)) = seen {
                    d.push_str(&format!(
                        " (last checked at {}: {})",
                        seconds(*t),
                        describe(condition, v)
                    ));
                }
                if last_s.is_some_and(|l| l < within.to_s) {
                    d.push_str(&format!("; the run ended at {ended}"));
                }
                (false, d)
            }
        },
        (
            Rule::HeldFor { duration_s, .. },
            State::Held {
                longest,
                achieved_from_s,
                ..
            },
        ) => {
            let want = number_text(*duration_s);
            match (achieved_from_s, longest) {
                (Some(from), _) => (true, format!("held for {want} s from {}", seconds(*from))),
                (None, Some((span, from))) => (
                    false,
                    format!(
                        "never held for {want} s (longest {} from {})",
                        seconds(*span),
                        seconds(*from)
                    ),
                ),
                (None, None) => (false, format!("never held for {want} s (never true)")),
            }
        }
        (
            Rule::RoseFor {
                duration_s, after, ..
            },
            State::Rose {
                pending,
                judged,
                failed,
                skipped,
                first_failure,
            },
        ) => {
            let mut notes = Vec::new();
            if !pending.is_empty() {
                notes.push(format!(
                    "{} not judged: the run ended at {ended}",
                    pending.len()
                ));
            }
            if *skipped > 0 {
                notes.push(format!(
                    "{skipped} skipped: more than {MAX_PENDING_EVENTS} waiting at once"
                ));
            }
            let notes = if notes.is_empty() {
                String::new()
            } else {
                format!(" ({})", notes.join("; "))
            };
            match first_failure {
                Some(f) => (false, format!("{f} ({failed} of {judged} failed){notes}")),
                None if *judged == 0 => (
                    true,
                    format!("vacuous: no {} to judge{notes}", after.as_str()),
                ),
                None => (
                    true,
                    format!(
                        "rose {} s after each of {judged} {}{notes}",
                        number_text(*duration_s),
                        after.as_str()
                    ),
                ),
            }
        }
        (Rule::Summary { field, op, value }, State::Summary) => match summary(field) {
            None => (
                false,
                format!("summary.json has no numeric field `{field}`"),
            ),
            Some(v) => {
                let ok = op.holds(v, *value);
                (
                    ok,
                    format!(
                        "summary.{field} = {} ({}{} {})",
                        show(Some(v)),
                        if ok { "" } else { "not " },
                        op.as_str(),
                        number_text(*value)
                    ),
                )
            }
        },
        _ => (false, "internal: rule and state disagree".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::{EventKind, Truth};

    fn names() -> SignalNames {
        SignalNames::new(
            vec!["battery_mv".into(), "range_f".into()],
            vec!["motor_l".into()],
        )
    }

    fn record(tick: u32, soc: f32) -> TickRecord {
        TickRecord {
            tick,
            sim_s: f64::from(tick) * 0.05,
            sensors: vec![3700, 500],
            actions: vec![100],
            physiology: [0.5; 7],
            drives: [0.0; 7],
            fuzz: 0.1,
            truth: Truth::at(0.0, 0.0, soc),
        }
    }

    fn spec(name: &str, rule: &str) -> ExpectationSpec {
        match Expectation::parse(rule) {
            Ok(rule) => ExpectationSpec {
                name: name.into(),
                rule,
                robot: None,
            },
            Err(e) => panic!("{rule}: {e}"),
        }
    }

    /// Runs `rule` over records made by `make` for ticks `0..n`, with the
    /// events `events(tick)`.
    fn run(
        rule: &str,
        n: u32,
        make: impl Fn(u32) -> TickRecord,
        events: impl Fn(u32) -> Vec<EventKind>,
    ) -> Verdict {
        let mut c = Checker::new(&[spec("x", rule)], &names());
        for tick in 0..n {
            let ev: Vec<Event> = events(tick)
                .into_iter()
                .map(|kind| Event { tick, kind })
                .collect();
            c.observe(&make(tick), &ev);
        }
        let mut v = c.finish(&|f| (f == "brownouts").then_some(3.0));
        assert_eq!(v.len(), 1);
        v.remove(0)
    }

    fn none(_: u32) -> Vec<EventKind> {
        Vec::new()
    }

    #[test]
    fn always_passes_when_the_condition_holds_on_every_tick() {
        let v = run("always truth.soc >= 0", 100, |t| record(t, 0.5), none);
        assert!(v.passed, "{}", v.detail);
        assert_eq!(v.detail, "held on all 100 ticks");
    }

    #[test]
    fn always_reports_the_first_false_tick_with_its_values() {
        let v = run(
            "always truth.soc > 0.1",
            400,
            |t| record(t, if t >= 247 { 0.08 } else { 0.5 }),
            none,
        );
        assert!(!v.passed);
        assert_eq!(v.detail, "first false at 12.35 s: truth.soc = 0.08");
    }

    #[test]
    fn a_missing_signal_value_makes_the_condition_false() {
        let unpowered = |t: u32| {
            let mut r = record(t, 0.5);
            if t == 10 {
                r.sensors.clear();
            }
            r
        };
        let v = run("always battery_mv > 0", 20, unpowered, none);
        assert!(!v.passed);
        assert_eq!(v.detail, "first false at 0.50 s: battery_mv = missing");
        let v = run(
            "always battery_mv > 0 or truth.soc > 0.4",
            20,
            unpowered,
            none,
        );
        assert!(v.passed, "the other alternative holds: {}", v.detail);
    }

    #[test]
    fn and_binds_tighter_than_or_when_evaluated() {
        // soc 0.5: (soc < 0.1 and fuzz < 1) or range_f > 100 -> true via range_f.
        let v = run(
            "always truth.soc < 0.1 and fuzz < 1 or range_f > 100",
            5,
            |t| record(t, 0.5),
            none,
        );
        assert!(v.passed, "{}", v.detail);
        // Read as soc < 0.1 and (fuzz < 1 or range_f > 100) it would fail.
    }

    #[test]
    fn an_empty_run_fails_temporal_rules_but_still_checks_the_summary() {
        let v = run("always truth.soc >= 0", 0, |t| record(t, 0.5), none);
        assert!(!v.passed);
        assert!(v.detail.contains("no ticks"));
        let v = run("summary.brownouts <= 20", 0, |t| record(t, 0.5), none);
        assert!(v.passed, "{}", v.detail);
    }

    #[test]
    fn eventually_passes_at_the_first_true_tick_inside_the_window() {
        let v = run(
            "eventually truth.soc > 0.9 within [1, 3]",
            100,
            |t| record(t, if t >= 50 { 0.95 } else { 0.5 }),
            none,
        );
        assert!(v.passed);
        assert_eq!(v.detail, "true at 2.50 s: truth.soc = 0.95");
    }

    #[test]
    fn eventually_ignores_truth_outside_its_window() {
        let v = run(
            "eventually truth.soc > 0.9 within [1, 2]",
            100,
            |t| record(t, if t >= 50 { 0.95 } else { 0.5 }),
            none,
        );
        assert!(!v.passed);
        assert!(
            v.detail.starts_with("never true within [1.00 s, 2.00 s]"),
            "{}",
            v.detail
        );
        assert!(
            v.detail.contains("last checked at 2.00 s: truth.soc = 0.5"),
            "{}",
            v.detail
        );
    }

    #[test]
    fn eventually_reports_each_signal_once_with_its_last_value() {
        let v = run(
            "eventually truth.soc > 0.9 and fuzz < 1 or truth.soc > 2 within [0, 1]",
            10,
            |t| record(t, 0.5),
            none,
        );
        assert!(!v.passed);
        assert!(
            v.detail
                .contains("(last checked at 0.45 s: truth.soc = 0.5, fuzz = 0.1)"),
            "{}",
            v.detail
        );
    }

    #[test]
    fn eventually_says_when_the_run_ended_before_its_window_closed() {
        let v = run(
            "eventually truth.soc > 0.9 within [0, 60]",
            20,
            |t| record(t, 0.5),
            none,
        );
        assert!(!v.passed);
        assert!(
            v.detail.ends_with("the run ended at 0.95 s"),
            "{}",
            v.detail
        );
    }

    #[test]
    fn held_for_needs_one_unbroken_span_of_the_duration() {
        // True from tick 20 to 39 (0.95 s) and from 60 to 99 (1.95 s).
        let soc = |t: u32| {
            if (20..40).contains(&t) || (60..100).contains(&t) {
                0.9
            } else {
                0.1
            }
        };
        let v = run(
            "truth.soc > 0.5 held for 1.5 s",
            120,
            |t| record(t, soc(t)),
            none,
        );
        assert!(v.passed, "{}", v.detail);
        assert_eq!(v.detail, "held for 1.5 s from 3.00 s");
        let v = run(
            "truth.soc > 0.5 held for 2 s",
            120,
            |t| record(t, soc(t)),
            none,
        );
        assert!(!v.passed);
        assert_eq!(v.detail, "never held for 2 s (longest 1.95 s from 3.00 s)");
    }

    #[test]
    fn held_for_counts_only_the_part_of_a_span_inside_its_window() {
        let v = run(
            "truth.soc > 0.5 held for 1 s within [0, 2]",
            120,
            |t| record(t, if t >= 30 { 0.9 } else { 0.1 }),
            none,
        );
        assert!(!v.passed);
        assert_eq!(v.detail, "never held for 1 s (longest 0.50 s from 1.50 s)");
    }

    #[test]
    fn held_for_reports_a_condition_that_was_never_true() {
        let v = run("truth.soc > 0.5 held for 1 s", 10, |t| record(t, 0.1), none);
        assert!(!v.passed);
        assert_eq!(v.detail, "never held for 1 s (never true)");
    }

    #[test]
    fn rose_for_compares_the_value_a_delay_after_each_event_with_the_value_at_it() {
        let charging = |t: u32| record(t, 0.2 + 0.001 * t as f32);
        let at_10_and_50 = |t: u32| {
            if t == 10 || t == 50 {
                vec![EventKind::DockContact]
            } else {
                Vec::new()
            }
        };
        let v = run(
            "truth.soc rose for 1 s after dock_contact",
            100,
            charging,
            at_10_and_50,
        );
        assert!(v.passed, "{}", v.detail);
        assert_eq!(v.detail, "rose 1 s after each of 2 dock_contact");
    }

    #[test]
    fn rose_for_fails_an_occurrence_whose_value_did_not_rise() {
        let draining = |t: u32| record(t, 0.9 - 0.001 * t as f32);
        let at_10 = |t: u32| {
            if t == 10 {
                vec![EventKind::Brownout]
            } else {
                Vec::new()
            }
        };
        let v = run(
            "truth.soc rose for 1 s after brownout",
            100,
            draining,
            at_10,
        );
        assert!(!v.passed);
        assert_eq!(
            v.detail,
            "after brownout at 0.50 s: truth.soc 0.89 -> 0.87 at 1.50 s, not higher (1 of 1 failed)"
        );
    }

    #[test]
    fn rose_for_passes_vacuously_without_events_and_says_so() {
        let v = run(
            "truth.soc rose for 1 s after rescue",
            50,
            |t| record(t, 0.5),
            none,
        );
        assert!(v.passed);
        assert_eq!(v.detail, "vacuous: no rescue to judge");
    }

    #[test]
    fn rose_for_does_not_judge_occurrences_the_run_ended_before() {
        let at_45 = |t: u32| {
            if t == 45 {
                vec![EventKind::Boot { restored: true }]
            } else {
                Vec::new()
            }
        };
        let v = run(
            "truth.soc rose for 10 s after boot",
            50,
            |t| record(t, 0.5),
            at_45,
        );
        assert!(v.passed);
        assert_eq!(
            v.detail,
            "vacuous: no boot to judge (1 not judged: the run ended at 2.45 s)"
        );
    }

    #[test]
    fn rose_for_keeps_a_bounded_queue_and_counts_what_it_skips() {
        let every_tick = |_: u32| vec![EventKind::Collision];
        let mut c = Checker::new(
            &[spec("x", "truth.soc rose for 1 h after collision")],
            &names(),
        );
        for t in 0..1000 {
            c.observe(
                &record(t, 0.5),
                &[Event {
                    tick: t,
                    kind: every_tick(t).remove(0),
                }],
            );
        }
        for item in &c.items {
            if let State::Rose { pending, .. } = &item.state {
                assert_eq!(pending.len(), MAX_PENDING_EVENTS);
            }
        }
        let v = c.finish(&|_| None);
        assert!(v[0].detail.contains("744 skipped"), "{}", v[0].detail);
    }

    #[test]
    fn summary_rules_read_the_field_at_the_end() {
        let v = run("summary.brownouts <= 20", 10, |t| record(t, 0.5), none);
        assert!(v.passed);
        assert_eq!(v.detail, "summary.brownouts = 3 (<= 20)");
        let v = run("summary.brownouts < 2", 10, |t| record(t, 0.5), none);
        assert!(!v.passed);
        assert_eq!(v.detail, "summary.brownouts = 3 (not < 2)");
        let v = run("summary.rescues < 2", 10, |t| record(t, 0.5), none);
        assert!(!v.passed);
        assert!(v.detail.contains("no numeric field `rescues`"));
    }

    #[test]
    fn verdicts_come_back_in_scenario_order_with_their_names() {
        let specs = [
            spec("first", "always fuzz < 1"),
            spec("second", "summary.brownouts == 3"),
        ];
        let mut c = Checker::new(&specs, &names());
        c.observe(&record(0, 0.5), &[]);
        let v = c.finish(&|_| Some(3.0));
        let names: Vec<&str> = v.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["first", "second"]);
        assert!(v.iter().all(|v| v.passed));
    }

    #[test]
    fn nan_values_count_as_false_without_panicking() {
        let v = run("always truth.soc >= 0", 3, |t| record(t, f32::NAN), none);
        assert!(!v.passed);
        assert_eq!(v.detail, "first false at 0.00 s: truth.soc = NaN");
    }
}
