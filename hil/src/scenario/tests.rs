//! Whole-file scenario tests: the shipped scenarios, every error's first
//! line, overrides and the source round trip, the organism configuration.
//!
//! The property suites defend one invariant: `Scenario::parse` never
//! panics, on arbitrary text or on a valid scenario with random damage,
//! and an accepted scenario re-reads from its own `source` as itself.

use std::path::{Path, PathBuf};

use emergent_firmware::fixed_point::Fx;
use emergent_firmware::organism::coupling::{FuelGauge, Transform, Variable};
use proptest::prelude::*;

use super::*;

const MINIMAL: &str = "[run]\nseed = 5\nduration_s = 30\n";

fn parse(text: &str) -> Scenario {
    match Scenario::parse(text, "scenarios/x.toml") {
        Ok(s) => s,
        Err(e) => panic!("should parse: {e} (hint: {:?})", e.hint()),
    }
}

fn error(text: &str) -> ScenarioError {
    match Scenario::parse(text, "scenarios/x.toml") {
        Ok(_) => panic!("should be refused:\n{text}"),
        Err(e) => e,
    }
}

fn with(extra: &str) -> String {
    format!("{MINIMAL}{extra}")
}

fn shipped() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios")
}

#[test]
fn shipped_scenarios_load() {
    for name in ["first-life", "dock-approach", "dark-room"] {
        let path = shipped().join(format!("{name}.toml"));
        let s = match Scenario::load(&path) {
            Ok(s) => s,
            Err(e) => panic!("{name}: {e} (hint: {:?})", e.hint()),
        };
        assert_eq!(s.name, name);
        assert!(!s.expectations.is_empty(), "{name} checks something");
        assert_eq!(
            Scenario::parse(&s.source, "recording").ok(),
            Some(s.clone()),
            "{name}"
        );
        assert!(
            s.config::<16, 5>().is_ok(),
            "{name} fits the reference build"
        );
    }
    let life = Scenario::load(&shipped().join("first-life.toml")).expect("loads");
    assert_eq!(life.run.duration_s, 7200.0);
    assert_eq!(life.run.ticks(), 144_000);
    assert_eq!(life.rescue, RescuePolicy::Caretaker { after_s: 600.0 });
    let dark = Scenario::load(&shipped().join("dark-room.toml")).expect("loads");
    assert!(dark.world.arena.lights.iter().all(|l| !l.on));
}

#[test]
fn a_minimal_scenario_takes_every_default() {
    let s = parse(MINIMAL);
    assert_eq!(s.name, "x", "the file stem");
    assert_eq!(
        s.run,
        RunSpec {
            seed: 5,
            duration_s: 30.0,
            tick_hz: 20,
            physics_hz: 240,
            snapshot_every_s: 60.0,
            controller: crate::comparator::Controller::Organism,
        }
    );
    assert_eq!(s.world.physics.physics_hz, 240.0);
    assert_eq!(s.world.arena, WorldConfig::default().arena);
    assert_eq!(s.body, BodySpec::default());
    assert_eq!(s.organism, OrganismSpec::default());
    assert_eq!(s.rescue, RescuePolicy::None);
    assert!(s.perturbations.is_empty() && s.expectations.is_empty());
    assert_eq!(s.run.substeps_per_tick(), 12);
    assert_eq!(s.run.ticks(), 600);
    assert_eq!(s.run.snapshot_every_ticks(), 1200);
}

#[test]
fn a_tick_rate_out_of_range_names_file_line_column_and_key() {
    let e = error("[run]\nseed = 1\nduration_s = 5\ntick_hz = 40\n");
    assert_eq!(
        e.to_string(),
        "scenarios/x.toml:4:11: run.tick_hz: 40 is outside 15..=30"
    );
    assert_eq!(e.hint(), Some("use a tick_hz between 15 and 30"));
    assert_eq!(e.key(), Some("run.tick_hz"));
}

#[test]
fn a_physics_rate_must_be_a_whole_number_of_substeps() {
    let e = error(&with("physics_hz = 250\n"));
    assert!(
        e.to_string()
            .starts_with("scenarios/x.toml:4:14: run.physics_hz: 250 is not a multiple"),
        "{e}"
    );
    assert_eq!(
        e.hint(),
        Some("use a whole number of substeps per tick, e.g. physics_hz = 240")
    );
}

