//! The observer-side comparators, through the twin: the axis docker docks
//! and charges, the random walk is its seed's and nothing else's, and a
//! body without a channel they need is refused by name.

use std::path::{Path, PathBuf};

use emergent_hil::body_adapter::{ACTUATORS, BodyAdapter, SENSORS};
use emergent_hil::comparator::{Controller, comparator_link};
use emergent_hil::link::{Boot, Link, LinkError};
use emergent_hil::lockstep::{self, Outputs, RunOptions, Watch};
use emergent_hil::progress::Progress;
use emergent_hil::record::Summary;
use emergent_hil::scenario::{Scenario, scenario_stream_seed};
use emergent_twin::world::{GroundTruth, PlanarPose, World};

fn first_life() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/first-life.toml");
    Scenario::load(&path).expect("first-life parses")
}

fn link(controller: Controller, seed: u64) -> Box<dyn Link> {
    comparator_link(controller, seed).expect("a comparator")
}

/// The twin and the body adapter around a comparator, as the lockstep loop
/// wires them, with ground truth at hand for the assertions.
struct Bench {
    world: World,
    adapter: BodyAdapter,
    link: Box<dyn Link>,
    substeps: u32,
    tick: u32,
}

impl Bench {
    fn new(scenario: &Scenario, controller: Controller, seed: u64) -> Self {
        let config = scenario.config::<SENSORS, ACTUATORS>().expect("body fits");
        let wiring = scenario.wiring::<SENSORS, ACTUATORS>().expect("wiring");
        let world =
            World::new(scenario.world.clone(), scenario_stream_seed(seed, "twin")).expect("world");
        let adapter = BodyAdapter::new(world.channels(), &config.schema, &wiring).expect("adapter");
        let mut link = link(controller, seed);
        let boot = link.configure(&config).expect("configures");
        assert_eq!(
            boot,
            Boot {
                restored: false,
                age_ticks: 0
            }
        );
        Self {
            world,
            adapter,
            link,
            substeps: scenario.run.physics_hz / scenario.run.tick_hz,
            tick: 0,
        }
    }

    /// One tick; the actuator counts the link answered.
    fn step(&mut self) -> [i16; ACTUATORS] {
        let _ = self.world.step(self.substeps);
        let physical = self.world.sense().clone();
        self.adapter.present(&physical);
        let frame = self.adapter.sample(self.tick);
        let answer = self.link.tick(&frame).expect("ticks");
        assert_eq!(answer.introspection, None);
        assert_eq!(answer.action.tick, self.tick);
        self.world
            .set_actuators(self.adapter.actuate(&answer.action))
            .expect("actuates");
        self.tick += 1;
        answer.action.counts
    }

    fn truth(&self) -> GroundTruth {
        self.world.ground_truth()
    }
}

fn scenario_at(pose: PlanarPose, soc: f32) -> Scenario {
    let mut s = first_life();
    s.world.robot.start = pose;
    s.world.power.initial_soc = soc;
    s
}

#[test]
fn the_axis_docker_in_front_of_the_dock_at_low_charge_docks_and_charges() {
    // 60 cm in front of the dock's mouth, facing it, at 15 % charge.
    let scenario = scenario_at(PlanarPose::new(-0.6, 0.1, 170.0), 0.15);
    let mut bench = Bench::new(&scenario, Controller::AxisDocker, 1);
    let tick_hz = scenario.run.tick_hz;
    let mut contact_at = None;
    let mut charging_ticks = 0;
    // Ticks of charge current in a row: once it flows the docker stops,
    // ramping down at the motors' rate limit.
    let mut charging_run = 0;
    for _ in 0..60 * tick_hz {
        let counts = bench.step();
        let t = bench.truth();
        if t.circuit_closed {
            contact_at.get_or_insert(bench.tick);
        }
        if t.charge_current_a > 0.1 {
            charging_ticks += 1;
            charging_run += 1;
        } else {
            charging_run = 0;
        }
        if charging_run > 10 {
            assert_eq!(counts[..2], [0, 0], "motors off while charging");
        }
    }
    let contact_at = contact_at.expect("made electrical contact");
    assert!(
        contact_at < 30 * tick_hz,
        "contact after {contact_at} ticks"
    );
    assert!(
        charging_ticks > 20 * tick_hz,
        "charged only {charging_ticks} ticks"
    );
}

#[test]
fn counts_stay_in_the_envelope_and_rate_limit_and_leds_stay_dark() {
    let scenario = first_life();
    let schema = scenario
        .config::<SENSORS, ACTUATORS>()
        .expect("body fits")
        .schema;
    for controller in [Controller::AxisDocker, Controller::RandomWalk] {
        let mut bench = Bench::new(&scenario, controller, 3);
        let mut last = [0i16; ACTUATORS];
        for _ in 0..400 {
            let counts = bench.step();
            for (i, c) in schema.actuators.iter().enumerate() {
                let n = counts[i];
                assert!(
                    (c.min.max(c.safe_min)..=c.max.min(c.safe_max)).contains(&n),
                    "{controller:?} `{}` = {n}",
                    c.name
                );
                assert!((n - last[i]).abs() <= c.rate_limit, "{controller:?} rate");
            }
            assert_eq!(counts[2..], [0, 0, 0], "LEDs dark");
            last = counts;
        }
    }
}

