//! Where the firmware runs. The rig talks to it only through [`Link`]:
//! configure it, hand it a sensor frame, get the action frame of the same
//! tick back, cut and restore its power, and move its life state in and
//! out. A serial backend slots in beside the native one.
//!
//! What a link must not do: pass anything to the firmware but the run's
//! configuration, sensor frames and life-state blobs.

pub mod board_emu;
pub mod board_log;
pub mod budget;
pub mod faults;
pub mod native;
pub mod qemu;
pub mod serial;

use emergent_firmware::frame::{ActionFrame, SensorFrame};
use emergent_firmware::organism::OrganismConfig;

use crate::body_adapter::{ACTUATORS, SENSORS};

/// What the firmware exposes of one tick beside its action, for telemetry
/// only. A backend that cannot see inside the board leaves it `None`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Introspection {
    /// Physiology, in [`crate::signals::VARIABLES`] order.
    pub physiology: [f32; 7],
    /// Drives, same order.
    pub drives: [f32; 7],
    /// Noise scale.
    pub fuzz: f32,
}

/// The answer to one sensor frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickAnswer {
    /// The action frame, with the tick's measured cost.
    pub action: ActionFrame<ACTUATORS>,
    /// Inside view, where the backend has one.
    pub introspection: Option<Introspection>,
}

/// What a boot did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Boot {
    /// Whether a flash snapshot was restored.
    pub restored: bool,
    /// Organism age after the boot, ticks.
    pub age_ticks: u32,
}

/// Why a link failed.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The board refused the configuration.
    #[error("the board refused the configuration: {0}")]
    Configuration(String),
    /// A tick was asked of an unpowered or unconfigured board.
    #[error("the board is not running (unpowered or unconfigured)")]
    NotRunning,
    /// A life-state blob could not be restored.
    #[error("the life state could not be restored: {0:?}")]
    LifeState(emergent_firmware::life_state::DecodeError),
    /// The QEMU board could not be started or steered.
    #[error(transparent)]
    Qemu(#[from] qemu::QemuError),
    /// The board cannot run this scenario: another protocol version, or a
    /// build too small for the body. Bad input, not a link fault.
    #[error("the board cannot run this body: {0}")]
    BoardIncompatible(String),
    /// The board kept resetting while the host brought it back.
    #[error("the board reset {resets} times in a row while the host was bringing it back")]
    ResetLoop {
        /// Resets counted.
        resets: u32,
    },
    /// A board brought back from a reset answered a replayed frame with
    /// another action than the first time.
    #[error("the board, brought back from a reset, answered tick {tick} with another action")]
    Diverged {
        /// The tick of the replayed frame.
        tick: u32,
    },
    /// The board did not answer, through every retransmission: it is
    /// silent, or (with damaged frames) babbling.
    #[error(
        "the board gave no {waiting_for} in {waited_ms} ms of {attempts} attempts \
         ({damaged_frames} damaged frames came in during the run)"
    )]
    Silent {
        /// What the host was waiting for.
        waiting_for: &'static str,
        /// How long the exchange went without progress, milliseconds.
        waited_ms: u64,
        /// Transmissions made.
        attempts: u32,
        /// Frames from the board that did not decode, over the run.
        damaged_frames: u64,
    },
    /// The port failed or closed (a cable pulled, a board process gone).
    #[error("the serial port was lost")]
    PortLost(#[source] std::io::Error),
    /// The port went away and did not come back in time.
    #[error("the port went away and did not come back within {waited_ms} ms")]
    PortGone {
        /// How long the host waited, milliseconds.
        waited_ms: u64,
        /// The failure that took it away.
        #[source]
        source: std::io::Error,
    },
    /// The board refused a message it should have taken.
    #[error("the board refused a message: {code:?} (context {context})")]
    BoardRefused {
        /// The board's reason.
        code: emergent_firmware::wire::ErrorCode,
        /// Where, as the board reports it.
        context: u32,
    },
    /// A message did not encode (a body beyond the wire maxima).
    #[error("a message does not fit the wire format: {0:?}")]
    Encode(emergent_firmware::wire::WireError),
}

impl LinkError {
    /// Whether the error is the scenario's fault (exit 2) rather than the
    /// link's (exit 3).
    pub fn is_bad_input(&self) -> bool {
        matches!(self, Self::BoardIncompatible(_))
    }
}

/// A place the firmware runs.
pub trait Link {
    /// Configures a run; the board starts a newborn life, or restores its
    /// flash snapshot if it has one ([`Boot::restored`] says which).
    fn configure(&mut self, config: &OrganismConfig<SENSORS, ACTUATORS>)
    -> Result<Boot, LinkError>;

    /// One lockstep tick.
    fn tick(&mut self, frame: &SensorFrame<SENSORS>) -> Result<TickAnswer, LinkError>;

    /// The supply fails: RAM is lost, flash is kept (a write under way may
    /// be torn).
    fn power_off(&mut self);

    /// The supply returns: the board boots and restores its newest valid
    /// snapshot.
    fn power_on(&mut self) -> Result<Boot, LinkError>;

    /// The whole life state as a blob.
    fn life_state(&mut self) -> Result<Vec<u8>, LinkError>;

    /// Replaces the life with one from a blob.
    fn restore_life(&mut self, blob: &[u8]) -> Result<(), LinkError>;

    /// How the serial line has fared, for the run's summary; a link with
    /// no line has none.
    fn serial_stats(&self) -> Option<serial::SerialStats> {
        None
    }

    /// The lines the board logged since the last call, oldest first; a
    /// link with no board has none.
    fn take_board_logs(&mut self) -> Vec<crate::signals::BoardLog> {
        Vec::new()
    }

    /// How the organism's memory is doing, asked between ticks (the rig
    /// asks about once a simulated second); `None` where the backend cannot
    /// tell (a comparator has no memory).
    fn memory_health(&mut self) -> Option<emergent_firmware::organism::health::MemoryHealth> {
        None
    }
}
