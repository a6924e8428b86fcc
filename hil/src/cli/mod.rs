//! The `rig` command: parse, dispatch, print, and map results to exit codes.
//!
//! Errors print their first line naming the file, key or byte at fault,
//! then `caused by:` lines, then a `hint:`.

pub mod args;
pub mod flash;
pub mod progress;

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use clap::Parser;

use crate::error::RigError;
use crate::exit;
use crate::link::Link;
use crate::link::board_emu::{self, BoardEmu};
use crate::link::budget::LinkBudget;
use crate::link::native::NativeLink;
use crate::link::serial::{SerialLink, SerialOptions};
use crate::lockstep::{self, Outputs, Progress, RunOptions};
use crate::replay;
use crate::scenario::Scenario;
use args::{Args, Command, LifeCommand};

/// Runs the command line `argv` and returns the exit code.
pub fn main_with(argv: impl IntoIterator<Item = std::ffi::OsString>) -> u8 {
    let args = match Args::try_parse_from(argv) {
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
    match dispatch(args.command) {
        Ok(code) => code,
        Err(e) => {
            report_error(&e, e.hint().as_deref());
            e.exit_code()
        }
    }
}

/// Prints an error as every rig command does: the error, its causes,
/// then the hint.
pub(crate) fn report_error(e: &dyn std::error::Error, hint: Option<&str>) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "error: {e}");
    let mut source = e.source();
    while let Some(cause) = source {
        let _ = writeln!(err, "caused by: {cause}");
        source = cause.source();
    }
    if let Some(hint) = hint {
        let _ = writeln!(err, "hint: {hint}");
    }
}

fn dispatch(command: Command) -> Result<u8, RigError> {
    match command {
        Command::Run {
            scenario,
            out,
            seed,
            duration_s,
            life,
            quiet,
            backend,
            defmt_elf,
        } => run(
            &scenario,
            out,
            seed,
            duration_s,
            life,
            !quiet && std::io::stderr().is_terminal(),
            &backend,
            defmt_elf,
        ),
        Command::BoardEmu { port } => board_emu(port.as_deref()),
        Command::Check { scenario } => check(&scenario),
        Command::Replay { recording } => {
            let outcome = replay::replay(&recording)?;
            println!("{outcome}");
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
        } => Ok(flash::flash(chip, port, probe, image)),
        Command::BoardInfo { port } => Ok(flash::board_info(port)),
        Command::DockEnvelope(args) => Ok(crate::envelope::main(&args)),
        Command::Life {
            command: LifeCommand::Inspect { path },
        } => inspect(&path),
        Command::Sweep {
            sweep,
            out,
            jobs,
            shard,
            quiet,
        } => run_sweep(
            &sweep,
            out,
            jobs,
            &shard,
            !quiet && std::io::stderr().is_terminal(),
        ),
        Command::Merge { dirs, out } => {
            let outcome = crate::sweep::merge(&dirs, &out)?;
            print!(
                "{}",
                std::fs::read_to_string(out.join("table.md")).unwrap_or_default()
            );
            for f in &outcome.files {
                println!("wrote {}", f.display());
            }
            Ok(exit::SUCCESS)
        }
    }
}

/// `rig sweep`.
fn run_sweep(
    path: &Path,
    out: PathBuf,
    jobs: Option<usize>,
    shard: &str,
    progress: bool,
) -> Result<u8, RigError> {
    let shard = crate::sweep::Shard::parse(shard).map_err(RigError::Backend)?;
    let sweep = crate::sweep::SweepFile::load(path)?;
    let jobs = jobs
        .or_else(|| std::thread::available_parallelism().ok().map(usize::from))
        .unwrap_or(1);
    let outcome = crate::sweep::sweep(
        &sweep,
        &crate::sweep::SweepOptions {
            out_dir: out.clone(),
            jobs,
            shard,
            progress,
        },
    )?;
    println!(
        "sweep {}: {} runs in this shard: {} skipped (done before), {} redone (stale), {} finished, {} failed",
        sweep.name,
        outcome.planned,
        outcome.skipped,
        outcome.stale,
        outcome.finished,
        outcome.failed.len()
    );
    for id in &outcome.failed {
        println!(
            "  failed: {id} (see {})",
            crate::sweep::Row::path(&out, id).display()
        );
    }
    println!("merge with `rig merge {} --out REPORT_DIR`", out.display());
    Ok(exit::SUCCESS)
}

