//! `junit.xml`: one test case per scenario expectation, so CI shows a run's
//! verdicts like any test suite.
//!
//! What it must not know: how expectations are evaluated; it writes the
//! verdicts in a [`Summary`].
//!
//! Invariants: deterministic output (no timestamps, no durations, no ids);
//! a failed expectation is a JUnit `<failure>` whose message is its detail.

use std::path::Path;

use quick_junit::{NonSuccessKind, Property, Report, TestCase, TestCaseStatus, TestSuite};

use super::RecordError;
use super::summary::Summary;

/// The JUnit document for `summary`'s expectations.
pub fn junit_report(summary: &Summary) -> Report {
    let mut suite = TestSuite::new(summary.scenario.as_str());
    suite.add_properties([
        Property::new("seed", summary.seed.to_string()),
        Property::new("ticks", summary.ticks.to_string()),
        Property::new("state_hash", summary.state_hash.as_str()),
    ]);
    for e in &summary.expectations {
        let status = if e.passed {
            TestCaseStatus::success()
        } else {
            let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
            s.set_message(e.detail.as_str()).set_type("expectation");
            s
        };
        let mut case = TestCase::new(e.name.as_str(), status);
        case.set_classname(summary.scenario.as_str());
        if e.passed && !e.detail.is_empty() {
            case.set_system_out(e.detail.as_str());
        }
        suite.add_test_case(case);
    }
    let mut report = Report::new("rig");
    report.add_test_suite(suite);
    report
}

/// Writes `junit.xml` for `summary`'s expectations.
pub fn write_junit(summary: &Summary, path: &Path) -> Result<(), RecordError> {
    let xml = junit_report(summary)
        .to_string()
        .map_err(|source| RecordError::Junit {
            path: path.to_path_buf(),
            source,
        })?;
    std::fs::write(path, xml).map_err(|source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    })
}
