//! The `rig` command: parse, call the library, print, and map results to
//! exit codes. No logic lives here.
//!
//! Errors print as [`crate::error::report_error`] does: the first line
//! names the file, key or byte at fault, then `caused by:` lines, then a
//! `hint:`. Output goes through `stdout::Stdout`, so a reader that goes away
//! (`rig run … | head -1`) ends it quietly and the exit code stands.

pub mod args;
mod stdout;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use clap::{CommandFactory, FromArgMatches};

use crate::backend::{self, Backend, DEFAULT_BAUD};
use crate::error::{RigError, report_error};
use crate::exit;
use crate::link::board_emu;
use crate::link::serial::{Eager, PTY_SPIN};
use crate::lockstep::{self, Outputs, RunOptions, Watch};
use crate::progress::{self, Progress};
use crate::scenario::Scenario;
use args::{Args, Command, DockEnvelopeArgs, LifeCommand};
use stdout::Stdout;

/// The build a library caller reports: the package version.
const PACKAGE_BUILD: &str = env!("CARGO_PKG_VERSION");

/// Runs the command line `argv` and returns the exit code.
pub fn main_with(argv: impl IntoIterator<Item = std::ffi::OsString>) -> u8 {
    main_with_build(argv, PACKAGE_BUILD)
}

/// [`main_with`] for a binary that knows its `build` (its commit): what
/// `--version` prints and sweep rows record.
pub fn main_with_build(
    argv: impl IntoIterator<Item = std::ffi::OsString>,
    build: &'static str,
) -> u8 {
    let parsed = Args::command()
        .version(build)
        .try_get_matches_from(argv)
        .and_then(|m| Args::from_arg_matches(&m));
    let args = match parsed {
        Ok(a) => a,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                exit::BAD_INPUT
            } else {
                exit::SUCCESS
            };
        }
    };
    match dispatch(args.command, build, &mut Stdout::new()) {
        Ok(code) => code,
        Err(e) => {
            report_error(&e, e.hint().as_deref());
            e.exit_code()
        }
    }
}

/// Whether to draw a progress bar: asked for, and stderr is a terminal.
fn progress_wanted(quiet: bool) -> bool {
    !quiet && std::io::stderr().is_terminal()
}

/// `--jobs`, or one per core.
fn jobs_or_cores(jobs: Option<usize>) -> usize {
    jobs.or_else(|| std::thread::available_parallelism().ok().map(usize::from))
        .unwrap_or(1)
        .max(1)
}

fn dispatch(command: Command, build: &str, out: &mut Stdout) -> Result<u8, RigError> {
    match command {
        Command::Run {
            scenario,
            out: out_dir,
            seed,
            duration_s,
            life,
            quiet,
            backend,
            defmt_elf,
            live,
            speed,
        } => run(
            out,
            &scenario,
            RunChoices {
                out_dir,
                seed,
                duration_s,
                life,
                progress: progress_wanted(quiet),
                backend,
                defmt_elf,
                watch: Watch { speed, live },
            },
        ),
        Command::BoardEmu { port } => board_emu(out, port.as_deref()),
        Command::Check { scenario } => check(out, &scenario),
        Command::Replay { recording } => {
            let outcome = crate::replay::replay(&recording)?;
            out.line(format_args!("{outcome}"));
            Ok(if outcome.identical() {
                exit::SUCCESS
            } else {
                exit::EXPECTATION_FAILED
            })
        }
        Command::Flash {
            chip,
            port,
            probe,
            image,
        } => {
            crate::flash::flash(chip, port.as_deref(), probe, image)?;
            Ok(exit::SUCCESS)
        }
        Command::BoardInfo { port } => {
            crate::flash::board_info(port.as_deref())?;
            Ok(exit::SUCCESS)
        }
        Command::DockEnvelope(args) => dock_envelope(out, &args),
        Command::Life {
            command: LifeCommand::Inspect { path },
        } => inspect(out, &path),
        Command::Sweep {
            sweep,
            out: out_dir,
            jobs,
            shard,
            quiet,
        } => run_sweep(
            out,
            &sweep,
            crate::sweep::SweepOptions {
                out_dir,
                jobs: jobs_or_cores(jobs),
                shard: crate::sweep::Shard::parse(&shard).map_err(RigError::Shard)?,
                progress: progress_wanted(quiet),
                build: build.to_string(),
            },
        ),
        Command::Merge { dirs, out: out_dir } => {
            let outcome = crate::sweep::merge(&dirs, &out_dir)?;
            let table = std::fs::read_to_string(out_dir.join("table.md")).unwrap_or_default();
            out.text(&table);
            for f in &outcome.files {
                out.line(format_args!("wrote {}", f.display()));
            }
            Ok(exit::SUCCESS)
        }
    }
}

