//! Life-state files: the blob a run starts from (`rig run --life`), and
//! what `rig life inspect` reads out of one.
//!
//! What it must not know: the command line, or how a run uses a life.
//!
//! Invariants: reading never panics on a damaged file; an inspected life
//! is restored into the reference body, as a board would restore it.

use std::path::{Path, PathBuf};

use emergent_firmware::board::reference_couplings::reference_config;
use emergent_firmware::life_state;
use emergent_firmware::organism::coupling::Variable;
use emergent_firmware::organism::spatial_memory::PLACE_CELLS;

use crate::error::RigError;
use crate::input_file;
use crate::link::LinkError;
use crate::link::native::NativeOrganism;
use crate::signals::VARIABLES;

/// A life-state blob to start a run from, and the file it came from (which
/// an error names).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StartingLife {
    /// The file.
    pub path: PathBuf,
    /// Its bytes.
    pub blob: Vec<u8>,
}

impl StartingLife {
    /// The life saved at `path`, or `None` if there is no file yet (a new
    /// life begins, and a run saves it there).
    ///
    /// # Errors
    /// [`RigError::Input`] if the file exists and cannot be read.
    pub fn read(path: &Path) -> Result<Option<Self>, RigError> {
        if !path.exists() {
            return Ok(None);
        }
        let blob = input_file::read(path, input_file::BINARY_CAP_BYTES).map_err(|source| {
            RigError::Input {
                path: path.to_path_buf(),
                source,
            }
        })?;
        Ok(Some(Self {
            path: path.to_path_buf(),
            blob,
        }))
    }
}

/// What a life-state file holds, as `rig life inspect` shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct LifeReport {
    /// The blob's format version.
    pub version: u16,
    /// The snapshot's sequence number.
    pub sequence: u32,
    /// The body schema's fingerprint.
    pub fingerprint: u32,
    /// Whether the life was of another body, remapped onto the reference one.
    pub remapped: bool,
    /// Organism age, ticks alive.
    pub age_ticks: u32,
    /// Contingencies held, and the memory's capacity.
    pub contingencies: (usize, usize),
    /// Place cells held, and how many there can be.
    pub place_cells: (usize, usize),
    /// Each physiology variable, lower-case name and value.
    pub physiology: Vec<(String, f64)>,
    /// How its memory is doing (live entries, contexts, places).
    pub memory: crate::signals::MemoryFigures,
}

/// Reads and restores the life at `path` into the reference body.
///
/// # Errors
/// [`RigError::Input`] if it cannot be read, [`RigError::Life`] if it does
/// not restore.
pub fn inspect(path: &Path) -> Result<LifeReport, RigError> {
    let blob =
        input_file::read(path, input_file::BINARY_CAP_BYTES).map_err(|e| RigError::Input {
            path: path.to_path_buf(),
            source: e,
        })?;
    let damaged = |e| RigError::Life {
        path: path.to_path_buf(),
        source: LinkError::LifeState(e),
    };
    let header = life_state::read_header(&mut &blob[..]).map_err(damaged)?;
    let config = reference_config(0).map_err(|e| RigError::Body(format!("{e:?}")))?;
    let mut organism = Box::new(NativeOrganism::new());
    organism
        .configure(&config)
        .map_err(|e| RigError::Body(format!("{e:?}")))?;
    let restored = life_state::restore(&mut *organism, &mut &blob[..]).map_err(damaged)?;
    let life = organism.life();
    Ok(LifeReport {
        version: header.version,
        sequence: header.sequence,
        fingerprint: header.fingerprint,
        remapped: restored.remapped,
        age_ticks: life.age,
        contingencies: (life.memory.occupied(), life.memory.capacity()),
        place_cells: (life.spatial.occupied(), PLACE_CELLS),
        memory: organism.memory_health().into(),
        physiology: Variable::ALL
            .into_iter()
            .map(|v| {
                (
                    VARIABLES[v.index()].to_owned(),
                    life.physiology.get(v).to_num::<f64>(),
                )
            })
            .collect(),
    })
}
