//! `rig sweep` and `rig merge` over a small sweep of real runs: shards
//! merge to the unsharded table, a second call resumes past finished
//! rows, and an invalid run is a failed row, not a crashed sweep.

use std::path::{Path, PathBuf};

use emergent_hil::cli::main_with;
use emergent_hil::exit;
use emergent_hil::sweep::{self, Outcome, Row, Shard, SweepFile, SweepOptions};

/// Two conditions that run, one whose tick rate no firmware accepts, and
/// an axis over the lure: 3 × 2 × 2 = 12 runs of 20 s, each with a 5 s
/// history probe.
const SWEEP: &str = r#"
[sweep]
scenario = "../../scenarios/dock-approach.toml"
seeds = [1, 2]
duration_s = 20
conditions = ["full", "random-walk", { name = "broken", set = { "run.tick_hz" = 99 } }]

[sweep.set]
"run.physics_hz" = 120

[[axes]]
key = "world.robot.start.x_m"
values = [-0.4, -0.2]

[history]
probe_s = 5
"#;

/// A fresh folder with the sweep file two levels below the repository
/// root, as its relative scenario path expects.
fn workspace(name: &str) -> (PathBuf, SweepFile) {
    let dir = std::env::temp_dir().join(format!("emergent-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = SWEEP.replace(
        "../../scenarios",
        &root.join("scenarios").display().to_string(),
    );
    let path = dir.join("test.toml");
    std::fs::write(&path, &text).expect("write sweep");
    let file = SweepFile::load(&path).expect("valid sweep file");
    (dir, file)
}

fn options(out: &Path, jobs: usize, shard: Shard) -> SweepOptions {
    SweepOptions {
        out_dir: out.to_path_buf(),
        jobs,
        shard,
        progress: false,
        build: "this-build".to_owned(),
    }
}

#[test]
fn three_shards_merge_to_exactly_the_unsharded_table() {
    let (dir, file) = workspace("shards");
    let whole = dir.join("whole");
    let outcome = sweep::sweep(&file, &options(&whole, 2, Shard::ALL)).expect("sweep runs");
    assert_eq!(outcome.planned, 12);
    assert_eq!(outcome.finished + outcome.failed.len(), 12);
    let mut shard_dirs = Vec::new();
    for index in 1..=3 {
        let out = dir.join(format!("shard-{index}"));
        let shard = Shard { index, count: 3 };
        let o = sweep::sweep(&file, &options(&out, 1, shard)).expect("shard runs");
        assert_eq!(o.planned, 4, "shard {index}");
        shard_dirs.push(out);
    }
    let merged_whole = sweep::merge(&[whole], &dir.join("report-whole")).expect("merge");
    let merged_shards = sweep::merge(&shard_dirs, &dir.join("report-shards")).expect("merge");
    assert_eq!(merged_whole.table, merged_shards.table);
    for file in ["table.csv", "table.json", "table.md"] {
        let a = std::fs::read_to_string(dir.join("report-whole").join(file)).expect("written");
        let b = std::fs::read_to_string(dir.join("report-shards").join(file)).expect("written");
        assert_eq!(a, b, "{file}");
    }
    // Six groups: three conditions × two start points.
    let table = &merged_whole.table;
    assert_eq!(table.groups.len(), 6);
    let full = &table.groups[0];
    assert_eq!(full.condition, "full");
    assert_eq!(full.runs, 2);
    assert!(full.failures.is_empty());
    for figure in [
        "survival",
        "coverage",
        "visit_entropy",
        "history_divergence",
    ] {
        assert!(full.figures.contains_key(figure), "{figure}: {full:?}");
    }
    // The organism reports its physiology; the comparator has none.
    assert!(full.figures.contains_key("physiology_variance"));
    let walk = &table.groups[2];
    assert_eq!(walk.condition, "random-walk");
    assert!(!walk.figures.contains_key("physiology_variance"));
    // A comparator has no past: its two individuals act alike in the probe.
    assert_eq!(walk.figures["history_divergence"].mean, 0.0);
    let html = std::fs::read_to_string(dir.join("report-whole/report.html")).expect("html");
    assert!(html.contains("<svg") && html.contains("NOT the organism"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_resumed_sweep_skips_finished_runs_and_an_invalid_run_is_a_failed_row() {
    let (dir, file) = workspace("resume");
    let out = dir.join("out");
    let shard = Shard::parse("2/2").expect("valid shard");
    let first = sweep::sweep(&file, &options(&out, 2, shard)).expect("sweep runs");
    assert_eq!((first.planned, first.skipped), (6, 0));
    // The broken condition's runs in this shard are failed rows naming why.
    assert_eq!(first.failed.len(), 2, "{first:?}");
    for id in &first.failed {
        let row = Row::read(&Row::path(&out, id)).expect("a failed row is written");
        assert_eq!(row.condition, "broken");
        match row.outcome {
            Outcome::Failed { error } => assert!(error.contains("tick_hz"), "{error}"),
            Outcome::Finished { .. } => panic!("{id} finished"),
        }
    }
    let rows_before = Row::read_all(&out).expect("rows");
    assert_eq!(rows_before.len(), 6);

    let again = sweep::sweep(&file, &options(&out, 2, shard)).expect("resume");
    assert_eq!(
        (again.skipped, again.finished, again.failed.len()),
        (6, 0, 0)
    );
    assert_eq!(Row::read_all(&out).expect("rows"), rows_before);
    // Every row names the build that ran it, and reusing its own rows is
    // no news.
    assert!(
        rows_before
            .iter()
            .all(|r| r.build.as_deref() == Some("this-build"))
    );
    assert!(again.other_builds.is_empty(), "{again:?}");

    // A finished row brought over from another sweep file (another place
    // in its plan) is done, and takes this plan's place.
    // Rows of another build, or of a build before rows named theirs, are
    // reused and counted by build.
    let mut moved = rows_before[1].clone();
    moved.index += 100;
    moved.build = Some("older".to_owned());
    moved.write(&out).expect("rewrite a row");
    let mut unnamed = rows_before[2].clone();
    unnamed.build = None;
    unnamed.write(&out).expect("rewrite a row");
    let carried = sweep::sweep(&file, &options(&out, 2, shard)).expect("resume");
    assert_eq!((carried.skipped, carried.finished), (6, 0));
    assert_eq!(
        carried.other_builds,
        [("older".to_owned(), 1), ("unrecorded".to_owned(), 1)]
    );
    let merged = sweep::merge::table(Row::read_all(&out).expect("rows"));
    assert_eq!(
        merged.builds,
        [
            ("older".to_owned(), 1),
            ("this-build".to_owned(), 4),
            ("unrecorded".to_owned(), 1)
        ]
    );
    rows_before[1].write(&out).expect("restore a row");
    rows_before[2].write(&out).expect("restore a row");
    assert_eq!(Row::read_all(&out).expect("rows"), rows_before);

    // A lost row is the one run done again.
    let lost = &rows_before[0].id;
    std::fs::remove_file(Row::path(&out, lost)).expect("remove a row");
    let third = sweep::sweep(&file, &options(&out, 1, shard)).expect("resume");
    assert_eq!(third.skipped, 5);
    assert_eq!(third.finished + third.failed.len(), 1);
    let redone = Row::read(&Row::path(&out, lost)).expect("redone");
    let before = &rows_before[0];
    assert_eq!(
        redone.summary().map(|s| &s.state_hash),
        before.summary().map(|s| &s.state_hash),
        "the same run gives the same result"
    );

    // A changed sweep file makes every row stale: all are done again.
    let longer = dir.join("longer.toml");
    let text = std::fs::read_to_string(dir.join("test.toml")).expect("sweep file");
    std::fs::write(&longer, text.replace("duration_s = 20", "duration_s = 25")).expect("write");
    let changed = SweepFile::load(&longer).expect("valid");
    let redone = sweep::sweep(&changed, &options(&out, 2, shard)).expect("resume");
    assert_eq!((redone.skipped, redone.stale), (0, 6), "{redone:?}");
    assert_eq!(redone.finished + redone.failed.len(), 6);
    let again = sweep::sweep(&changed, &options(&out, 2, shard)).expect("resume");
    assert_eq!((again.skipped, again.stale), (6, 0));

    // The CLI merges the failures into the table rather than failing.
    let report = dir.join("report");
    let code = main_with(
        ["rig", "merge", &out.display().to_string(), "--out"]
            .into_iter()
            .map(Into::into)
            .chain(std::iter::once(report.clone().into_os_string())),
    );
    assert_eq!(code, exit::SUCCESS);
    let csv = std::fs::read_to_string(report.join("table.csv")).expect("csv");
    let broken: Vec<&str> = csv.lines().filter(|l| l.starts_with("broken")).collect();
    assert_eq!(broken.len(), 2, "{csv}");
    assert!(broken.iter().all(|l| l.contains(",1,1,")), "{csv}");
    // The rows are the last sweep's, all of one build, and the table says so.
    let md = std::fs::read_to_string(report.join("table.md")).expect("table.md");
    assert!(md.ends_with("Rows by build: this-build (6).\n"), "{md}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_sweep_file_exits_2_naming_the_key() {
    let (dir, _) = workspace("bad");
    let path = dir.join("bad.toml");
    std::fs::write(
        &path,
        "[sweep]\nscenario = \"a.toml\"\nseeds = [1]\nconditions = [\"no-nose\"]\n",
    )
    .expect("write");
    let code = main_with(
        ["rig", "sweep", &path.display().to_string(), "--out"]
            .into_iter()
            .map(Into::into)
            .chain(std::iter::once(dir.join("out").into_os_string())),
    );
    assert_eq!(code, exit::BAD_INPUT);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_shipped_sweep_plans_and_each_of_its_runs_is_a_valid_scenario() {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sweeps");
    let mut files: Vec<_> = std::fs::read_dir(&folder)
        .expect("sweeps/ is there")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 3, "{files:?}");
    for path in files {
        let file = SweepFile::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let base = std::fs::read_to_string(&file.scenario).expect("the base scenario reads");
        let runs = sweep::plan::plan(&file, &base).expect("the sweep plans");
        assert!(!runs.is_empty());
        for run in &runs {
            if let Err(e) = emergent_hil::scenario::Scenario::parse(&run.scenario_toml, &run.id) {
                panic!("{}: run {} is invalid: {e}", path.display(), run.id);
            }
        }
    }
}

/// A row as the sweep's table sees it: its outcome and, for a finished
/// run, its summary, without the wall-clock figures a rerun cannot repeat
/// and the build (here the `rig` binary's, there the test's).
fn deterministic(row: &Row) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        if let serde_json::Value::Object(map) = v {
            for wall in ["wall_s", "real_time_factor", "tick_ns", "build"] {
                map.remove(wall);
            }
            map.values_mut().for_each(strip);
        }
    }
    let mut v = serde_json::to_value(row).expect("a row serialises");
    strip(&mut v);
    v
}

#[test]
fn a_sweep_killed_at_seeded_points_resumes_to_the_table_of_an_uninterrupted_one() {
    let (dir, _) = workspace("killed");
    // Longer runs, so that the kills land inside them as well as between.
    let path = dir.join("long.toml");
    let text = std::fs::read_to_string(dir.join("test.toml")).expect("sweep file");
    std::fs::write(&path, text.replace("duration_s = 20", "duration_s = 60")).expect("write");
    let file = SweepFile::load(&path).expect("valid");
    let whole = dir.join("whole");
    let all = Shard::parse("1/1").expect("valid shard");
    sweep::sweep(&file, &options(&whole, 2, all)).expect("the uninterrupted sweep runs");
    let expected: Vec<_> = Row::read_all(&whole)
        .expect("rows")
        .iter()
        .map(deterministic)
        .collect();
    assert_eq!(expected.len(), 12);

    let killed = dir.join("killed");
    let rig = || {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_rig"));
        c.arg("sweep")
            .arg(&path)
            .arg("--out")
            .arg(&killed)
            .args(["--jobs", "2", "--quiet"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null());
        c
    };
    // Seeded kill points: the same delays every run of this test.
    let mut state = 0x9e37_79b9_u32;
    let mut landed = 0;
    for _ in 0..8 {
        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        let delay_ms = 40 + u64::from(state >> 24);
        let mut child = rig().spawn().expect("rig starts");
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        if child.try_wait().expect("poll the child").is_none() {
            child.kill().expect("SIGKILL");
            landed += 1;
        }
        let _ = child.wait();
    }
    assert!(landed > 0, "every sweep finished before its kill");
    let status = rig().status().expect("the resume runs");
    assert!(
        status.code().is_some(),
        "the resume was not killed: {status}"
    );
    let resumed: Vec<_> = Row::read_all(&killed)
        .expect("every row reads after the kills")
        .iter()
        .map(deterministic)
        .collect();
    assert_eq!(resumed, expected, "{landed} kills landed");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn homing_trials_time_each_start_with_the_life_forgotten_and_as_a_newborn() {
    let (dir, _) = workspace("homing");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = format!(
        r#"
[sweep]
scenario = "{}"
seeds = [1]
duration_s = 10
conditions = ["axis-docker", "full"]

[sweep.set]
"run.physics_hz" = 120

[homing]
trial_s = 90
initial_soc = 0.35
starts = [{{ x_m = 0.2, y_m = 0.1, yaw_deg = 180.0 }}, {{ x_m = 0.0, y_m = -0.1, yaw_deg = 175.0 }}]
"#,
        root.join("scenarios/dock-approach.toml").display()
    );
    let path = dir.join("homing.toml");
    std::fs::write(&path, text).expect("write sweep");
    let file = SweepFile::load(&path).expect("valid sweep file");
    let out = dir.join("out");
    let outcome = sweep::sweep(&file, &options(&out, 2, Shard::ALL)).expect("sweep runs");
    assert_eq!((outcome.finished, outcome.failed.len()), (2, 0));
    let read = |id: &str| Row::read(&Row::path(&out, id)).expect("row");
    let trials = |row: &Row| match &row.outcome {
        Outcome::Finished {
            homing: Some(h), ..
        } => h.clone(),
        other => panic!("no homing trials: {other:?}"),
    };
    // The scripted beacon docker comes home from both starts, the same
    // with a life as without (it has none).
    let docker = trials(&read("axis-docker,seed=1"));
    assert_eq!(docker.lived.len(), 2);
    assert!(
        docker
            .lived
            .iter()
            .all(|t| t.is_some_and(|s| s > 0.0 && s < 90.0)),
        "{docker:?}"
    );
    assert_eq!(docker.lived, docker.newborn);
    // A comparator has no learning to forget; the organism has each arm.
    assert!(docker.forgotten.is_empty(), "{docker:?}");
    let organism = trials(&read("full,seed=1"));
    let arms = [&organism.lived, &organism.newborn, &organism.forgotten];
    assert_eq!(arms.map(Vec::len), [2, 2, 2]);
    let merged = sweep::merge(&[out], &dir.join("report")).expect("merge");
    let docker = &merged.table.groups[0].figures;
    assert_eq!(docker["homed_lived"].mean, 1.0);
    assert_eq!(docker["homing_gain"].mean, 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sweep_over_the_population_counts_what_the_robots_do_together() {
    let (dir, _) = workspace("population");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = format!(
        r#"
[sweep]
scenario = "{}"
seeds = [6, 7]
duration_s = 60

[sweep.set]
expectations = []

[[axes]]
key = "world.population"
values = [1, 3]
"#,
        root.join("scenarios/first-life.toml").display()
    );
    let path = dir.join("population.toml");
    std::fs::write(&path, text).expect("write sweep");
    let file = SweepFile::load(&path).expect("valid sweep file");
    let out = dir.join("out");
    let outcome = sweep::sweep(&file, &options(&out, 2, Shard::ALL)).expect("sweep runs");
    assert_eq!((outcome.finished, outcome.failed.len()), (4, 0));
    let merged = sweep::merge(&[out], &dir.join("report")).expect("merges");
    let groups = &merged.table.groups;
    assert_eq!(groups.len(), 2);
    for g in groups {
        let robots = &g.axes[0].1;
        let taken = g.figures.get("dock_taken_share").expect("the dock's share");
        assert!((0.0..=1.0).contains(&taken.mean), "{robots}: {taken:?}");
        assert!(g.figures.contains_key("robot_contacts_per_h"), "{robots}");
        assert!(
            g.figures.contains_key("self_docks_per_robot_alive_h"),
            "{robots}"
        );
    }
    let rows = Row::read_all(&dir.join("out")).expect("rows");
    let robots: Vec<usize> = rows
        .iter()
        .map(|r| match &r.outcome {
            Outcome::Finished {
                population: Some(p),
                ..
            } => p.robots.len(),
            other => panic!("{}: no population: {other:?}", r.id),
        })
        .collect();
    assert_eq!(robots.iter().filter(|&&n| n == 3).count(), 2, "{robots:?}");
    assert_eq!(robots.iter().filter(|&&n| n == 1).count(), 2, "{robots:?}");
}