/// `rig sweep`.
fn run_sweep(
    out: &mut Stdout,
    path: &Path,
    options: crate::sweep::SweepOptions,
) -> Result<u8, RigError> {
    let sweep = crate::sweep::SweepFile::load(path)?;
    let outcome = crate::sweep::sweep(&sweep, &options)?;
    let out_dir = options.out_dir;
    out.line(format_args!(
        "sweep {}: {} runs in this shard: {} skipped (done before){}, {} redone (stale), {} finished, {} failed",
        sweep.name,
        outcome.planned,
        outcome.skipped,
        crate::sweep::other_builds_note(&outcome.other_builds),
        outcome.stale,
        outcome.finished,
        outcome.failed.len()
    ));
    for id in &outcome.failed {
        out.line(format_args!(
            "  failed: {id} (see {})",
            crate::sweep::Row::path(&out_dir, id).display()
        ));
    }
    out.line(format_args!(
        "merge with `rig merge {} --out REPORT_DIR`",
        out_dir.display()
    ));
    Ok(exit::SUCCESS)
}

/// `rig run`'s options past the scenario.
struct RunChoices {
    out_dir: Option<PathBuf>,
    seed: Option<u64>,
    duration_s: Option<f64>,
    life: Option<PathBuf>,
    progress: bool,
    backend: String,
    defmt_elf: Option<PathBuf>,
    watch: Watch,
}

/// `rig run`.
fn run(out: &mut Stdout, path: &Path, choices: RunChoices) -> Result<u8, RigError> {
    let scenario = Scenario::load(path)?.with_overrides(choices.seed, choices.duration_s)?;
    let backend = Backend::parse(&choices.backend)?;
    if let Some(budget) = backend::check_link_budget(&scenario, &backend)? {
        eprintln!("link budget: {budget}");
    }
    let out_dir = choices
        .out_dir
        .unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));
    let robots = scenario.world.robot_ids().len();
    if robots > 1 && matches!(backend, Backend::Serial { .. }) {
        return Err(RigError::Backend(format!(
            "{}: one board on one serial port runs one robot's firmware, and the world holds {robots}",
            scenario.origin
        )));
    }
    let mut opened = (0..robots)
        .map(|_| backend::open_link(&scenario, &backend, choices.defmt_elf.clone()))
        .collect::<Result<Vec<_>, _>>()?;
    let outcome = lockstep::run_population(
        &scenario,
        opened
            .iter_mut()
            .map(|o| &mut *o.link as &mut dyn crate::link::Link)
            .collect(),
        &RunOptions {
            out_dir: out_dir.clone(),
            outputs: Outputs::All,
            life: choices.life,
            progress: if choices.progress {
                Progress::Terminal
            } else {
                Progress::Hidden
            },
            backend: backend.label(),
            watch: choices.watch,
        },
    )?;
    let placed = outcome.population.is_some();
    for (id, o) in &outcome.robots {
        let s = &o.summary;
        let who = if placed {
            format!("{} robot {id}", s.scenario)
        } else {
            s.scenario.clone()
        };
        out.line(format_args!(
            "{who}: {:.0} s simulated in {:.1} s ({:.0}× real time), {} dock contacts, {} self-docks, {} brownouts, {} rescues, final SoC {:.2}",
            s.sim_s,
            s.wall_s,
            s.real_time_factor,
            s.dock_contacts,
            s.storyline.self_docks,
            s.brownouts,
            s.rescues,
            s.final_soc
        ));
        for e in &s.expectations {
            out.line(format_args!(
                "  {} {}: {}",
                if e.passed { "pass" } else { "FAIL" },
                e.name,
                e.detail
            ));
        }
        let folder = if placed {
            out_dir.join(id)
        } else {
            out_dir.clone()
        };
        out.line(format_args!(
            "open {} (telemetry.mcap opens in Foxglove)",
            folder.join("report.html").display()
        ));
    }
    if let Some(p) = &outcome.population {
        out.line(format_args!(
            "population: the dock taken {:.0} % of the time, {} contacts between robots, {} pushed off the pins; {}",
            100.0 * p.dock_occupied_s / p.sim_s.max(f64::MIN_POSITIVE),
            p.robot_contacts,
            p.displacements,
            out_dir.join("population.json").display()
        ));
    }
    Ok(if outcome.passed() {
        exit::SUCCESS
    } else {
        exit::EXPECTATION_FAILED
    })
}

