//! Life-state files: the blob a run starts from (`rig run --life`), and
//! what `rig life inspect` reads out of one.
//!
//! What it must not know: the command line, or how a run uses a life.
//!
//! Invariants: reading never panics on a damaged file; an inspected life
//! is restored into the reference body, as a board would restore it.

use std::path::{Path, PathBuf};

use emergent_firmware::board::reference_couplings::reference_config;
use emergent_firmware::fixed_point::Fx;
use emergent_firmware::life_state;
use emergent_firmware::organism::coupling::Variable;
use emergent_firmware::organism::spatial_memory::PLACE_CELLS;
use emergent_firmware::organism::taxis::MirrorPairs;
use emergent_firmware::organism::{Learned, OrganismConfig};

use crate::body_adapter::{ACTUATORS, SENSORS};
use crate::error::RigError;
use crate::input_file;
use crate::link::LinkError;
use crate::link::native::{NativeOrganism, encode_life};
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

    /// The same life woken on a run's own cell: restored into `config`'s
    /// body with [`Organism::restart_couplings`], and encoded again. A run's twin
    /// starts its battery at the scenario's charge, so the gauge estimate
    /// the life ended with belongs to another cell. Every backend is given
    /// these bytes, so they still agree.
    ///
    /// # Errors
    /// [`RigError::Life`] if the life does not restore into `config`.
    ///
    /// [`Organism::restart_couplings`]: emergent_firmware::organism::Organism::restart_couplings
    pub fn on_new_battery(
        &self,
        config: &OrganismConfig<SENSORS, ACTUATORS>,
    ) -> Result<Self, RigError> {
        self.with_blob(reencode(
            &self.blob,
            config,
            NativeOrganism::restart_couplings,
        ))
    }

    /// The same life with what it learned in the stores `what` names
    /// forgotten ([`Organism::forget`]): the homing trials' control, a body
    /// that lived as long but knows less.
    ///
    /// # Errors
    /// [`RigError::Life`] if the life does not restore into `config`.
    ///
    /// [`Organism::forget`]: emergent_firmware::organism::Organism::forget
    pub fn forgetting(
        &self,
        what: Learned,
        config: &OrganismConfig<SENSORS, ACTUATORS>,
    ) -> Result<Self, RigError> {
        self.with_blob(forgetting(&self.blob, what, config))
    }

    /// This file's life with `blob` in place of its own; a blob that could
    /// not be made is this file's error.
    fn with_blob(&self, blob: Result<Vec<u8>, LinkError>) -> Result<Self, RigError> {
        Ok(Self {
            path: self.path.clone(),
            blob: blob.map_err(|source| RigError::Life {
                path: self.path.clone(),
                source,
            })?,
        })
    }
}

/// `blob` restored into `config`'s body with what it learned in the
/// stores `what` names forgotten, encoded again: a life that goes on in
/// the same body but knows less.
///
/// # Errors
/// A [`LinkError`] if the blob does not restore into `config`.
pub fn forgetting(
    blob: &[u8],
    what: Learned,
    config: &OrganismConfig<SENSORS, ACTUATORS>,
) -> Result<Vec<u8>, LinkError> {
    reencode(blob, config, |organism| organism.forget(what))
}

/// `blob` restored into `config`'s body, changed by `change`, and encoded
/// again under the same sequence number.
fn reencode(
    blob: &[u8],
    config: &OrganismConfig<SENSORS, ACTUATORS>,
    change: impl FnOnce(&mut NativeOrganism),
) -> Result<Vec<u8>, LinkError> {
    let mut organism = Box::new(NativeOrganism::new());
    organism
        .configure(config)
        .map_err(|e| LinkError::Configuration(format!("{e:?}")))?;
    let header = life_state::read_header(&mut &blob[..]).map_err(LinkError::LifeState)?;
    life_state::restore(&mut *organism, &mut &blob[..]).map_err(LinkError::LifeState)?;
    change(&mut organism);
    encode_life(&organism, header.sequence)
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
    /// What the taxis actor learned to steer by: its weights that are not
    /// zero, or whose kept weight is not.
    pub taxis: Vec<TaxisWeight>,
}

