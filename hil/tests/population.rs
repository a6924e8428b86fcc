//! Several organisms in one run: each through its own firmware link, in
//! one shared twin. A population of one is the run of one; a population
//! is deterministic; and a robot's backend does not change what it does.

use std::path::{Path, PathBuf};

use emergent_hil::backend::{Backend, open_link};
use emergent_hil::error::RigError;
use emergent_hil::link::Link;
use emergent_hil::lockstep::{self, Outputs, PopulationOutcome, RunOptions, Watch};
use emergent_hil::progress::Progress;
use emergent_hil::record::PopulationSummary;
use emergent_hil::scenario::Scenario;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn out_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("emergent-population-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn options(dir: &Path, outputs: Outputs) -> RunOptions {
    RunOptions {
        out_dir: dir.to_path_buf(),
        outputs,
        life: None,
        progress: Progress::Hidden,
        backend: "native".into(),
        watch: Watch::default(),
    }
}

/// `name` from `scenarios/`, cut to `duration_s`, with `extra` TOML added.
fn scenario(name: &str, duration_s: f64, extra: &str) -> Scenario {
    let path = root().join("scenarios").join(name);
    let text = std::fs::read_to_string(&path).expect("scenario reads") + extra;
    Scenario::parse(&text, &path.display().to_string())
        .and_then(|s| s.with_overrides(None, Some(duration_s)))
        .expect("scenario parses")
}

/// Runs `scenario` with a link per robot on `backends` (in robot order).
fn run_with(
    scenario: &Scenario,
    backends: &[Backend],
    options: &RunOptions,
) -> Result<PopulationOutcome, RigError> {
    let mut opened: Vec<_> = backends
        .iter()
        .map(|b| open_link(scenario, b, None).expect("link opens"))
        .collect();
    let links: Vec<&mut dyn Link> = opened
        .iter_mut()
        .map(|o| &mut *o.link as &mut dyn Link)
        .collect();
    lockstep::run_population(scenario, links, options)
}

/// [`run_with`] every output into `dir`, which must run.
fn run(scenario: &Scenario, backends: &[Backend], dir: &Path) -> PopulationOutcome {
    run_with(scenario, backends, &options(dir, Outputs::All)).expect("runs")
}

#[test]
fn a_population_of_one_is_the_run_of_one() {
    let alone = scenario("first-life.toml", 120.0, "");
    let start = alone.world.robot.start;
    let placed = scenario(
        "first-life.toml",
        120.0,
        &format!(
            "\n[[world.robots]]\nid = \"solo\"\nstart = {{ x_m = {}, y_m = {}, yaw_deg = {} }}\n",
            start.x_m, start.y_m, start.yaw_deg
        ),
    );
    let dir = out_dir("alone");
    let mut link = open_link(&alone, &Backend::Native, None).expect("link");
    let one = lockstep::run(
        &alone,
        &mut *link.link,
        &options(&dir, Outputs::SummaryOnly),
    )
    .expect("runs");
    let population = run(&placed, &[Backend::Native], &out_dir("placed"));
    let (id, solo) = &population.robots[0];
    assert_eq!(id, "solo");
    assert_eq!(solo.summary.state_hash, one.summary.state_hash);
    assert_eq!(solo.summary.distance_m, one.summary.distance_m);
    assert_eq!(solo.summary.dock_contacts, one.summary.dock_contacts);
}

#[test]
fn two_lives_share_one_world_deterministically_with_a_folder_each() {
    let two = scenario("two-lives.toml", 120.0, "");
    let (a, b) = (out_dir("two-a"), out_dir("two-b"));
    let first = run(&two, &[Backend::Native, Backend::Native], &a);
    let again = run(&two, &[Backend::Native, Backend::Native], &b);
    let ids: Vec<&str> = first.robots.iter().map(|(id, _)| id.as_str()).collect();
    assert_eq!(ids, ["first", "second"]);
    for id in ids {
        for file in ["summary.json", "telemetry.mcap", "report.html", "junit.xml"] {
            assert!(a.join(id).join(file).is_file(), "{id}/{file}");
        }
    }
    let read = |dir: &Path| -> PopulationSummary {
        let text = std::fs::read_to_string(dir.join("population.json")).expect("population.json");
        serde_json::from_str(&text).expect("population.json reads back")
    };
    let (p, q) = (read(&a), read(&b));
    assert_eq!(p, q, "the same population twice");
    assert_eq!(Some(&p), first.population.as_ref());
    // Two organisms, two lives: their own streams, their own paths.
    let [(_, x), (_, y)] = &first.robots[..] else {
        panic!("two robots");
    };
    assert_ne!(x.summary.distance_m, y.summary.distance_m);
    assert_eq!(x.summary.state_hash, p.state_hash, "one run, one hash");
    assert_eq!(p.robots.len(), 2);
    assert!(again.passed());
}

