//! Battery power monitor (a shunt monitor on the cell's lead).
//!
//! Law: it sees the cell's terminal voltage and current (positive discharging,
//! negative while the dock charges), plus the supply ripple the motors' PWM
//! puts on both, which grows with motor current.
//!
//! Must not know: the monitor chip's registers or LSB. Invariant: two readings,
//! voltage then current.

use super::SenseContext;
use crate::world::config::PowerMonitorParams;
use crate::world::noise::NoiseStream;

#[derive(Debug, Clone)]
pub(super) struct PowerMonitor {
    p: PowerMonitorParams,
}

impl PowerMonitor {
    pub(super) fn new(p: &PowerMonitorParams) -> Self {
        Self { p: p.clone() }
    }

    pub(super) fn read(&mut self, ctx: &SenseContext<'_>, s: &mut NoiseStream) -> [f32; 2] {
        let motor_a: f32 = ctx.power.motor_current_a.iter().map(|i| i.abs()).sum();
        let v = ctx.power.battery_v + ctx.noise(s, self.p.voltage_ripple_v);
        let i = ctx.power.battery_current_a
            + ctx.noise(s, self.p.motor_current_ripple * motor_a + 1.0e-4);
        [v, i]
    }
}
