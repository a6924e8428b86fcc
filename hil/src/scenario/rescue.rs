//! The `[rescue]` table: what a caretaker does after a brownout.
//!
//! What it must not know: how the loop carries a rescue out (that is the
//! power module's job); this is only the policy.
//!
//! Invariants: a resolved policy has a finite, non-negative `after_s`.

use serde::Deserialize;

/// What happens after the robot browns out.
#[derive(Clone, Debug, PartialEq, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RescuePolicy {
    /// Nobody comes: the robot stays dark (unless its cell recovers).
    #[default]
    None,
    /// After `after_s` seconds dark, someone puts the robot on the dock.
    Caretaker {
        /// Delay after the brownout, seconds.
        after_s: f64,
    },
    /// After `after_s` seconds dark, someone swaps in a full battery.
    BatterySwap {
        /// Delay after the brownout, seconds.
        after_s: f64,
    },
}

impl RescuePolicy {
    /// The delay, if someone comes at all.
    pub fn after_s(&self) -> Option<f64> {
        match self {
            RescuePolicy::None => None,
            RescuePolicy::Caretaker { after_s } | RescuePolicy::BatterySwap { after_s } => {
                Some(*after_s)
            }
        }
    }
}