#[test]
fn a_physics_rate_too_slow_to_hold_a_seated_robot_is_refused_with_the_reason() {
    let e = error(&with("physics_hz = 60\n"));
    assert!(
        e.to_string().contains(
            "run.physics_hz: 60 Hz is below 80 Hz, the lowest rate at which the Reference model \
             keeps a seated robot on the pins"
        ),
        "{e}"
    );
    assert_eq!(
        e.hint(),
        Some("use run.physics_hz = 80 or more (a multiple of tick_hz)")
    );
    // The fast model holds the seat at 60 Hz, and at 80 so does the reference.
    parse(&with(
        "physics_hz = 60\n[world.physics]\nfidelity = \"fast\"\n",
    ));
    parse(&with("physics_hz = 80\n"));
}

#[test]
fn seed_and_duration_are_required() {
    let e = error("[run]\nduration_s = 5\n");
    assert_eq!(e.to_string(), "scenarios/x.toml:1:1: run.seed: missing");
    let e = error("[run]\nseed = 1\n");
    assert!(e.to_string().ends_with("run.duration_s: missing"), "{e}");
    let e = error("[run]\nseed = 1\nduration_s = -3\n");
    assert!(
        e.to_string()
            .contains("run.duration_s: -3 must be a positive"),
        "{e}"
    );
    let e = error("[run]\nseed = -1\nduration_s = 3\n");
    assert_eq!(e.key(), Some("run.seed"));
}

#[test]
fn an_unknown_top_level_key_lists_the_valid_ones() {
    let e = error(&with("[robot]\nmass_kg = 1\n"));
    let text = e.to_string();
    assert!(text.starts_with("scenarios/x.toml:4:"), "{text}");
    assert!(text.contains("unknown field `robot`"), "{text}");
    assert!(
        text.contains("`world`") && text.contains("`expectations`"),
        "{text}"
    );
    assert!(e.hint().is_some());
    assert!(
        std::error::Error::source(&e).is_some(),
        "the TOML error is kept"
    );
}

#[test]
fn an_unknown_world_key_is_refused_with_its_path_and_line() {
    let e = error(&with("[world.arena]\nsize_x_m = 3.0\nsize_z_m = 2.0\n"));
    let text = e.to_string();
    assert!(
        text.starts_with("scenarios/x.toml:6:1: world.arena.size_z_m: unknown field `size_z_m`"),
        "{text}"
    );
    assert!(text.contains("`size_y_m`"), "lists the valid keys: {text}");
}

#[test]
fn a_value_of_the_wrong_type_names_its_key_and_the_type_wanted() {
    let e = error("[run]\nseed = 1\nduration_s = 10\ntick_hz = \"fast\"\n");
    assert_eq!(
        e.to_string(),
        "scenarios/x.toml:4:11: run.tick_hz: invalid type: string \"fast\", expected u32"
    );
    assert!(e.hint().is_some_and(|h| h.contains("numbers unquoted")));
}

#[test]
fn a_syntax_error_names_its_line() {
    let e = error("[run]\nseed = 1\nduration_s = = 5\n");
    assert!(e.to_string().starts_with("scenarios/x.toml:3:"), "{e}");
    assert_eq!(e.key(), Some("(syntax)"));
}

#[test]
fn the_world_is_checked_with_the_twins_own_rules() {
    let e = error(&with("[world.robot]\nchassis_radius_m = -1.0\n"));
    assert!(
        e.to_string()
            .starts_with("scenarios/x.toml:5:20: world.robot.chassis_radius_m:"),
        "{e}"
    );
    let e = error(&with("[world.robot.start]\nx_m = 4.0\n"));
    assert!(e.to_string().contains("world.robot.start"), "{e}");
    let e = error(&with("[world.dock.pose]\nx_m = -9.0\n"));
    assert!(e.to_string().contains("world.dock.pose"), "{e}");
}

#[test]
fn the_physics_rate_is_stated_once_in_run() {
    let s = parse(&with(
        "physics_hz = 480\n[world.physics]\nsolver_iterations = 8\n",
    ));
    assert_eq!(s.world.physics.physics_hz, 480.0);
    assert_eq!(s.world.physics.solver_iterations, 8);
    let e = error(&with("[world.physics]\nphysics_hz = 100.0\n"));
    assert!(
        e.to_string()
            .contains("world.physics.physics_hz: 100 disagrees with run.physics_hz = 240"),
        "{e}"
    );
}

#[test]
fn duplicate_light_ids_are_refused() {
    let e = error(&with(
        "[[world.arena.lights]]\nid = \"lamp\"\n[[world.arena.lights]]\nid = \"lamp\"\n",
    ));
    assert!(
        e.to_string()
            .contains("world.arena.lights[1]: id `lamp` is used twice"),
        "{e}"
    );
}

