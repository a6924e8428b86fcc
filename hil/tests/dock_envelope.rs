//! `rig dock-envelope`: capture envelopes measured in the twin, and the
//! command's outputs and refusals.

use std::path::{Path, PathBuf};

use emergent_hil::cli::main_with;
use emergent_hil::envelope::{self, Axis, DockDesign, Envelope, Outcome};
use emergent_hil::exit;
use indicatif::ProgressBar;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn shipped(name: &str) -> DockDesign {
    match envelope::load(&root().join("docks").join(name)) {
        Ok(d) => d,
        Err(e) => panic!("{name}: {e}"),
    }
}

/// `d` on a coarser grid: `offsets` across ±`offset_m`, `headings` across
/// ±`yaw_deg`.
fn coarse(
    mut d: DockDesign,
    (offset_m, offsets): (f32, u32),
    (yaw_deg, headings): (f32, u32),
) -> DockDesign {
    d.grid.offset_m = Axis {
        from: -offset_m,
        to: offset_m,
        count: offsets,
    };
    d.grid.yaw_deg = Axis {
        from: -yaw_deg,
        to: yaw_deg,
        count: headings,
    };
    d
}

/// A grid small enough for the dev profile: 5 offsets across both mouths'
/// edges × 3 headings at one speed.
fn small_grid(d: DockDesign) -> DockDesign {
    let mut d = coarse(d, (0.2, 5), (30.0, 3));
    d.grid.speeds_m_s = vec![0.2];
    d
}

fn measure(designs: &[&DockDesign], jobs: usize) -> Vec<Envelope> {
    match envelope::measure(designs, jobs, &ProgressBar::hidden()) {
        Ok(e) => e,
        Err(e) => panic!("measure: {e}"),
    }
}

fn rig(args: &[&str]) -> u8 {
    main_with(
        std::iter::once("rig")
            .chain(args.iter().copied())
            .map(Into::into),
    )
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("emergent-envelope-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    if let Err(e) = std::fs::create_dir_all(&dir) {
        panic!("{}: {e}", dir.display());
    }
    dir
}

#[test]
fn a_narrower_mouth_gives_a_smaller_capture_area() {
    // Law: a funnel turns a straight approach into the pocket only if the
    // body meets a funnel wall, not the dock's front face: narrowing the
    // mouth (same throat and wall angle) shortens the walls and loses the
    // wide approaches, while the ones it keeps still dock.
    let wide = small_grid(shipped("default.toml"));
    let narrow = small_grid(shipped("narrow-mouth.toml"));
    assert!(narrow.dock.mouth_width_m < wide.dock.mouth_width_m);
    let measured = measure(&[&wide, &narrow], 2);
    let (w, n) = (&measured[0], &measured[1]);
    let (fw, fn_) = (w.capture_fraction(None), n.capture_fraction(None));
    assert!(
        fn_ < fw,
        "narrow {fn_:.3} not below default {fw:.3}:\n{}",
        envelope::output::runs_csv(&measured)
    );
    assert!(fn_ > 0.0, "the narrow dock captures nothing");
    // Head-on through the centre docks in both, and the magnet keeps the
    // robot there once its motors stop.
    for e in &measured {
        let centre = e
            .results
            .iter()
            .find(|r| r.approach.offset_m == 0.0 && r.approach.yaw_deg == 0.0);
        assert_eq!(
            centre.map(|r| (r.outcome, r.held)),
            Some((Outcome::Captured, true)),
            "{}",
            e.design.name
        );
    }
}

#[test]
fn a_captured_robot_is_held_at_rest_only_where_the_dock_holds_it() {
    // Law: springs only push: without the magnet nothing holds a robot whose
    // motors stop, and the pins walk it off the pads; with it, the seat is a
    // potential well and a captured robot stays for the whole rest hold.
    let mut d = small_grid(shipped("default.toml"));
    d.grid.offset_m = Axis {
        from: 0.0,
        to: 0.0,
        count: 1,
    };
    d.grid.yaw_deg = Axis {
        from: 0.0,
        to: 0.0,
        count: 1,
    };
    let mut bare = d.clone();
    bare.name = "no-magnet".into();
    bare.dock.magnet.seated_pull_n = 0.0;
    let measured = measure(&[&d, &bare], 2);
    let (with, without) = (&measured[0].results[0], &measured[1].results[0]);
    assert_eq!(with.outcome, Outcome::Captured);
    assert!(with.held, "{with:?}");
    assert!(
        (with.rest_held_s - d.success.rest_hold_s).abs() < 0.01,
        "{with:?}"
    );
    assert_eq!(without.outcome, Outcome::Captured);
    assert!(!without.held, "held without a magnet: {without:?}");
    assert!(without.rest_held_s < d.success.rest_hold_s);
}

#[test]
fn results_do_not_depend_on_the_job_count() {
    let mut d = small_grid(shipped("default.toml"));
    d.grid.yaw_deg = Axis {
        from: 20.0,
        to: 20.0,
        count: 1,
    };
    let one = measure(&[&d], 1);
    let three = measure(&[&d], 3);
    assert_eq!(one, three);
}