#[test]
fn a_brownout_resets_the_controller_and_boots_it_fresh() {
    let scenario = first_life();
    let config = scenario.config::<SENSORS, ACTUATORS>().expect("body fits");
    for controller in [Controller::AxisDocker, Controller::RandomWalk] {
        let mut l = link(controller, 5);
        let frame = emergent_firmware::frame::SensorFrame::<SENSORS>::zeroed(0);
        assert!(matches!(l.tick(&frame), Err(LinkError::NotRunning)));
        l.configure(&config).expect("configures");
        l.tick(&frame).expect("ticks");
        l.power_off();
        assert!(matches!(l.tick(&frame), Err(LinkError::NotRunning)));
        let boot = l.power_on().expect("boots");
        assert_eq!(
            boot,
            Boot {
                restored: false,
                age_ticks: 0
            }
        );
        let first = l.tick(&frame).expect("ticks after the boot");
        let rate = config.schema.actuators[0].rate_limit;
        assert!(
            first.action.counts.iter().all(|c| c.abs() <= rate),
            "from rest: {:?}",
            first.action.counts
        );
        assert_eq!(l.life_state().expect("no life"), Vec::<u8>::new());
        l.restore_life(b"any organism's life").expect("ignored");
    }
}

#[test]
fn a_body_without_a_needed_channel_is_refused_by_name() {
    let config = first_life()
        .config::<SENSORS, ACTUATORS>()
        .expect("body fits");
    let renamed = |sensor: Option<&str>, actuator: Option<&str>| {
        let mut c = config.clone();
        for s in c.schema.sensors.iter_mut() {
            if Some(s.name.as_str()) == sensor {
                s.name = "unnamed".try_into().expect("fits");
            }
        }
        for a in c.schema.actuators.iter_mut() {
            if Some(a.name.as_str()) == actuator {
                a.name = "unnamed".try_into().expect("fits");
            }
        }
        c
    };
    let cases = [
        (
            Controller::AxisDocker,
            renamed(Some("battery_mv"), None),
            "battery_mv",
        ),
        (
            Controller::AxisDocker,
            renamed(Some("rf_rssi"), None),
            "rf_rssi",
        ),
        (
            Controller::RandomWalk,
            renamed(Some("bump_front"), None),
            "bump_front",
        ),
        (
            Controller::RandomWalk,
            renamed(None, Some("motor_r")),
            "motor_r",
        ),
    ];
    for (controller, config, name) in cases {
        let err = link(controller, 1)
            .configure(&config)
            .expect_err("a channel is missing");
        assert!(err.is_bad_input(), "{err}");
        assert!(err.to_string().contains(&format!("`{name}`")), "{err}");
    }
    // The random walk needs nothing the docker reads.
    link(Controller::RandomWalk, 1)
        .configure(&renamed(Some("battery_mv"), None))
        .expect("the random walk reads only the bumper");
}

fn out_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("emergent-comparator-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A full lockstep run of `scenario` driven by `controller`.
fn run(scenario: &Scenario, controller: Controller, seed: u64, name: &str) -> Summary {
    let mut s = scenario.clone();
    s.run.seed = seed;
    let options = RunOptions {
        out_dir: out_dir(name),
        outputs: Outputs::SummaryOnly,
        life: None,
        progress: Progress::Hidden,
        backend: "native".into(),
        watch: Watch::default(),
    };
    let mut l = link(controller, seed);
    let outcome = lockstep::run(&s, &mut *l, &options).expect("runs");
    let _ = std::fs::remove_dir_all(&options.out_dir);
    outcome.summary
}

#[test]
fn the_random_walk_is_its_seeds_and_differs_between_seeds() {
    let mut scenario = first_life();
    scenario.run.duration_s = 30.0;
    let a = run(&scenario, Controller::RandomWalk, 7, "walk-a");
    let b = run(&scenario, Controller::RandomWalk, 7, "walk-b");
    let c = run(&scenario, Controller::RandomWalk, 8, "walk-c");
    assert_eq!(a.state_hash, b.state_hash);
    assert_eq!(a.distance_m, b.distance_m);
    assert_ne!(a.state_hash, c.state_hash, "another seed, another walk");
    assert!(a.distance_m > 1.0, "it walks: {} m", a.distance_m);
}

/// Docking over first-life's two hours, caretaker rescue, for a few
/// seeds. A measurement, not a check: `cargo test -p emergent-hil --test
/// comparators -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement of minutes; run it by name"]
fn measure_docking_over_first_life() {
    let scenario = first_life();
    for controller in [Controller::AxisDocker, Controller::RandomWalk] {
        for seed in 1..=6 {
            let s = run(&scenario, controller, seed, "measure");
            println!(
                "{} seed {seed}: contacts {} charging {:.0} s min soc {:.2} final soc {:.2} brownouts {} rescues {} collisions {} distance {:.0} m",
                controller.name(),
                s.dock_contacts,
                s.charging_s,
                s.min_soc,
                s.final_soc,
                s.brownouts,
                s.rescues,
                s.collisions,
                s.distance_m
            );
        }
    }
}