#[test]
fn parameters_start_from_the_defaults_and_take_overrides() {
    let s = parse(&with(
        "[organism.params]\npersistence = 0.9\nunmatched_decay_factor = 2\n\
         [organism.params.bands]\nenergy = [0.4, 1]\n\
         [organism.params.level_tau_ticks]\nsafety = 30\n",
    ));
    let p = &s.organism.params;
    assert_eq!(p.persistence, Fx::from_num(0.9));
    assert_eq!(p.unmatched_decay_factor, 2);
    assert_eq!(p.bands[0].lo, Fx::from_num(0.4));
    assert_eq!(p.bands[0].hi, Fx::from_num(1));
    assert_eq!(p.level_tau_ticks[2], Fx::from_num(30));
    assert_eq!(
        p.learn,
        emergent_firmware::organism::params::OrganismParams::DEFAULT.learn
    );
}

#[test]
fn an_unknown_parameter_lists_the_valid_keys() {
    let e = error(&with("[organism.params]\npersistance = 0.9\n"));
    let text = e.to_string();
    assert!(
        text.starts_with("scenarios/x.toml:5:15: organism.params.persistance: unknown parameter"),
        "{text}"
    );
    assert!(text.contains("persistence, noise_floor"), "{text}");
    assert!(text.contains("bands, level_tau_ticks"), "{text}");
}

#[test]
fn parameters_out_of_range_and_bad_bands_are_refused() {
    let e = error(&with("[organism.params]\nlearn = 1.5\n"));
    assert!(
        e.to_string()
            .ends_with("organism.params.learn: 1.5 is outside 0..=1"),
        "{e}"
    );
    assert_eq!(e.hint(), Some("use a value between 0 and 1"));
    let e = error(&with("[organism.params.bands]\nenergy = [0.9, 0.1]\n"));
    assert!(e.to_string().contains("is reversed"), "{e}");
    let e = error(&with("[organism.params.bands]\nhunger = [0.1, 0.9]\n"));
    assert!(
        e.to_string()
            .contains("unknown physiology variable `hunger`; valid: energy"),
        "{e}"
    );
    let e = error(&with("[organism.params]\npersistence = \"high\"\n"));
    assert_eq!(e.key(), Some("organism.params.persistence"));
    let e = error(&with(
        "[organism.params]\nnoise_floor = 0.9\nnoise_ceiling = 0.5\n",
    ));
    assert!(e.to_string().contains("is above noise_ceiling"), "{e}");
}

#[test]
fn a_faults_table_reads_as_a_plan_and_bad_rates_are_refused() {
    let s = parse(&with(
        "[faults]\ncorrupt = 0.02\ndrop = 0.01\nbabble_after_host_bytes = 9000\n",
    ));
    let plan = s.faults.expect("a plan");
    assert_eq!((plan.rates.corrupt, plan.rates.drop), (0.02, 0.01));
    assert_eq!(plan.rates.duplicate, 0.0);
    assert_eq!(plan.babble_after_host_bytes, Some(9000));
    assert_eq!(parse(MINIMAL).faults, None);
    let e = error(&with("[faults]\ndrop = 1.5\n"));
    assert!(
        e.to_string()
            .ends_with("faults.drop: 1.5 is not a probability"),
        "{e}"
    );
    let e = error(&with("[faults]\ndelay = 0.1\ndelay_ms = 60000\n"));
    assert_eq!(e.key(), Some("faults.delay_ms"));
    let e = error(&with("[faults]\nflip = 0.1\n"));
    assert!(e.to_string().contains("unknown field `flip`"), "{e}");
}

#[test]
fn a_body_is_chosen_and_ordered_by_channel_name() {
    let s = parse(&with(
        "[body]\nsensors = [\"light_r\", \"battery_mv\", \"battery_ma\"]\nactuators = [\"motor_r\", \"motor_l\"]\n",
    ));
    let names = s.signal_names();
    assert!(names.knows("light_r") && names.knows("action.motor_r"));
    assert!(!names.knows("range_f") && !names.knows("action.led_r"));
    assert_eq!(s.body.sensor_indices(), vec![10, 0, 1]);
    let config = s.config::<16, 5>().expect("fits");
    assert_eq!(config.schema.sensors.len(), 3);
    assert_eq!(config.schema.actuators[0].name.as_str(), "motor_r");
    // Energy reads current (now 2) and voltage (now 1); pain reads current.
    assert_eq!(config.couplings.len(), 2);
    assert!(
        config
            .couplings
            .iter()
            .all(|c| c.channels().all(|ch| ch < 3))
    );
    assert!(matches!(
        config.couplings[0].transform,
        Transform::FuelGauge(FuelGauge {
            current: 2,
            voltage: 1,
            ..
        })
    ));
    assert_eq!(config.couplings[1].target, Variable::Safety);
    let wiring = s.wiring::<16, 5>().expect("fits");
    assert_eq!(wiring.check(&config.schema), Ok(()));
}