#[test]
fn one_robot_on_the_board_emulator_beside_a_native_one_is_both_native() {
    let two = scenario("two-lives.toml", 30.0, "");
    let native = run(&two, &[Backend::Native, Backend::Native], &out_dir("nn"));
    let mixed = run(&two, &[Backend::BoardEmu, Backend::Native], &out_dir("en"));
    for ((id, n), (_, m)) in native.robots.iter().zip(&mixed.robots) {
        assert_eq!(n.summary.state_hash, m.summary.state_hash, "{id}");
        assert_eq!(n.summary.distance_m, m.summary.distance_m, "{id}");
    }
    assert!(
        mixed.robots[0].1.summary.serial.is_some(),
        "over a serial line"
    );
}

#[test]
fn a_population_refuses_a_single_robot_run_and_too_few_links() {
    let two = scenario("two-lives.toml", 5.0, "");
    let mut link = open_link(&two, &Backend::Native, None).expect("link");
    let err = lockstep::run(
        &two,
        &mut *link.link,
        &options(&out_dir("one"), Outputs::SummaryOnly),
    )
    .expect_err("a population is not a run of one");
    assert!(err.to_string().contains("[[world.robots]]"), "{err}");

    let err = run_with(
        &two,
        &[Backend::Native],
        &options(&out_dir("short"), Outputs::SummaryOnly),
    )
    .expect_err("one link for two robots");
    assert!(err.to_string().contains("2 robots but 1"), "{err}");
}

#[test]
fn an_expectation_that_names_a_robot_checks_that_robot_alone() {
    let two = scenario(
        "two-lives.toml",
        10.0,
        "\n[[expectations]]\nname = \"second flies\"\nrule = \"eventually robot.second.truth.x_m > 100 within [0, 10]\"\n",
    );
    let outcome = run(&two, &[Backend::Native, Backend::Native], &out_dir("named"));
    let verdict = |k: usize| {
        outcome.robots[k]
            .1
            .summary
            .expectations
            .iter()
            .find(|e| e.name == "second flies")
            .map(|e| e.passed)
    };
    assert_eq!(verdict(0), None, "the first robot's run is not checked");
    assert_eq!(verdict(1), Some(false), "the second's is, and fails");
    let count = |k: usize| outcome.robots[k].1.summary.expectations.len();
    assert_eq!(
        count(0) + 1,
        count(1),
        "every other expectation checks both"
    );
    assert!(!outcome.passed());
}

#[test]
fn a_perturbation_that_names_a_robot_acts_on_that_robot() {
    let two = scenario(
        "two-lives.toml",
        5.0,
        "\n[[perturbations]]\nat_s = 1\naction = \"set_soc\"\nsoc = 0.05\nrobot = \"second\"\n",
    );
    let outcome = run(
        &two,
        &[Backend::Native, Backend::Native],
        &out_dir("perturbed"),
    );
    let min_soc = |k: usize| outcome.robots[k].1.summary.min_soc;
    assert!(
        min_soc(0) > 0.3,
        "the first robot keeps its charge: {}",
        min_soc(0)
    );
    assert!(
        min_soc(1) < 0.06,
        "the second's was drained: {}",
        min_soc(1)
    );
}

#[test]
fn a_population_keeps_a_life_per_robot_in_its_life_folder() {
    let two = scenario("two-lives.toml", 20.0, "");
    let lives = out_dir("lives");
    let with_lives = |dir: &Path| {
        let mut options = options(dir, Outputs::SummaryOnly);
        options.life = Some(lives.clone());
        run_with(&two, &[Backend::Native, Backend::Native], &options).expect("runs")
    };
    let newborn = with_lives(&out_dir("lives-1"));
    let (first, second) = (lives.join("first.bin"), lives.join("second.bin"));
    let blob = |p: &Path| std::fs::read(p).expect("a life per robot");
    let (a, b) = (blob(&first), blob(&second));
    assert_ne!(a, b, "two lives, not one");
    let again = with_lives(&out_dir("lives-2"));
    assert_ne!(
        again.robots[0].1.summary.state_hash, newborn.robots[0].1.summary.state_hash,
        "the second run starts from the lives the first saved"
    );
    assert_ne!(blob(&first), a, "and saves them on");
}