/// The link for `scenario` on the host: its comparator if it names one,
/// else the firmware compiled for the host.
pub fn native_link(scenario: &Scenario) -> Result<Box<dyn Link>, RigError> {
    let seed = crate::scenario::derive_seed(scenario.run.seed, "comparator");
    match crate::comparator::comparator_link(scenario.run.controller, seed) {
        Some(link) => Ok(link),
        None => Ok(Box::new(NativeLink::new(snapshot_ticks(scenario))?)),
    }
}

/// `rig run`.
#[allow(clippy::too_many_arguments)] // one per command-line option
fn run(
    path: &Path,
    out: Option<PathBuf>,
    seed: Option<u64>,
    duration_s: Option<f64>,
    life: Option<PathBuf>,
    progress: bool,
    backend: &str,
    defmt_elf: Option<PathBuf>,
) -> Result<u8, RigError> {
    let scenario = Scenario::load(path)?.with_overrides(seed, duration_s)?;
    check_summary_fields(&scenario)?;
    let backend = Backend::parse(backend)?;
    check_link_budget(&scenario, &backend)?;
    let out_dir = out.unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));
    // The emulator outlives the link that talks to it (locals drop in
    // reverse order).
    let mut _emu = None;
    let mut link = open_link(&scenario, &backend, &mut _emu, defmt_elf)?;
    let outcome = lockstep::run(
        &scenario,
        &mut *link,
        &RunOptions {
            out_dir: out_dir.clone(),
            outputs: Outputs::All,
            life,
            progress: if progress {
                Progress::Terminal
            } else {
                Progress::Hidden
            },
            backend: backend.label(),
        },
    )?;
    let s = &outcome.summary;
    println!(
        "{}: {:.0} s simulated in {:.1} s ({:.0}× real time), {} dock contacts, {} brownouts, {} rescues, final SoC {:.2}",
        s.scenario,
        s.sim_s,
        s.wall_s,
        s.real_time_factor,
        s.dock_contacts,
        s.brownouts,
        s.rescues,
        s.final_soc
    );
    for e in &s.expectations {
        println!(
            "  {} {}: {}",
            if e.passed { "pass" } else { "FAIL" },
            e.name,
            e.detail
        );
    }
    println!(
        "open {} (telemetry.mcap opens in Foxglove)",
        out_dir.join("report.html").display()
    );
    Ok(if outcome.passed {
        exit::SUCCESS
    } else {
        exit::EXPECTATION_FAILED
    })
}

/// Where `rig run` runs the firmware.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Backend {
    /// The firmware core compiled for the host.
    Native,
    /// The board agent on a pty pair, in a thread of this process.
    BoardEmu,
    /// The RV32 board image in QEMU `virt`: `qemu` boots the image at
    /// [`crate::link::qemu::default_image`], `qemu:IMAGE` another one.
    Qemu {
        /// The image, if not the default.
        image: Option<std::path::PathBuf>,
    },
    /// A board on a serial port.
    Serial {
        /// The port's path.
        port: String,
        /// Bits per second.
        baud: u32,
    },
}

/// The baud rate of `serial:PORT` without `@BAUD`.
pub const DEFAULT_BAUD: u32 = 115_200;

impl Backend {
    /// The backend as `--backend` writes it, with the defaults filled in.
    pub fn label(&self) -> String {
        match self {
            Self::Native => "native".into(),
            Self::BoardEmu => "board-emu".into(),
            Self::Qemu { image: None } => "qemu".into(),
            Self::Qemu { image: Some(image) } => format!("qemu:{}", image.display()),
            Self::Serial { port, baud } => format!("serial:{port}@{baud}"),
        }
    }

    /// Parses `native`, `board-emu` or `serial:PORT[@BAUD]`.
    pub fn parse(text: &str) -> Result<Self, RigError> {
        let bad = || {
            RigError::Backend(format!(
                "`{text}` is not a backend; backends: native, board-emu, qemu[:IMAGE], serial:PORT[@BAUD]"
            ))
        };
        match text {
            "native" => Ok(Self::Native),
            "board-emu" => Ok(Self::BoardEmu),
            "qemu" => Ok(Self::Qemu { image: None }),
            _ if text.starts_with("qemu:") => Ok(Self::Qemu {
                image: Some(text.trim_start_matches("qemu:").into()),
            }),
            _ => {
                let spec = text.strip_prefix("serial:").ok_or_else(bad)?;
                let (port, baud) = match spec.rsplit_once('@') {
                    Some((port, baud)) => (port, baud.parse().map_err(|_| bad())?),
                    None => (spec, DEFAULT_BAUD),
                };
                if port.is_empty() || baud == 0 {
                    return Err(bad());
                }
                Ok(Self::Serial {
                    port: port.into(),
                    baud,
                })
            }
        }
    }
}