#[test]
fn the_whole_reference_body_keeps_the_reference_couplings() {
    let s = parse(MINIMAL);
    let config = s.config::<16, 5>().expect("fits");
    let reference = emergent_firmware::board::reference_couplings::reference_config::<16, 5>(0)
        .expect("reference");
    assert_eq!(config.schema, reference.schema);
    assert_eq!(config.couplings, reference.couplings);
    assert_eq!(config.seed, scenario_stream_seed(5, STREAM_ORGANISM));
    assert_eq!(config.params, s.organism.params);
}

#[test]
fn a_body_too_big_for_the_build_is_refused() {
    let s = parse(MINIMAL);
    let e = s.config::<8, 5>().err().map(|e| e.to_string());
    assert_eq!(
        e.as_deref(),
        Some("scenarios/x.toml: body.sensors: 16 sensor channels do not fit this build (S = 8)")
    );
    let e = s.config::<16, 2>().err().map(|e| e.to_string());
    assert!(e.is_some_and(|e| e.contains("body.actuators: 5 actuator channels")));
}

#[test]
fn unknown_and_repeated_channels_list_the_valid_names() {
    let e = error(&with("[body]\nsensors = [\"battery_mv\", \"sonar\"]\n"));
    let text = e.to_string();
    assert!(text.starts_with("scenarios/x.toml:5:26: body.sensors[1]: unknown channel `sonar`; valid: battery_mv, battery_ma"), "{text}");
    let e = error(&with("[body]\nactuators = [\"motor_l\", \"motor_l\"]\n"));
    assert!(
        e.to_string()
            .contains("body.actuators[1]: channel `motor_l` is listed twice"),
        "{e}"
    );
    let e = error(&with("[body]\nsensors = []\n"));
    assert!(e.to_string().contains("at least one channel"), "{e}");
}

#[test]
fn what_a_boot_after_a_brownout_keeps_is_one_choice() {
    use crate::scenario::AfterBrownout;
    let keeps = |ablations: &str| {
        parse(&with(&format!("[organism.ablations]\n{ablations}")))
            .organism
            .after_brownout
    };
    assert_eq!(keeps(""), AfterBrownout::Remembers);
    assert_eq!(
        keeps("forget_at_brownout = true\n"),
        AfterBrownout::ForgetsAll
    );
    assert_eq!(
        keeps("forget_learned_at_brownout = true\n"),
        AfterBrownout::ForgetsLearned
    );
    let e = error(&with(
        "[organism.ablations]\nforget_at_brownout = true\nforget_learned_at_brownout = true\n",
    ));
    assert!(
        e.to_string().contains(
            "organism.ablations.forget_learned_at_brownout: forget_at_brownout already forgets everything"
        ),
        "{e}"
    );
}

#[test]
fn ablation_channel_lists_become_masks_over_the_resolved_body_order() {
    let s = parse(&with(
        "[body]\nsensors = [\"light_r\", \"battery_mv\", \"mic_level\"]\n\
         [organism.ablations]\nno_noise = true\nmasked_channels = [\"mic_level\"]\n\
         randomised_channels = [\"light_r\", \"battery_mv\"]\n",
    ));
    let a = s.organism.ablations;
    assert!(a.no_noise && !a.flat_drives);
    assert_eq!(a.masked_channels, 0b100);
    assert_eq!(a.randomised_channels, 0b011);
    let e = error(&with(
        "[body]\nsensors = [\"battery_mv\"]\n[organism.ablations]\nmasked_channels = [\"light_r\"]\n",
    ));
    assert!(
        e.to_string().contains("organism.ablations.masked_channels[0]: `light_r` is not a sensor channel of this body; valid: battery_mv"),
        "{e}"
    );
}

