//! End to end: the `rig` command over real scenarios, through the native
//! link, the twin and every output.

use std::path::{Path, PathBuf};

use emergent_hil::cli::main_with;
use emergent_hil::exit;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn scenario(name: &str) -> String {
    root().join("scenarios").join(name).display().to_string()
}

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
        .display()
        .to_string()
}

fn rig(args: &[&str]) -> u8 {
    main_with(
        std::iter::once("rig")
            .chain(args.iter().copied())
            .map(Into::into),
    )
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("emergent-rig-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

#[test]
fn a_short_scenario_runs_and_writes_all_four_outputs() {
    let dir = out_dir("outputs");
    let d = dir.display().to_string();
    assert_eq!(
        rig(&[
            "run",
            &scenario("dock-approach.toml"),
            "--out",
            &d,
            "--duration-s",
            "10",
            "--quiet"
        ]),
        exit::SUCCESS
    );
    for file in ["summary.json", "telemetry.mcap", "report.html", "junit.xml"] {
        let len = std::fs::metadata(dir.join(file))
            .map(|m| m.len())
            .unwrap_or(0);
        assert!(len > 0, "{file} written");
    }
    let s = summary(&dir);
    assert_eq!(s["ticks"], 200);
    assert!(s["real_time_factor"].as_f64().unwrap_or(0.0) > 0.0);
    for key in [
        "scenario",
        "seed",
        "sim_s",
        "wall_s",
        "dock_contacts",
        "charging_s",
        "min_soc",
        "final_soc",
        "collisions",
        "distance_m",
        "brownouts",
        "rescues",
        "state_hash",
        "clamped_inputs",
        "expectations",
        "tick_ns",
    ] {
        assert!(!s[key].is_null(), "summary has {key}");
    }
}

#[test]
fn the_same_seed_twice_gives_the_same_hash_and_summary() {
    let (a, b) = (out_dir("same-a"), out_dir("same-b"));
    for d in [&a, &b] {
        let d = d.display().to_string();
        assert_eq!(
            rig(&[
                "run",
                &scenario("dock-approach.toml"),
                "--out",
                &d,
                "--duration-s",
                "8",
                "--quiet"
            ]),
            exit::SUCCESS
        );
    }
    let strip = |mut v: serde_json::Value| {
        for k in ["wall_s", "real_time_factor", "tick_ns"] {
            v[k] = serde_json::Value::Null;
        }
        v
    };
    let (sa, sb) = (summary(&a), summary(&b));
    assert_eq!(sa["state_hash"], sb["state_hash"]);
    assert_eq!(strip(sa), strip(sb));

    let c = out_dir("same-c");
    let cd = c.display().to_string();
    assert_eq!(
        rig(&[
            "run",
            &scenario("dock-approach.toml"),
            "--out",
            &cd,
            "--duration-s",
            "8",
            "--seed",
            "999",
            "--quiet"
        ]),
        exit::SUCCESS
    );
    assert_ne!(
        summary(&c)["state_hash"],
        summary(&a)["state_hash"],
        "another seed, another run"
    );
}

#[test]
fn a_malformed_scenario_exits_2_and_names_the_line() {
    let err = emergent_hil::scenario::Scenario::load(Path::new(&fixture("malformed.toml")))
        .expect_err("malformed");
    let first = err.to_string();
    assert!(
        first.contains("malformed.toml:5:") && first.contains("run.tick_hz"),
        "{first}"
    );
    assert_eq!(rig(&["check", &fixture("malformed.toml")]), exit::BAD_INPUT);
    assert_eq!(
        rig(&["run", &fixture("malformed.toml"), "--quiet"]),
        exit::BAD_INPUT
    );
    assert_eq!(
        rig(&["check", &fixture("does-not-exist.toml")]),
        exit::BAD_INPUT
    );
    assert_eq!(rig(&["check", &scenario("first-life.toml")]), exit::SUCCESS);
}

#[test]
fn a_failing_expectation_exits_1_and_is_a_junit_failure() {
    let dir = out_dir("failing");
    let d = dir.display().to_string();
    assert_eq!(
        rig(&[
            "run",
            &fixture("failing-expectation.toml"),
            "--out",
            &d,
            "--quiet"
        ]),
        exit::EXPECTATION_FAILED
    );
    let junit = std::fs::read_to_string(dir.join("junit.xml")).expect("junit.xml written");
    assert!(junit.contains("<failure"), "{junit}");
    let s = summary(&dir);
    let failed: Vec<_> = s["expectations"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|e| e["passed"] == false)
        .collect();
    assert_eq!(failed.len(), 1, "{s}");
}

#[test]
fn replay_reproduces_the_actions_exactly_without_any_world() {
    // The replay has no twin at all, so no ground truth exists for the
    // firmware to see: identical actions show it never needed any.
    let dir = out_dir("replay");
    let d = dir.display().to_string();
    assert_eq!(
        rig(&[
            "run",
            &scenario("dock-approach.toml"),
            "--out",
            &d,
            "--duration-s",
            "12",
            "--quiet"
        ]),
        exit::SUCCESS
    );
    let mcap = dir.join("telemetry.mcap").display().to_string();
    assert_eq!(rig(&["replay", &mcap]), exit::SUCCESS);
}

#[test]
fn a_recording_cut_before_its_first_chunk_is_bad_input_for_replay() {
    let dir = out_dir("tamper");
    let d = dir.display().to_string();
    assert_eq!(
        rig(&[
            "run",
            &scenario("dock-approach.toml"),
            "--out",
            &d,
            "--duration-s",
            "4",
            "--quiet"
        ]),
        exit::SUCCESS
    );
    // Four seconds are one chunk; half of it holds no complete tick.
    let path = dir.join("telemetry.mcap");
    let mut bytes = std::fs::read(&path).expect("recording");
    bytes.truncate(bytes.len() / 2);
    let cut = bytes.len();
    std::fs::write(&path, bytes).expect("write");
    let e = emergent_hil::replay::replay(&path).expect_err("nothing to replay");
    let cause = std::error::Error::source(&e).map(ToString::to_string);
    assert!(
        cause
            .as_deref()
            .is_some_and(|c| c.contains(&format!("ends at byte {cut}"))),
        "{e}: {cause:?}"
    );
    assert_eq!(
        rig(&["replay", &path.display().to_string()]),
        exit::BAD_INPUT
    );
}

#[test]
fn a_recording_left_by_a_killed_run_replays_up_to_its_last_complete_chunk() {
    let dir = out_dir("killed-run");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_rig"))
        .args([
            "run",
            &scenario("dock-approach.toml"),
            "--duration-s",
            "3600",
            "--quiet",
        ])
        .arg("--out")
        .arg(&dir)
        .spawn()
        .expect("rig starts");
    let path = dir.join("telemetry.mcap");
    // A chunk is about 1 MiB of messages, a few hundred kB compressed;
    // wait for several, then kill as a power cut or an OOM killer would.
    let size = || std::fs::metadata(&path).map_or(0, |m| m.len());
    let started = std::time::Instant::now();
    while size() < 1_500_000 {
        assert!(
            started.elapsed() < std::time::Duration::from_secs(300),
            "the run wrote only {} bytes",
            size()
        );
        assert!(child.try_wait().expect("poll").is_none(), "the run ended");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().expect("kill -9");
    child.wait().expect("reaped");
    let outcome = emergent_hil::replay::replay(&path).expect("the readable part replays");
    assert!(outcome.identical(), "{outcome}");
    assert_eq!(outcome.ends_early_at, Some(size()));
    assert!(outcome.compared > 100, "{outcome}");
    assert!(outcome.to_string().contains("ends early"), "{outcome}");
    assert_eq!(rig(&["replay", &path.display().to_string()]), exit::SUCCESS);
}

/// The age and the contingencies held of the life saved at `path`.
fn age_and_memory(path: &Path) -> (u32, usize) {
    let blob = std::fs::read(path).expect("life saved");
    let mut o = Box::new(emergent_hil::link::native::NativeOrganism::new());
    let cfg =
        emergent_firmware::board::reference_couplings::reference_config(0).expect("reference");
    o.configure(&cfg).expect("configure");
    emergent_firmware::life_state::restore(&mut *o, &mut &blob[..]).expect("restores");
    (o.age(), o.life().memory.occupied())
}

#[test]
fn a_boot_after_a_brownout_keeps_the_life_forgets_it_or_forgets_only_what_it_learned() {
    // Flat at 8 s, a fresh battery 1 s later, snapshots every second: the
    // board goes dark once, boots, and lives a second more.
    let text = std::fs::read_to_string(scenario("dock-approach.toml")).expect("scenario reads");
    let text = text[..text.find("[[expectations]]").expect("expectations")]
        .replace("snapshot_every_s = 30", "snapshot_every_s = 1")
        .replace(
            "[rescue]\nkind = \"none\"",
            "[rescue]\nkind = \"battery_swap\"\nafter_s = 1",
        )
        + "\n[[perturbations]]\nat_s = 8\naction = \"set_soc\"\nsoc = 0.0\n";
    // The life saved at the end of a run with `ablation`, by `controller`.
    let lived_by = |name: &str, controller: &str, ablation: &str| {
        let dir = out_dir(name);
        let file = dir.join("scenario.toml");
        std::fs::create_dir_all(&dir).expect("out dir");
        let text = text.replace("tick_hz = 20", &format!("tick_hz = 20\n{controller}"));
        std::fs::write(&file, format!("{text}\n[organism.ablations]\n{ablation}\n"))
            .expect("scenario written");
        let life = dir.join("life.bin");
        let _ = std::fs::remove_file(&life);
        let run = dir.join("run");
        let [f, o, l] = [&file, &run, &life].map(|p| p.display().to_string());
        let args = [
            "run",
            &f,
            "--out",
            &o,
            "--duration-s",
            "10",
            "--life",
            &l,
            "--quiet",
        ];
        assert_eq!(rig(&args), exit::SUCCESS, "{name}");
        assert_eq!(summary(&run)["brownouts"], 1, "{name}");
        life
    };
    let lived = |name: &str, ablation: &str| age_and_memory(&lived_by(name, "", ablation));
    let (kept_age, kept_memory) = lived("brownout-remembers", "");
    let (newborn_age, _) = lived("brownout-forgets-all", "forget_at_brownout = true");
    let (body_age, learned_since) = lived(
        "brownout-forgets-learned",
        "forget_learned_at_brownout = true",
    );
    assert!(
        newborn_age < kept_age,
        "a newborn is younger: {newborn_age} against {kept_age}"
    );
    assert_eq!(
        body_age, kept_age,
        "forgetting what it learned keeps the body's age"
    );
    assert!(
        learned_since < kept_memory,
        "only what it learned since the boot: {learned_since} against {kept_memory}"
    );
    // A comparator keeps no life: it has nothing to forget, and its run
    // goes on through the brownout.
    lived_by(
        "brownout-comparator-forgets-learned",
        "controller = \"random-walk\"",
        "forget_learned_at_brownout = true",
    );
}

#[test]
fn a_life_carries_across_two_runs_and_the_second_starts_where_the_first_ended() {
    use emergent_firmware::life_state;
    let life = std::env::temp_dir().join(format!("emergent-rig-{}-life.bin", std::process::id()));
    let _ = std::fs::remove_file(&life);
    let l = life.display().to_string();
    let (a, b) = (out_dir("life-a"), out_dir("life-b"));
    let (ad, bd) = (a.display().to_string(), b.display().to_string());
    assert_eq!(
        rig(&[
            "run",
            &scenario("dock-approach.toml"),
            "--out",
            &ad,
            "--duration-s",
            "5",
            "--life",
            &l,
            "--quiet"
        ]),
        exit::SUCCESS
    );
    let (first_age, first_memory) = age_and_memory(&life);
    assert_eq!(first_age, 100);
    assert!(first_memory > 0);
    assert_eq!(
        rig(&[
            "run",
            &scenario("dock-approach.toml"),
            "--out",
            &bd,
            "--duration-s",
            "5",
            "--life",
            &l,
            "--quiet"
        ]),
        exit::SUCCESS
    );
    let (second_age, second_memory) = age_and_memory(&life);
    assert_eq!(second_age, 200, "the second life went on from the first");
    assert!(second_memory >= first_memory.min(1));
    assert_eq!(rig(&["life", "inspect", &l]), exit::SUCCESS);
    let report = emergent_hil::life::inspect(&life).expect("inspects");
    let mut o = Box::new(emergent_hil::link::native::NativeOrganism::new());
    o.configure(&emergent_firmware::board::reference_couplings::reference_config(0).unwrap())
        .unwrap();
    life_state::restore(&mut *o, &mut &std::fs::read(&life).unwrap()[..]).unwrap();
    let held = o.life().taxis.weights.iter().flatten().flatten();
    let held: Vec<f64> = held
        .filter(|w| w.to_bits() != 0)
        .map(|w| w.to_num())
        .collect();
    assert!(
        !held.is_empty(),
        "ten seconds of life learned some steering"
    );
    let shown: Vec<f64> = report.taxis.iter().map(|w| w.weight).collect();
    assert_eq!(
        shown, held,
        "the inspection shows every learned weight, in order"
    );
    let pairs = ["range_fl−range_fr", "light_l−light_r", "ir_l−ir_r"];
    assert!(
        report
            .taxis
            .iter()
            .all(|w| pairs.contains(&w.pair.as_str()))
    );
    assert_eq!(
        rig(&["replay", &b.join("telemetry.mcap").display().to_string()]),
        exit::SUCCESS,
        "a replay of a run from a saved life needs nothing else"
    );
}

#[test]
fn the_firmware_depends_on_nothing_that_knows_the_world() {
    let manifest =
        std::fs::read_to_string(root().join("firmware/Cargo.toml")).expect("firmware manifest");
    let doc: toml::Table = manifest.parse().expect("valid TOML");
    for table in ["dependencies", "dev-dependencies", "build-dependencies"] {
        if let Some(deps) = doc.get(table).and_then(|d| d.as_table()) {
            for name in deps.keys() {
                assert!(
                    !name.starts_with("emergent-"),
                    "firmware {table} names {name}"
                );
            }
        }
    }
}
