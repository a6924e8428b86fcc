//! `rig dock-envelope`: from which straight approaches a robot ends up on
//! the pins of a dock design.
//!
//! What it does: reads a dock design ([`design`]), drives the twin's
//! scripted straight driver in at every lateral offset × heading × speed of
//! its grid ([`run`], in parallel), and counts an approach as captured when
//! the charging circuit is closed with both pins' spring force in the band
//! for `hold_s` (0.5 s by default) within the time limit, and as held when
//! after that, motors off, it stays so for `rest_hold_s` (30 s). It writes the
//! heat maps, the CSVs and the capture-area fraction ([`output`]). With
//! `--compare`, a second design runs on the first one's grid and timing,
//! and the two are drawn side by side with the difference of their
//! fractions.
//!
//! The capture-area fraction is the share of grid cells captured: the grid
//! is evenly spaced, so it is also the share of the offset × heading area.
//!
//! What it must not know: the firmware. The driver is an observer's
//! harness that reads ground truth; this measures the dock, not the organism.
//!
//! Invariants: the same design gives the same results, bit for bit, for
//! any `--jobs`; nothing here panics on a bad design file.

pub mod design;
pub mod output;
pub mod run;

use std::path::{Path, PathBuf};

use emergent_twin::world::WorldError;

use crate::exit;
use crate::scenario::ScenarioError;
pub use design::{Axis, DockDesign, Grid, Success};
pub use run::{Approach, ApproachResult, Outcome};

/// Why a dock envelope was not measured.
#[derive(Debug, thiserror::Error)]
pub enum EnvelopeError {
    /// The design file could not be read.
    #[error("{}: cannot read the dock design", path.display())]
    Read {
        /// The path given.
        path: PathBuf,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },
    /// A value in a design file is wrong.
    #[error(transparent)]
    Design(#[from] ScenarioError),
    /// The two designs of a comparison share a name, so their outputs would too.
    #[error("{other}: design.name `{name}` is also the name of {first}")]
    SameName {
        /// The first design's file.
        first: String,
        /// The second design's file.
        other: String,
        /// The shared name.
        name: String,
    },
    /// The twin refused an approach.
    #[error("twin: {0}")]
    World(#[from] WorldError),
    /// An output could not be written.
    #[error("{}: cannot write", path.display())]
    Output {
        /// The file or directory.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A heat map could not be drawn.
    #[error("{}: cannot draw the heat map: {message}", path.display())]
    Draw {
        /// The SVG it was for.
        path: PathBuf,
        /// What the plotting library said.
        message: String,
    },
}

impl EnvelopeError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Read { .. } | Self::Design(_) | Self::SameName { .. } | Self::World(_) => {
                exit::BAD_INPUT
            }
            Self::Output { .. } | Self::Draw { .. } => exit::ENVIRONMENT,
        }
    }

    /// The fix to suggest, where one is known.
    pub fn hint(&self) -> Option<String> {
        match self {
            Self::Read { .. } => Some("check the path; dock designs ship in docks/".into()),
            Self::Design(e) => e.hint().map(str::to_owned),
            Self::SameName { .. } => Some("give one of them another [design] name".into()),
            Self::World(_) => {
                Some("check the [dock] values against the twin's DockConfig docs".into())
            }
            Self::Output { .. } => Some("choose a writable directory with --out".into()),
            Self::Draw { .. } => None,
        }
    }
}

/// One design's results over its grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// The design, with the grid it ran on.
    pub design: DockDesign,
    /// One result per grid point, speed-major, then yaw, then offset.
    pub results: Vec<ApproachResult>,
}

impl Envelope {
    /// Results at the `speed_index`-th speed, yaw-major.
    pub fn at_speed(&self, speed_index: usize) -> impl Iterator<Item = &ApproachResult> {
        self.results
            .iter()
            .filter(move |r| r.approach.speed_index == speed_index)
    }

    /// Captured cells and all cells, at one speed or (with `None`) over all.
    pub fn captured(&self, speed_index: Option<usize>) -> (usize, usize) {
        let counted = self
            .results
            .iter()
            .filter(|r| speed_index.is_none_or(|s| r.approach.speed_index == s));
        counted.fold((0, 0), |(c, n), r| {
            (c + usize::from(r.outcome == Outcome::Captured), n + 1)
        })
    }

    /// Held cells (captured, then on the pins for the rest hold) and all
    /// cells, at one speed or (with `None`) over all.
    pub fn held(&self, speed_index: Option<usize>) -> (usize, usize) {
        let counted = self
            .results
            .iter()
            .filter(|r| speed_index.is_none_or(|s| r.approach.speed_index == s));
        counted.fold((0, 0), |(h, n), r| (h + usize::from(r.held), n + 1))
    }

    /// The capture-area fraction, 0..1, at one speed or over all.
    pub fn capture_fraction(&self, speed_index: Option<usize>) -> f64 {
        fraction(self.captured(speed_index))
    }