#[test]
fn every_rescue_policy_reads_from_its_kind() {
    assert_eq!(
        parse(&with("[rescue]\nkind = \"none\"\n")).rescue,
        RescuePolicy::None
    );
    assert_eq!(
        parse(&with("[rescue]\nkind = \"battery_swap\"\nafter_s = 30\n")).rescue,
        RescuePolicy::BatterySwap { after_s: 30.0 }
    );
    let e = error(&with("[rescue]\nkind = \"angel\"\n"));
    assert!(e.to_string().contains("unknown variant `angel`"), "{e}");
    assert!(e.to_string().contains("caretaker"), "{e}");
    let e = error(&with("[rescue]\nkind = \"caretaker\"\nafter_s = -1\n"));
    assert!(
        e.to_string()
            .contains("rescue.after_s: -1 must be zero or more"),
        "{e}"
    );
}

const PERTURBATIONS: &str = r#"
[[perturbations]]
at_s = 20
action = "remove_obstacle"
id = "box2"

[[perturbations]]
at_s = 5
action = "add_obstacle"
id = "box2"
shape = { shape = "box", size_x_m = 0.1, size_y_m = 0.1, height_m = 0.1 }
pose = { x_m = 0.5, y_m = 0.5, yaw_deg = 0 }

[[perturbations]]
at_s = 10
action = "switch_light"
id = "lamp"
on = false

[[perturbations]]
at_s = 10
action = "set_soc"
soc = 0.2

[[perturbations]]
at_s = 12
action = "move_robot"
x_m = 0.3
y_m = -0.2
yaw_deg = 90

[[perturbations]]
at_s = 1
action = "station_power"
on = false
"#;

#[test]
fn perturbations_are_sorted_by_time_keeping_file_order_for_ties() {
    let s = parse(&with(PERTURBATIONS));
    let times: Vec<f64> = s.perturbations.iter().map(|p| p.at_s).collect();
    assert_eq!(times, [1.0, 5.0, 10.0, 10.0, 12.0, 20.0]);
    assert!(matches!(
        s.perturbations[2].action,
        PerturbationAction::SwitchLight { .. }
    ));
    assert_eq!(
        s.perturbations[3].action,
        PerturbationAction::SetSoc { soc: 0.2 }
    );
    assert!(
        matches!(&s.perturbations[1].action, PerturbationAction::AddObstacle(o) if o.id == "box2")
    );
}

#[test]
fn a_perturbation_naming_a_missing_light_or_obstacle_lists_what_exists() {
    let e = error(&with(
        "[[perturbations]]\nat_s = 1\naction = \"switch_light\"\nid = \"sun\"\non = true\n",
    ));
    assert!(
        e.to_string().starts_with(
            "scenarios/x.toml:7:6: perturbations[0].id: no light `sun`; valid: lamp, window"
        ),
        "{e}"
    );
    let e = error(&with(
        "[[perturbations]]\nat_s = 5\naction = \"remove_obstacle\"\nid = \"bin\"\n\
         [[perturbations]]\nat_s = 9\naction = \"move_obstacle\"\nid = \"bin\"\nx_m = 0\ny_m = 0\nyaw_deg = 0\n",
    ));
    assert!(
        e.to_string()
            .contains("perturbations[1].id: no obstacle `bin` at 9 s; present then: crate"),
        "{e}"
    );
}

#[test]
fn a_perturbation_with_an_unknown_action_or_field_is_refused() {
    let e = error(&with(
        "[[perturbations]]\nat_s = 1\naction = \"earthquake\"\n",
    ));
    assert!(e.to_string().contains("perturbations[0]"), "{e}");
    assert!(
        e.to_string().contains("unknown variant `earthquake`"),
        "{e}"
    );
    assert!(e.hint().is_some_and(|h| h.contains("move_robot, set_soc")));
    let e = error(&with(
        "[[perturbations]]\nat_s = 1\naction = \"set_soc\"\nsoc = 0.5\ncolour = 1\n",
    ));
    assert!(e.to_string().contains("unknown field `colour`"), "{e}");
    let e = error(&with(
        "[[perturbations]]\naction = \"set_soc\"\nsoc = 0.5\n",
    ));
    assert!(
        e.to_string().contains("perturbations[0].at_s: missing"),
        "{e}"
    );
    let e = error(&with(
        "[[perturbations]]\nat_s = 1\naction = \"set_soc\"\nsoc = 1.5\n",
    ));
    assert!(
        e.to_string()
            .contains("perturbations[0].soc: 1.5 is outside 0..=1"),
        "{e}"
    );
    let e = error(&with(
        "[[perturbations]]\nat_s = 1\naction = \"move_robot\"\nx_m = 9\ny_m = 0\nyaw_deg = 0\n",
    ));
    assert!(e.to_string().contains("outside the arena"), "{e}");
    let e = error(&with(
        "[[perturbations]]\nat_s = 1\naction = \"mask_channel\"\nchannel = \"sonar\"\nmasked = true\n",
    ));
    assert!(
        e.to_string().contains("`sonar` is not a sensor channel"),
        "{e}"
    );
}