/// `rig dock-envelope`.
fn dock_envelope(out: &mut Stdout, args: &DockEnvelopeArgs) -> Result<u8, RigError> {
    let comparison = crate::envelope::comparison(&args.design, args.compare.as_deref())?;
    for note in &comparison.notes {
        eprintln!("note: {note}");
    }
    let written = crate::envelope::measure_and_write(
        &comparison,
        jobs_or_cores(args.jobs.map(std::num::NonZeroUsize::get)),
        args.out.clone(),
        progress_wanted(args.quiet),
    )?;
    for line in crate::envelope::output::fraction_lines(&written.envelopes) {
        out.line(format_args!("{line}"));
    }
    out.line(format_args!(
        "wrote {} files to {}",
        written.files.len(),
        written.out_dir.display()
    ));
    Ok(exit::SUCCESS)
}

/// `rig board-emu`.
fn board_emu(out: &mut Stdout, port: Option<&Path>) -> Result<u8, RigError> {
    match port {
        Some(path) => {
            let name = path.display().to_string();
            let tty = serialport::new(&name, DEFAULT_BAUD)
                .open_native()
                .map_err(|e| RigError::Port {
                    port: name.clone(),
                    source: e,
                })?;
            out.line(format_args!("board agent serving {name}"));
            board_emu::run_on(tty, false)?;
        }
        None => {
            let (board, host) = serialport::TTYPort::pair().map_err(|e| RigError::Port {
                port: "a new pty pair".into(),
                source: e,
            })?;
            let name = serialport::SerialPort::name(&host).unwrap_or_default();
            out.line(format_args!(
                "board agent on {name}: connect with `rig run SCENARIO --backend serial:{name}`"
            ));
            // The board waits for a host: the master reads EIO until the
            // other end is opened again.
            drop(host);
            board_emu::run_on(Eager::new(Box::new(board), PTY_SPIN)?, true)?;
        }
    }
    Ok(exit::SUCCESS)
}

/// `rig check`.
fn check(out: &mut Stdout, path: &Path) -> Result<u8, RigError> {
    let scenario = Scenario::load(path)?;
    let schema = lockstep::check(&scenario)?;
    out.line(format_args!(
        "{}: ok — {} s at {} Hz ({} Hz physics), {} sensor and {} actuator channels, {} perturbations, {} expectations",
        path.display(),
        scenario.run.duration_s,
        scenario.run.tick_hz,
        scenario.run.physics_hz,
        schema.sensors.len(),
        schema.actuators.len(),
        scenario.perturbations.len(),
        scenario.expectations.len()
    ));
    Ok(exit::SUCCESS)
}

/// `rig life inspect`.
fn inspect(out: &mut Stdout, path: &Path) -> Result<u8, RigError> {
    let life = crate::life::inspect(path)?;
    out.line(format_args!("{}", path.display()));
    out.line(format_args!("  version      {}", life.version));
    out.line(format_args!("  sequence     {}", life.sequence));
    out.line(format_args!(
        "  fingerprint  {:08x} ({})",
        life.fingerprint,
        if life.remapped {
            "another body; remapped onto the reference body"
        } else {
            "the reference body"
        }
    ));
    out.line(format_args!(
        "  age          {} ticks ({} at 20 Hz)",
        life.age_ticks,
        progress::clock(f64::from(life.age_ticks) / 20.0)
    ));
    out.line(format_args!(
        "  memory       {} / {} contingencies, {} / {} place cells",
        life.contingencies.0, life.contingencies.1, life.place_cells.0, life.place_cells.1
    ));
    let m = &life.memory;
    out.line(format_args!(
        "  health       {} live contingencies in {} contexts ({} credited, {} discredited); place visit entropy {:.2}, value spread {:.3}",
        m.live_contingencies,
        m.contexts,
        m.credited,
        m.discredited,
        m.place_entropy,
        m.place_value_spread
    ));
    for (name, value) in &life.physiology {
        out.line(format_args!("  {name:<12} {value:.3}"));
    }
    if !life.taxis.is_empty() {
        out.line(format_args!(
            "  taxis        (in charge, actuator, pair left−right: weight, kept)"
        ));
    }
    for w in &life.taxis {
        out.line(format_args!(
            "    {:<10} {:<12} {:<24} {:+.3} {:+.3}",
            w.context, w.actuator, w.pair, w.weight, w.kept
        ));
    }
    Ok(exit::SUCCESS)
}
