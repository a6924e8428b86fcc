//! Invariant: hostile sensor counts (extremes, constants, alternation,
//! noise) never yield an action outside the schema's safety envelope or
//! rate limit, and never break physiology bounds. (Non-finite physical
//! values never reach the core: the rig's body adapter clamps them.)

use emergent_firmware::fixed_point::{ONE, ZERO};
use emergent_properties::{config, frames, hostile_frames, organism};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn hostile_frames_never_push_actions_out_of_bounds(raw in hostile_frames(), seed in any::<u64>()) {
        let cfg = config(seed);
        let mut o = organism::<128>(seed);
        let mut previous: Vec<i32> = cfg
            .schema
            .actuators
            .iter()
            .map(|a| ((i32::from(a.min) + i32::from(a.max)) / 2).clamp(i32::from(a.safe_min), i32::from(a.safe_max)))
            .collect();
        for f in frames(&raw) {
            let out = o.tick(&f);
            prop_assert_eq!(out.tick, f.tick);
            for (i, a) in cfg.schema.actuators.iter().enumerate() {
                let c = i32::from(out.counts[i]);
                prop_assert!((i32::from(a.safe_min)..=i32::from(a.safe_max)).contains(&c), "{} outside envelope", c);
                prop_assert!((c - previous[i]).abs() <= i32::from(a.rate_limit), "rate limit broken");
                previous[i] = c;
            }
            for v in o.life().physiology.values {
                prop_assert!((ZERO..=ONE).contains(&v));
            }
            prop_assert!(o.last_tick().fuzz >= cfg.params.noise_floor);
        }
    }
}