#[test]
fn expectations_are_parsed_and_checked_against_the_body() {
    let s = parse(&with(
        "[[expectations]]\nname = \"soc\"\nrule = \"always truth.soc >= 0\"\n\
         [[expectations]]\nname = \"volts\"\nrule = \"always battery_mv > 3000\"\n",
    ));
    assert_eq!(s.expectations.len(), 2);
    assert_eq!(
        s.expectations[1].rule.to_string(),
        "always battery_mv > 3000"
    );
}

#[test]
fn an_expectation_may_name_the_robot_it_checks() {
    let robots = "[[world.robots]]\nid = \"a\"\nstart = { x_m = 0.5, y_m = 0.0, yaw_deg = 0.0 }\n\
                  [[world.robots]]\nid = \"b-2\"\nstart = { x_m = 0.0, y_m = 0.5, yaw_deg = 0.0 }\n";
    let s = parse(&with(&format!(
        "{robots}[[expectations]]\nname = \"b charged\"\nrule = \"always robot.b-2.truth.soc >= 0.1 and robot.b-2.truth.soc <= 1\"\n\
         [[expectations]]\nname = \"a rescued little\"\nrule = \"summary.robots.a.rescues <= 3\"\n\
         [[expectations]]\nname = \"all\"\nrule = \"always truth.soc >= 0\"\n"
    )));
    let [b, a, all] = &s.expectations[..] else {
        panic!("three expectations");
    };
    assert_eq!(b.robot.as_deref(), Some("b-2"));
    assert_eq!(
        b.rule.to_string(),
        "always truth.soc >= 0.1 and truth.soc <= 1"
    );
    assert_eq!(a.robot.as_deref(), Some("a"));
    assert_eq!(s.summary_fields(), ["rescues"]);
    assert_eq!(all.robot, None);
    assert!(all.checks("a") && all.checks("b-2") && a.checks("a") && !a.checks("b-2"));

    let e = error(&with(&format!(
        "{robots}[[expectations]]\nname = \"two\"\nrule = \"always robot.a.truth.soc >= robot.b-2.truth.soc\"\n"
    )));
    assert!(e.to_string().contains("names robots a, b-2"), "{e}");
    let e = error(&with(&format!(
        "{robots}[[expectations]]\nname = \"who\"\nrule = \"always robot.c.truth.soc >= 0\"\n"
    )));
    assert!(e.to_string().contains("robot `c`"), "{e}");
    let e = error(&with(
        "[[expectations]]\nname = \"alone\"\nrule = \"always robot.r2.truth.soc >= 0\"\n",
    ));
    assert!(e.to_string().contains("robots: robot"), "{e}");
}

#[test]
fn a_perturbation_of_a_robot_may_name_it_and_one_of_the_world_may_not() {
    let robots = "[[world.robots]]\nid = \"a\"\nstart = { x_m = 0.5, y_m = 0.0, yaw_deg = 0.0 }\n\
                  [[world.robots]]\nid = \"b\"\nstart = { x_m = 0.0, y_m = 0.5, yaw_deg = 0.0 }\n";
    let s = parse(&with(&format!(
        "{robots}[[perturbations]]\nat_s = 1\naction = \"set_soc\"\nsoc = 0.2\nrobot = \"b\"\n\
         [[perturbations]]\nat_s = 2\naction = \"set_soc\"\nsoc = 0.3\n"
    )));
    assert_eq!(s.perturbations[0].robot.as_deref(), Some("b"));
    assert_eq!(s.perturbations[1].robot, None);
    let e = error(&with(&format!(
        "{robots}[[perturbations]]\nat_s = 1\naction = \"station_power\"\non = false\nrobot = \"b\"\n"
    )));
    assert!(e.to_string().contains("acts on the world"), "{e}");
    let e = error(&with(&format!(
        "{robots}[[perturbations]]\nat_s = 1\naction = \"set_soc\"\nsoc = 0.2\nrobot = \"z\"\n"
    )));
    assert!(e.to_string().contains("no robot `z`; robots: a, b"), "{e}");
}

