//! The firmware's supply as the lockstep sees it: powered or not, since
//! when it has been dark and unrescued, and the newborn life a forgetful
//! organism is reborn as.
//!
//! What it must not know: the twin's rail (the lockstep follows it and
//! tells this what happened). Invariant: `dark_for_s` is `Some` only while
//! unpowered and not yet rescued.

/// The firmware's supply as the loop sees it.
pub(super) struct Power {
    pub(super) powered: bool,
    /// When the rail went down, while no one has rescued the robot.
    dark_since_s: Option<f64>,
    /// What a forgetful organism is reborn as after each brownout.
    pub(super) newborn: Option<Vec<u8>>,
}

impl Power {
    pub(super) fn new(newborn: Option<Vec<u8>>) -> Self {
        Self {
            powered: true,
            dark_since_s: None,
            newborn,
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