/// Prints what the lockstep asks of a serial line and refuses a run that
/// would use more than half of it.
fn check_link_budget(scenario: &Scenario, backend: &Backend) -> Result<(), RigError> {
    let Backend::Serial { baud, .. } = backend else {
        return Ok(());
    };
    let config = scenario
        .config::<{ crate::body_adapter::SENSORS }, { crate::body_adapter::ACTUATORS }>()?;
    let budget = LinkBudget::new(
        config.schema.sensors.len(),
        config.schema.actuators.len(),
        scenario.run.tick_hz,
        *baud,
    );
    eprintln!(
        "link budget: {} bytes per tick x {} Hz x {} bits = {} bit/s of {} baud ({:.1} %)",
        budget.bytes_per_tick,
        budget.tick_hz,
        crate::link::budget::BITS_PER_BYTE,
        budget.bits_per_s(),
        budget.baud,
        budget.utilisation() * 100.0
    );
    if budget.fits() {
        Ok(())
    } else {
        Err(RigError::LinkBudget {
            utilisation_pct: budget.utilisation() * 100.0,
            baud: *baud,
            tick_hz: budget.tick_hz,
        })
    }
}

/// The link of `backend`; a board emulator it starts goes into `emu`. A
/// board on a serial port gets the defmt table of `defmt_elf`, else of the
/// ESP32-C3 image `rig flash` would flash, if it is built.
fn open_link(
    scenario: &Scenario,
    backend: &Backend,
    emu: &mut Option<BoardEmu>,
    defmt_elf: Option<PathBuf>,
) -> Result<Box<dyn Link>, RigError> {
    if scenario.run.controller.is_comparator() && *backend != Backend::Native {
        return Err(RigError::Backend(format!(
            "controller `{}` is an observer-side comparator: it runs on the host only",
            scenario.run.controller.name()
        )));
    }
    let options = SerialOptions {
        snapshot_every_ticks: snapshot_ticks(scenario),
        ..SerialOptions::default()
    };
    Ok(match backend {
        Backend::Native => native_link(scenario)?,
        Backend::BoardEmu => {
            let (host, board) = serialport::TTYPort::pair().map_err(|e| RigError::Port {
                port: "a new pty pair".into(),
                source: e,
            })?;
            *emu = Some(BoardEmu::spawn(board)?);
            Box::new(SerialLink::open(Box::new(host), options)?)
        }
        Backend::Qemu { image } => {
            let image = image
                .clone()
                .unwrap_or_else(crate::link::qemu::default_image);
            Box::new(crate::link::qemu::QemuLink::start(&image, options)?)
        }
        Backend::Serial { port, baud } => {
            let opened = serialport::new(port, *baud)
                .open()
                .map_err(|e| RigError::Port {
                    port: port.clone(),
                    source: e,
                })?;
            let elf = defmt_elf.or_else(|| {
                Some(flash::default_image(args::Chip::Esp32c3)).filter(|p| p.is_file())
            });
            let table = match elf {
                Some(path) => Some(
                    crate::link::board_log::load_table(&path)
                        .map_err(|reason| RigError::DefmtElf { path, reason })?,
                ),
                None => None,
            };
            let mut link = SerialLink::open(opened, options)?;
            if let Some(table) = table {
                link.set_defmt_table(table);
            }
            Box::new(link)
        }
    })
}

/// `rig board-emu`.
fn board_emu(port: Option<&Path>) -> Result<u8, RigError> {
    match port {
        Some(path) => {
            let name = path.display().to_string();
            let tty = serialport::new(&name, DEFAULT_BAUD)
                .open_native()
                .map_err(|e| RigError::Port {
                    port: name.clone(),
                    source: e,
                })?;
            println!("board agent serving {name}");
            board_emu::run_on(tty, false)?;
        }
        None => {
            let (board, host) = serialport::TTYPort::pair().map_err(|e| RigError::Port {
                port: "a new pty pair".into(),
                source: e,
            })?;
            let name = serialport::SerialPort::name(&host).unwrap_or_default();
            println!(
                "board agent on {name}: connect with `rig run SCENARIO --backend serial:{name}`"
            );
            let _ = std::io::stdout().flush();
            // The board waits for a host: the master reads EIO until the
            // other end is opened again.
            drop(host);
            board_emu::run_on(board, true)?;
        }
    }
    Ok(exit::SUCCESS)
}