#[test]
fn a_bad_rule_names_its_expectation_and_the_position_in_the_rule() {
    let e = error(&with(
        "[[expectations]]\nname = \"soc sane\"\nrule = \"always truth.soc 0.5\"\n",
    ));
    assert_eq!(
        e.to_string(),
        "scenarios/x.toml:6:26: expectations[0].rule: expectation \"soc sane\": at byte 17 of the rule: \
         expected an operator (<, <=, >, >=, ==, !=) after `truth.soc`, found the number 0.5"
    );
    assert!(e.hint().is_some_and(|h| h.contains("held for")));
    assert!(std::error::Error::source(&e).is_some());
}

#[test]
fn a_rule_on_an_unknown_signal_lists_the_valid_ones() {
    let e = error(&with(
        "[body]\nsensors = [\"battery_mv\"]\n[[expectations]]\nname = \"r\"\nrule = \"always range_f > 10\"\n",
    ));
    let text = e.to_string();
    assert!(
        text.contains(
            "expectation \"r\": unknown signal `range_f`; valid: battery_mv, action.motor_l"
        ),
        "{text}"
    );
}

#[test]
fn expectation_names_must_be_present_and_unique() {
    let e = error(&with(
        "[[expectations]]\nname = \"a\"\nrule = \"always fuzz >= 0\"\n[[expectations]]\nname = \"a\"\nrule = \"always fuzz >= 0\"\n",
    ));
    assert!(
        e.to_string()
            .contains("expectations[1].name: the name \"a\" is used twice"),
        "{e}"
    );
    let e = error(&with("[[expectations]]\nrule = \"always fuzz >= 0\"\n"));
    assert!(e.to_string().contains("missing field `name`"), "{e}");
}

#[test]
fn the_source_re_reads_as_the_same_scenario() {
    let s = parse(&with(PERTURBATIONS));
    assert!(
        s.source.contains("name = \"x\""),
        "the default name is made explicit"
    );
    let again = Scenario::parse(&s.source, "elsewhere/recording.toml").expect("re-reads");
    assert_eq!(again, s);
    assert_eq!(again.name, "x");
}

#[test]
fn overrides_change_seed_and_duration_and_the_source_follows() {
    let s = parse(MINIMAL)
        .with_overrides(Some(99), Some(120.0))
        .expect("valid");
    assert_eq!((s.run.seed, s.run.duration_s), (99, 120.0));
    let again = Scenario::parse(&s.source, "r").expect("re-reads");
    assert_eq!(again, s);
    let same = parse(MINIMAL).with_overrides(None, None).expect("valid");
    assert_eq!(same, parse(MINIMAL));
}

#[test]
fn overrides_out_of_range_are_refused_with_a_hint_naming_the_flag() {
    let e = parse(MINIMAL).with_overrides(Some(u64::MAX), None).err();
    assert!(e.as_ref().is_some_and(|e| e.key() == Some("run.seed")));
    assert!(
        e.as_ref()
            .and_then(|e| e.hint())
            .is_some_and(|h| h.contains("--seed"))
    );
    let e = parse(MINIMAL).with_overrides(None, Some(0.0)).err();
    assert!(e.is_some_and(|e| e.hint().is_some_and(|h| h.contains("--duration"))));
    let e = parse(MINIMAL).with_overrides(None, Some(f64::NAN)).err();
    assert!(e.is_some());
}

#[test]
fn an_unreadable_file_is_an_io_error_naming_the_path() {
    let e = Scenario::load(Path::new("/nonexistent/none.toml")).err();
    assert!(matches!(&e, Some(ScenarioError::Io { .. })));
    assert_eq!(
        e.map(|e| e.to_string()).as_deref(),
        Some("/nonexistent/none.toml: cannot read the scenario file")
    );
}

#[test]
fn an_endless_file_is_refused_at_the_size_cap_with_the_reason() {
    let e = Scenario::load(Path::new("/dev/zero")).expect_err("refused");
    let ScenarioError::Io { source, .. } = &e else {
        panic!("{e:?}")
    };
    assert!(source.to_string().contains("larger than"), "{source}");
}

#[test]
fn a_name_is_checked_before_it_reaches_file_names() {
    let e = error("[run]\nname = \"../up\"\nseed = 1\nduration_s = 1\n");
    assert!(e.to_string().contains("run.name"), "{e}");
}

fn first_life() -> String {
    std::fs::read_to_string(shipped().join("first-life.toml")).unwrap_or_default()
}

