//! The firmware's supply as the lockstep sees it: powered or not, since
//! when it has been dark and unrescued, and what a forgetful organism is
//! reborn as.
//!
//! What it must not know: the twin's rail (the lockstep follows it and
//! tells this what happened). Invariant: `dark_for_s` is `Some` only while
//! unpowered and not yet rescued.

use emergent_firmware::organism::{Learned, OrganismConfig};

use crate::body_adapter::{ACTUATORS, SENSORS};
use crate::life::forgetting;
use crate::link::{Boot, Link, LinkError};

/// The firmware's supply as the loop sees it.
pub(super) struct Power {
    pub(super) powered: bool,
    /// When the rail went down, while no one has rescued the robot.
    dark_since_s: Option<f64>,
    /// What a boot after a brownout keeps.
    rebirth: Rebirth,
}

/// What a boot after a brownout puts over the board's own snapshot.
pub(super) enum Rebirth {
    /// Nothing: the board resumes its life.
    Resumes,
    /// This newborn life.
    Newborn(Vec<u8>),
    /// The board's own life with what it learned forgotten, in this body.
    Forgetting(Box<OrganismConfig<SENSORS, ACTUATORS>>),
}

impl Power {
    pub(super) fn new(rebirth: Rebirth) -> Self {
        Self {
            powered: true,
            dark_since_s: None,
            rebirth,
        }
    }

    /// Boots `link`'s board after a brownout and gives it the life its
    /// [`Rebirth`] says.
    pub(super) fn power_on(&self, link: &mut dyn Link) -> Result<Boot, LinkError> {
        let boot = link.power_on()?;
        match &self.rebirth {
            Rebirth::Resumes => Ok(boot),
            Rebirth::Newborn(blob) => {
                link.restore_life(blob)?;
                Ok(Boot {
                    restored: false,
                    ..boot
                })
            }
            Rebirth::Forgetting(config) => {
                let life = link.life_state()?;
                // A comparator keeps no life, so it has nothing to forget.
                if !life.is_empty() {
                    link.restore_life(&forgetting(&life, Learned::ALL, config)?)?;
                }
                Ok(boot)
            }
        }
    }

    pub(super) fn brownout(&mut self, sim_s: f64) {
        self.powered = false;
        self.dark_since_s = Some(sim_s);
    }

    pub(super) fn boot(&mut self) {
        self.powered = true;
        self.dark_since_s = None;
    }

    pub(super) fn rescued(&mut self) {
        self.dark_since_s = None;
    }

    /// How long the robot has been dark and unrescued at `sim_s`.
    pub(super) fn dark_for_s(&self, sim_s: f64) -> Option<f64> {
        match (self.powered, self.dark_since_s) {
            (false, Some(since)) => Some(sim_s - since),
            _ => None,
        }
    }
}