/// One learned taxis weight: how much an actuator moves per unit of a
/// mirrored pair's imbalance (left minus right), while a drive is in charge.
#[derive(Clone, Debug, PartialEq)]
pub struct TaxisWeight {
    /// The variable in charge (`none` when no drive is).
    pub context: String,
    /// The actuator's channel name.
    pub actuator: String,
    /// The pair, as `left−right` channel names.
    pub pair: String,
    /// The weight, actuator units (−1..1 of its range) per unit imbalance.
    pub weight: f64,
    /// The kept weight it returns toward: what paid (0 unless the life
    /// keeps, `taxis_keep`).
    pub kept: f64,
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
    let schema = &config.schema;
    let descriptors: Vec<u32> = schema.sensors.iter().map(|c| c.descriptor_hash()).collect();
    let pairs = MirrorPairs::of(&schema.sensors, &descriptors);
    let name = |i: &u8| schema.sensors[usize::from(*i)].name.as_str();
    let mut taxis = Vec::new();
    for (c, (per_actuator, kept)) in life.taxis.weights.iter().zip(&life.taxis.kept).enumerate() {
        let context = match c.checked_sub(1) {
            Some(v) => VARIABLES[v].to_owned(),
            None => "none".to_owned(),
        };
        for ((actuator, weights), kept) in schema.actuators.iter().zip(per_actuator).zip(kept) {
            for (((l, r), w), k) in pairs.pairs().iter().zip(weights).zip(kept) {
                if *w == Fx::ZERO && *k == Fx::ZERO {
                    continue;
                }
                taxis.push(TaxisWeight {
                    context: context.clone(),
                    actuator: actuator.name.as_str().to_owned(),
                    pair: format!("{}−{}", name(l), name(r)),
                    weight: w.to_num::<f64>(),
                    kept: k.to_num::<f64>(),
                });
            }
        }
    }
    Ok(LifeReport {
        taxis,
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

#[cfg(test)]
mod tests {
    use emergent_firmware::frame::SensorFrame;
    use emergent_firmware::organism::taxis::Taxis;

    use super::*;

    #[test]
    fn a_life_on_a_new_battery_keeps_what_it_learned_and_rereads_its_gauge() {
        let config = reference_config(7).expect("reference");
        let mut lived = Box::new(NativeOrganism::new());
        lived.configure(&config).expect("configure");
        let newborn_gauges = lived.life().coupling_state;
        for t in 0..200 {
            lived.tick(&SensorFrame::zeroed(t));
        }
        assert_ne!(lived.life().coupling_state, newborn_gauges, "gauges read");
        let life = StartingLife {
            path: PathBuf::from("life.bin"),
            blob: encode_life(&lived, 3).expect("encodes"),
        };

        let woken = life.on_new_battery(&config).expect("restores");
        let mut restored = Box::new(NativeOrganism::new());
        restored.configure(&config).expect("configure");
        life_state::restore(&mut *restored, &mut &woken.blob[..]).expect("restores");
        assert_eq!(restored.life().coupling_state, newborn_gauges);
        assert_eq!(restored.age(), lived.age());
        assert_eq!(restored.life().taxis, lived.life().taxis);
        assert_eq!(restored.life().physiology, lived.life().physiology);
        let header = life_state::read_header(&mut &woken.blob[..]).expect("header");
        assert_eq!(header.sequence, 3);

        let damaged = StartingLife {
            path: PathBuf::from("life.bin"),
            blob: woken.blob[..10].to_vec(),
        };
        assert!(matches!(
            damaged.on_new_battery(&config),
            Err(RigError::Life { .. })
        ));
    }

    #[test]
    fn a_forgetting_life_keeps_its_body_and_forgets_only_the_stores_named() {
        let config = reference_config(7).expect("reference");
        let mut lived = Box::new(NativeOrganism::new());
        lived.configure(&config).expect("configure");
        // A world that changes, so contingencies and places are learned.
        for t in 0..2_000u32 {
            let mut frame = SensorFrame::zeroed(t);
            for (k, c) in frame.counts.iter_mut().enumerate() {
                *c = ((t / 7 + k as u32 * 13) % 97) as i16 * 40;
            }
            lived.tick(&frame);
        }
        assert!(lived.life().memory.occupied() > 0, "it learned something");
        assert!(lived.life().spatial.occupied() > 0, "it knows places");
        let life = StartingLife {
            path: PathBuf::from("life.bin"),
            blob: encode_life(&lived, 5).expect("encodes"),
        };

        let forgotten = |what| {
            let forgetful = life.forgetting(what, &config).expect("restores");
            let mut restored = Box::new(NativeOrganism::new());
            restored.configure(&config).expect("configure");
            life_state::restore(&mut *restored, &mut &forgetful.blob[..]).expect("restores");
            restored
        };
        let was = lived.life();
        assert_ne!(was.taxis, Taxis::new(), "it learned to steer");

        // One store at a time: the others stay as they were.
        let only_taxis = forgotten(Learned {
            taxis: true,
            ..Learned::default()
        });
        assert_eq!(only_taxis.life().taxis, Taxis::new());
        assert_eq!(only_taxis.life().memory, was.memory);
        assert_eq!(only_taxis.life().spatial, was.spatial);
        let kept_taxis = forgotten(Learned {
            taxis: false,
            ..Learned::ALL
        });
        assert_eq!(kept_taxis.life().taxis, was.taxis);
        assert_eq!(kept_taxis.life().memory.occupied(), 0);
        assert_eq!(kept_taxis.life().spatial.occupied(), 0);

        let all = forgotten(Learned::ALL);
        let is = all.life();
        assert_eq!(is.memory.occupied(), 0);
        assert_eq!(is.spatial.occupied(), 0);
        assert_eq!(is.taxis, Taxis::new());
        assert_eq!(is.age, was.age);
        assert_eq!(is.physiology, was.physiology);
        assert_eq!(is.slow, was.slow);
        assert_eq!(is.relief_trend, was.relief_trend);
        assert_eq!(
            is.coupling_state, was.coupling_state,
            "same cell, same gauge"
        );
    }
}