/// A valid scenario with one random edit: a cut, an insertion or a swap
/// of a value for a hostile one.
fn damaged() -> impl Strategy<Value = String> {
    let text = format!("{}{}", first_life(), PERTURBATIONS);
    let len = text.len();
    let hostile = prop::sample::select(vec![
        "",
        "=",
        "[",
        "]]",
        "\"",
        "nan",
        "-inf",
        "1e309",
        "-1",
        "0",
        "99999999999999999999",
        "[[perturbations]]\n",
        "[run]\n",
        "{",
        "\n",
        "é",
        "\u{0}",
        "true",
        "[0.1, 0.2]",
        "\"always\"",
        "tick_hz = 0\n",
        "at_s = nan\n",
    ]);
    (0..=len, 0usize..40, hostile, prop::bool::ANY).prop_map(move |(at, cut, ins, cut_first)| {
        let mut start = at.min(text.len());
        while !text.is_char_boundary(start) {
            start -= 1;
        }
        let mut end = (start + if cut_first { cut } else { 0 }).min(text.len());
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        format!("{}{}{}", &text[..start], ins, &text[end..])
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn parse_never_panics_on_arbitrary_text(text in "\\PC{0,200}") {
        let _ = Scenario::parse(&text, "fuzz.toml");
    }

    #[test]
    fn parse_never_panics_on_toml_shaped_noise(
        lines in prop::collection::vec(
            ("[a-z_.\\[\\]]{1,24}", "(-?[0-9]{1,6}(\\.[0-9]{1,3})?|\"[a-z_ .<>=0-9]{0,30}\"|true|\\[\\])"),
            0..12,
        )
    ) {
        let text: String = lines.iter().map(|(k, v)| format!("{k} = {v}\n")).collect();
        let _ = Scenario::parse(&format!("{MINIMAL}{text}"), "fuzz.toml");
    }

    #[test]
    fn parse_never_panics_on_a_damaged_valid_scenario(text in damaged()) {
        if let Ok(s) = Scenario::parse(&text, "fuzz.toml") {
            // Whatever it accepts, it re-reads from its own source.
            prop_assert_eq!(Scenario::parse(&s.source, "again.toml").ok(), Some(s));
        }
    }

    #[test]
    fn overrides_round_trip_through_the_source(seed in 0..=run::MAX_SEED, duration_s in 0.05f64..1.0e6) {
        let s = parse(MINIMAL).with_overrides(Some(seed), Some(duration_s));
        prop_assert!(s.is_ok());
        if let Ok(s) = s {
            prop_assert_eq!(s.run.seed, seed);
            prop_assert_eq!(s.run.duration_s, duration_s);
            prop_assert_eq!(Scenario::parse(&s.source, "r").ok(), Some(s));
        }
    }
}

#[test]
fn the_module_doc_example_is_a_valid_scenario() {
    let doc: String = include_str!("mod.rs")
        .lines()
        .filter_map(|l| l.strip_prefix("//!"))
        .map(|l| l.strip_prefix(' ').unwrap_or(l))
        .skip_while(|l| *l != "```toml")
        .skip(1)
        .take_while(|l| *l != "```")
        .map(|l| format!("{l}\n"))
        .collect();
    let s = parse(&doc);
    assert_eq!(s.name, "short");
    assert_eq!(s.organism.ablations.masked_channels, 1 << 4);
    assert_eq!(s.perturbations.len(), 1);
}

#[test]
fn a_perturbation_added_to_a_schedule_goes_where_a_scenario_would_put_it() {
    use super::perturbation::Schedule;
    let at = |at_s: f64, soc: f32| Perturbation {
        robot: None,
        at_s,
        action: PerturbationAction::SetSoc { soc },
    };
    let mut s = Schedule::new(&[at(1.0, 0.1), at(2.0, 0.2), at(3.0, 0.3)]);
    assert_eq!(s.due(1.5), Some(at(1.0, 0.1)));
    assert_eq!(s.due(1.5), None, "2 s is not due at 1.5 s");
    // After those due at the same time (file order among equals), before
    // later ones, and never before what was already applied.
    s.add(at(2.0, 0.9));
    s.add(at(0.5, 0.8));
    let rest: Vec<_> = std::iter::from_fn(|| s.due(10.0)).collect();
    assert_eq!(
        rest,
        [at(0.5, 0.8), at(2.0, 0.2), at(2.0, 0.9), at(3.0, 0.3)]
    );
}