/// Snapshot period of a scenario, in ticks.
pub fn snapshot_ticks(scenario: &Scenario) -> u32 {
    (scenario.run.snapshot_every_s * f64::from(scenario.run.tick_hz))
        .round()
        .max(1.0) as u32
}

/// Refuses `summary.<field>` expectations naming no summary field before a
/// long run, rather than failing them at its end.
fn check_summary_fields(scenario: &Scenario) -> Result<(), RigError> {
    for field in scenario.summary_fields() {
        if !crate::record::summary::Summary::FIELDS.contains(&field) {
            return Err(RigError::Body(format!(
                "{}: an expectation compares `summary.{field}`, which summary.json does not have; fields: {}",
                scenario.origin,
                crate::record::summary::Summary::FIELDS.join(", ")
            )));
        }
    }
    Ok(())
}

/// `rig check`.
fn check(path: &Path) -> Result<u8, RigError> {
    let scenario = Scenario::load(path)?;
    let config = scenario
        .config::<{ crate::body_adapter::SENSORS }, { crate::body_adapter::ACTUATORS }>()?;
    scenario.wiring::<{ crate::body_adapter::SENSORS }, { crate::body_adapter::ACTUATORS }>()?;
    check_summary_fields(&scenario)?;
    emergent_twin::world::World::new(scenario.world.clone(), 0)?;
    println!(
        "{}: ok — {} s at {} Hz ({} Hz physics), {} sensor and {} actuator channels, {} perturbations, {} expectations",
        path.display(),
        scenario.run.duration_s,
        scenario.run.tick_hz,
        scenario.run.physics_hz,
        config.schema.sensors.len(),
        config.schema.actuators.len(),
        scenario.perturbations.len(),
        scenario.expectations.len()
    );
    Ok(exit::SUCCESS)
}

/// `rig life inspect`.
fn inspect(path: &Path) -> Result<u8, RigError> {
    use emergent_firmware::board::couplings::reference_config;
    use emergent_firmware::life_state;
    use emergent_firmware::organism::coupling::Variable;

    let blob = std::fs::read(path).map_err(|e| RigError::Input {
        path: path.to_path_buf(),
        source: e,
    })?;
    let header = life_state::read_header(&mut &blob[..]).map_err(|e| RigError::Life {
        path: path.to_path_buf(),
        source: crate::link::LinkError::LifeState(e),
    })?;
    let config = reference_config(0).map_err(|e| RigError::Body(format!("{e:?}")))?;
    let mut organism = Box::new(crate::link::native::NativeOrganism::new());
    organism
        .configure(&config)
        .map_err(|e| RigError::Body(format!("{e:?}")))?;
    let report =
        life_state::restore(&mut *organism, &mut &blob[..]).map_err(|e| RigError::Life {
            path: path.to_path_buf(),
            source: crate::link::LinkError::LifeState(e),
        })?;
    let life = organism.life();
    println!("{}", path.display());
    println!("  version      {}", header.version);
    println!("  sequence     {}", header.sequence);
    println!(
        "  fingerprint  {:08x} ({})",
        header.fingerprint,
        if report.remapped {
            "another body; remapped onto the reference body"
        } else {
            "the reference body"
        }
    );
    println!(
        "  age          {} ticks ({} at 20 Hz)",
        life.age,
        progress::clock(f64::from(life.age) / 20.0)
    );
    println!(
        "  memory       {} / {} contingencies, {} / {} place cells",
        life.memory.occupied(),
        life.memory.capacity(),
        life.spatial.occupied(),
        emergent_firmware::organism::spatial_memory::PLACE_CELLS
    );
    for v in Variable::ALL {
        println!(
            "  {:<12} {:.3}",
            format!("{v:?}").to_lowercase(),
            life.physiology.get(v).to_num::<f64>()
        );
    }
    Ok(exit::SUCCESS)
}
