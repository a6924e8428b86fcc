//! The native backend: the firmware core compiled for the host, with the
//! robot's NOR flash chip from the twin and the firmware's own snapshot
//! writer. It runs exactly the code a board runs, minus the UART.
//!
//! Invariants: a power cut loses everything but the flash; a boot restores
//! the newest valid snapshot; the organism never moves through the stack
//! (it lives in a `Box`, as it lives in a `static` on a board).

use emergent_firmware::frame::SensorFrame;
use emergent_firmware::life_state;
use emergent_firmware::organism::{Organism, OrganismConfig};
use emergent_firmware::snapshot::{self, SnapshotLayout, SnapshotWriter};
use emergent_firmware::wire;
use emergent_twin::flash::RobotFlash;

use super::{Boot, Introspection, Link, LinkError, TickAnswer};
use crate::body_adapter::{ACTUATORS, SENSORS};

/// Contingency capacity of the native build: the firmware's default.
pub const CAPACITY: usize = emergent_firmware::organism::DEFAULT_CAPACITY;

/// The organism of the native build.
pub type NativeOrganism = Organism<SENSORS, ACTUATORS, CAPACITY>;

/// Where snapshots live on the robot's flash: two 40 KiB slots.
pub const LAYOUT: SnapshotLayout = SnapshotLayout {
    base: 0,
    slot_len: 40 * 1024,
};

/// The firmware, natively.
pub struct NativeLink {
    organism: Box<NativeOrganism>,
    config: Option<OrganismConfig<SENSORS, ACTUATORS>>,
    flash: RobotFlash,
    writer: SnapshotWriter,
    snapshot_every_ticks: u32,
    powered: bool,
}

impl NativeLink {
    /// A board with blank flash that snapshots every `snapshot_every_ticks`.
    pub fn new(snapshot_every_ticks: u32) -> Result<Self, LinkError> {
        let flash = RobotFlash::new(2 * LAYOUT.slot_len as usize)
            .map_err(|e| LinkError::Configuration(format!("flash layout: {e}")))?;
        Ok(Self {
            organism: Box::new(Organism::new()),
            config: None,
            flash,
            writer: SnapshotWriter::new(LAYOUT, None),
            snapshot_every_ticks: snapshot_every_ticks.max(1),
            powered: true,
        })
    }

    /// The organism, for tests and inspection.
    pub fn organism(&self) -> &NativeOrganism {
        &self.organism
    }

    fn boot(&mut self) -> Result<Boot, LinkError> {
        let config = self.config.as_ref().ok_or(LinkError::NotRunning)?;
        *self.organism = Organism::new();
        self.organism
            .configure(config)
            .map_err(|e| LinkError::Configuration(format!("{e:?}")))?;
        let restored = snapshot::restore_latest(&mut *self.organism, &mut self.flash, &LAYOUT);
        self.writer = SnapshotWriter::new(LAYOUT, snapshot::latest(&mut self.flash, &LAYOUT));
        Ok(Boot {
            restored: restored.is_some(),
            age_ticks: self.organism.age(),
        })
    }
}

impl Link for NativeLink {
    fn configure(
        &mut self,
        config: &OrganismConfig<SENSORS, ACTUATORS>,
    ) -> Result<Boot, LinkError> {
        // Through the wire encoding a board receives, so the native and
        // serial backends cannot drift apart.
        let mut bytes = [0u8; wire::MAX_CONFIG_LEN];
        let refused = |e: wire::WireError| LinkError::Configuration(format!("{e:?}"));
        let n = wire::encode_config(config, &mut bytes).map_err(refused)?;
        let mut received = OrganismConfig::empty();
        wire::decode_config_into(&bytes[..n], &mut received).map_err(refused)?;
        self.config = Some(received);
        self.powered = true;
        self.boot()
    }

    fn tick(&mut self, frame: &SensorFrame<SENSORS>) -> Result<TickAnswer, LinkError> {
        if !self.powered || self.config.is_none() {
            return Err(LinkError::NotRunning);
        }
        let action = self.organism.tick(frame);
        // Snapshots go on in the background, a bounded step per tick; a
        // flash error abandons one and the next period starts another.
        if self
            .organism
            .age()
            .is_multiple_of(self.snapshot_every_ticks)
            && !self.writer.busy()
        {
            self.writer.begin();
        }
        let _ = self.writer.step(&*self.organism, &mut self.flash);
        let last = self.organism.last_tick();
        let life = self.organism.life();
        let f = |x: emergent_firmware::fixed_point::Fx| x.to_num::<f32>();
        Ok(TickAnswer {
            action,
            introspection: Some(Introspection {
                physiology: life.physiology.values.map(f),
                drives: last.drives.values.map(f),
                fuzz: f(last.fuzz),
            }),
        })
    }

    fn memory_health(&mut self) -> Option<emergent_firmware::organism::health::MemoryHealth> {
        self.powered.then(|| self.organism.memory_health())
    }

    fn power_off(&mut self) {
        self.powered = false;
        self.flash.power_off();
        *self.organism = Organism::new();
    }

    fn power_on(&mut self) -> Result<Boot, LinkError> {
        self.flash.power_on();
        self.powered = true;
        self.boot()
    }

    fn life_state(&mut self) -> Result<Vec<u8>, LinkError> {
        encode_life(&self.organism, 0)
    }

    fn restore_life(&mut self, blob: &[u8]) -> Result<(), LinkError> {
        life_state::restore(&mut *self.organism, &mut &blob[..]).map_err(LinkError::LifeState)?;
        // Put it on flash at once, so a brownout before the next periodic
        // snapshot does not fall back to an older life.
        self.writer.begin();
        while self.writer.busy() {
            if self.writer.step(&*self.organism, &mut self.flash).is_err() {
                break;
            }
        }
        Ok(())
    }
}

/// The whole life of `organism` as a blob with snapshot number `sequence`.
///
/// # Errors
/// [`LinkError::Configuration`] if it does not encode.
pub fn encode_life(organism: &NativeOrganism, sequence: u32) -> Result<Vec<u8>, LinkError> {
    let mut blob = vec![0u8; life_state::max_blob_len(SENSORS, ACTUATORS, CAPACITY)];
    let n = life_state::encode(organism, sequence, &mut blob)
        .map_err(|e| LinkError::Configuration(format!("{e:?}")))?;
    blob.truncate(n);
    Ok(blob)
}