const TINY_GRID: &str = "[grid]\n\
offset_m = { from = -0.1, to = 0.1, count = 2 }\n\
yaw_deg = { from = 0, to = 0, count = 1 }\n\
speeds_m_s = [0.2, 0.3]\n\
[success]\ntime_limit_s = 6\n";

#[test]
fn the_command_writes_heat_maps_csvs_and_both_fractions() {
    let dir = temp_dir("outputs");
    let a = dir.join("a.toml");
    let b = dir.join("b.toml");
    let out = dir.join("out");
    let written = std::fs::write(&a, TINY_GRID)
        .and_then(|()| std::fs::write(&b, format!("[dock]\nmouth_width_m = 0.3\n{TINY_GRID}")));
    if let Err(e) = written {
        panic!("{e}");
    }
    let code = rig(&[
        "dock-envelope",
        &a.display().to_string(),
        "--compare",
        &b.display().to_string(),
        "--out",
        &out.display().to_string(),
        "--jobs",
        "2",
        "--quiet",
    ]);
    assert_eq!(code, exit::SUCCESS);
    let read = |name: &str| match std::fs::read_to_string(out.join(name)) {
        Ok(t) => t,
        Err(e) => panic!("{name}: {e}"),
    };
    for svg in [
        "a-0.2m_s.svg",
        "a-0.3m_s.svg",
        "b-0.2m_s.svg",
        "b-0.3m_s.svg",
        "compare.svg",
    ] {
        let text = read(svg);
        assert!(
            text.contains("<svg") && text.trim_end().ends_with("</svg>"),
            "{svg}"
        );
    }
    // A header and 2 designs × 2 speeds × 2 offsets.
    let runs = read("runs.csv");
    assert_eq!(runs.lines().count(), 1 + 8);
    assert!(
        runs.lines()
            .next()
            .is_some_and(|h| h.ends_with(",rest_held_s,held")),
        "{runs}"
    );
    let capture = read("capture.csv");
    assert!(
        capture
            .starts_with("design,speed_m_s,cells,captured,capture_fraction,held,held_fraction\n"),
        "{capture}"
    );
    for row in [
        "a,all,4,",
        "b,all,4,",
        "difference,all,4,",
        "difference,0.2,2,",
    ] {
        assert!(capture.contains(row), "no `{row}` in\n{capture}");
    }
}

#[test]
fn a_bad_design_is_bad_input_and_a_missing_one_too() {
    let dir = temp_dir("bad");
    let bad = dir.join("bad.toml");
    if let Err(e) = std::fs::write(&bad, "[dock]\nmouth_width = 0.3\n") {
        panic!("{e}");
    }
    let out = dir.join("out").display().to_string();
    assert_eq!(
        rig(&[
            "dock-envelope",
            &bad.display().to_string(),
            "--out",
            &out,
            "--quiet"
        ]),
        exit::BAD_INPUT
    );
    let missing = dir.join("missing.toml").display().to_string();
    assert_eq!(
        rig(&["dock-envelope", &missing, "--out", &out, "--quiet"]),
        exit::BAD_INPUT
    );
    assert!(
        !dir.join("out").exists(),
        "nothing is written for a refused design"
    );
}

#[test]
fn a_comparison_of_two_designs_of_one_name_is_refused() {
    let d = root().join("docks/default.toml").display().to_string();
    let out = temp_dir("same").join("out").display().to_string();
    assert_eq!(
        rig(&[
            "dock-envelope",
            &d,
            "--compare",
            &d,
            "--out",
            &out,
            "--quiet"
        ]),
        exit::BAD_INPUT
    );
}

#[test]
fn the_fast_fidelity_captures_where_the_reference_does() {
    // The fast model is for long lives, the reference for dock design: on the
    // same dock and grid they must agree cell by cell (README, "Fidelity", has
    // both shipped docks' full grids).
    for name in ["default.toml", "narrow-mouth.toml"] {
        let reference = coarse(shipped(name), (0.3, 7), (60.0, 7));
        let mut fast = reference.clone();
        fast.physics.fidelity = emergent_twin::world::config::Fidelity::Fast;
        fast.name = format!("{}-fast", reference.name);
        let measured = measure(&[&reference, &fast], 2);
        let (r, f) = (&measured[0], &measured[1]);
        let same = r
            .results
            .iter()
            .zip(&f.results)
            .filter(|(a, b)| a.outcome == b.outcome)
            .count();
        let share = same as f64 / r.results.len() as f64;
        // On 49 cells a speed, one cell is two points: the full grid's ±3
        // points is at most three cells here.
        for (i, speed) in reference.grid.speeds_m_s.iter().enumerate() {
            let (fast_n, cells) = f.captured(Some(i));
            let (reference_n, _) = r.captured(Some(i));
            eprintln!(
                "{name} at {speed} m/s: captured {fast_n} fast, {reference_n} reference, of {cells}"
            );
            assert!(
                fast_n.abs_diff(reference_n) <= 3,
                "{name} at {speed} m/s: fast captures {fast_n}, the reference {reference_n}, of {cells}"
            );
        }
        eprintln!(
            "{name}: {same} of {} cells give the same outcome",
            r.results.len()
        );
        assert!(
            share >= 0.9,
            "{name}: only {same} of {} cells agree:\n{}",
            r.results.len(),
            envelope::output::runs_csv(&measured)
        );
    }
}