    /// The held-area fraction, 0..1, at one speed or over all.
    pub fn held_fraction(&self, speed_index: Option<usize>) -> f64 {
        fraction(self.held(speed_index))
    }
}

fn fraction((count, cells): (usize, usize)) -> f64 {
    if cells == 0 {
        0.0
    } else {
        count as f64 / cells as f64
    }
}

/// Reads and checks a design file.
///
/// # Errors
/// [`EnvelopeError::Read`] or [`EnvelopeError::Design`].
pub fn load(path: &Path) -> Result<DockDesign, EnvelopeError> {
    let text = crate::input_file::read_text(path).map_err(|source| EnvelopeError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(DockDesign::parse(&text, &path.display().to_string())?)
}

/// `other` set up to be compared with `first`: on `first`'s grid, time
/// limit and holds, keeping its own pin force band (a property of its pins).
/// Also names what it took from `first`, for a note.
pub fn on_terms_of(first: &DockDesign, mut other: DockDesign) -> (DockDesign, Vec<&'static str>) {
    let mut taken = Vec::new();
    if other.grid != first.grid {
        other.grid = first.grid.clone();
        taken.push("grid");
    }
    #[allow(clippy::float_cmp)]
    if other.success.time_limit_s != first.success.time_limit_s
        || other.success.hold_s != first.success.hold_s
        || other.success.rest_hold_s != first.success.rest_hold_s
    {
        other.success.time_limit_s = first.success.time_limit_s;
        other.success.hold_s = first.success.hold_s;
        other.success.rest_hold_s = first.success.rest_hold_s;
        taken.push("success.time_limit_s, hold_s and rest_hold_s");
    }
    (other, taken)
}

/// Runs every design's grid on `jobs` threads.
///
/// # Errors
/// [`EnvelopeError::World`] if the twin refuses an approach.
pub fn measure(
    designs: &[&DockDesign],
    jobs: usize,
    progress: &indicatif::ProgressBar,
) -> Result<Vec<Envelope>, EnvelopeError> {
    let results = run::run_grid(designs, jobs, progress)?;
    Ok(designs
        .iter()
        .zip(results)
        .map(|(d, results)| Envelope {
            design: (*d).clone(),
            results,
        })
        .collect())
}

/// The designs of one `rig dock-envelope`: the first, and the one to
/// compare with it on its terms.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// The designs, the first first.
    pub designs: Vec<DockDesign>,
    /// What the second design took from the first ([`on_terms_of`]), for
    /// the reader.
    pub notes: Vec<String>,
}

/// Reads `design` and, if given, `compare`, set up on `design`'s terms.
///
/// # Errors
/// A design that does not read or check, or two designs of one name.
pub fn comparison(design: &Path, compare: Option<&Path>) -> Result<Comparison, EnvelopeError> {
    let first = load(design)?;
    let mut notes = Vec::new();
    let mut designs = vec![first];
    if let Some(path) = compare {
        let (other, taken) = on_terms_of(&designs[0], load(path)?);
        if other.name == designs[0].name {
            return Err(EnvelopeError::SameName {
                first: designs[0].origin.clone(),
                other: other.origin,
                name: other.name,
            });
        }
        if !taken.is_empty() {
            notes.push(format!(
                "{} is compared on the {} of {}",
                other.origin,
                taken.join(" and "),
                designs[0].origin
            ));
        }
        designs.push(other);
    }
    Ok(Comparison { designs, notes })
}

/// What a measured comparison wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// The envelopes, one per design.
    pub envelopes: Vec<Envelope>,
    /// The output folder.
    pub out_dir: PathBuf,
    /// The files in it.
    pub files: Vec<PathBuf>,
}

/// Measures every design of `comparison` on `jobs` threads, with a bar
/// over the approaches if `progress`, and writes the heat maps and CSVs to
/// `out` (by default `out/dock-envelope-<first design's name>/`).
///
/// # Errors
/// The twin refusing an approach, or an output that cannot be written.
pub fn measure_and_write(
    comparison: &Comparison,
    jobs: usize,
    out: Option<PathBuf>,
    progress: bool,
) -> Result<Written, EnvelopeError> {
    let refs: Vec<&DockDesign> = comparison.designs.iter().collect();
    let total: usize = refs
        .iter()
        .map(|d| d.grid.speeds_m_s.len() * d.grid.cells_per_speed())
        .sum();
    let bar = crate::progress::bar(progress, total as u64);
    bar.set_message(format!("{total} approaches on {jobs} threads"));
    let envelopes = measure(&refs, jobs, &bar)?;
    bar.finish_and_clear();
    let out_dir = out.unwrap_or_else(|| {
        let name = refs.first().map_or("", |d| d.name.as_str());
        PathBuf::from("out").join(format!("dock-envelope-{name}"))
    });
    let files = output::write_all(&out_dir, &envelopes)?;
    Ok(Written {
        envelopes,
        out_dir,
        files,
    })
}
