//! Invariant: the core has no privileged channel semantics.
//! - Permuting sensor channels together with the schema and couplings gives
//!   the same actions for the same seed.
//! - Permuting actuator channels together with the schema gives the same
//!   actions, permuted the same way, and the same memory, action noise
//!   included. Identical actuators (the reference body's two motors, its
//!   three LEDs) cannot be told apart by anything, so among them the
//!   correspondence is by rank: the k-th of a kind before is the k-th after.
//! - Renaming channels changes nothing.
//! - The core's source names no channel.

use emergent_firmware::frame::SensorFrame;
use emergent_firmware::organism::coupling::{ChargeSource, Transform};
use emergent_firmware::organism::{Organism, OrganismConfig};
use emergent_firmware::schema::{ActuatorChannel, ChannelName};
use emergent_properties::{A, S, any_frames, config, frames, plausible_frame};
use proptest::prelude::*;

fn permute_index(c: &mut u8, perm: &[usize]) {
    *c = perm[usize::from(*c)] as u8;
}

type Small = Organism<S, A, 256>;

/// `map[old]` = the position in `after` of actuator `old` of `before`,
/// identical actuators matched in order.
fn by_rank(before: &[ActuatorChannel], after: &[ActuatorChannel]) -> Vec<usize> {
    let mut taken = vec![false; after.len()];
    before
        .iter()
        .map(|ch| {
            let new = (0..after.len())
                .find(|&j| !taken[j] && after[j].descriptor_hash() == ch.descriptor_hash())
                .expect("a permutation keeps every actuator");
            taken[new] = true;
            new
        })
        .collect()
}

/// Two organisms, configured from `a` and from `b`.
fn configured_pair(
    a: &OrganismConfig<S, A>,
    b: &OrganismConfig<S, A>,
) -> Result<(Small, Small), TestCaseError> {
    let (mut x, mut y) = (Small::new(), Small::new());
    prop_assert!(x.configure(a).is_ok());
    prop_assert!(y.configure(b).is_ok());
    Ok((x, y))
}

/// A plausible prefix of `base`'s body (so the loop really learns), then
/// anything.
fn learning_stream(
    base: &OrganismConfig<S, A>,
    plausible: u32,
    raw: &[[i16; S]],
) -> Vec<SensorFrame<S>> {
    (0..plausible)
        .map(|t| plausible_frame(base, t))
        .chain(frames(raw))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn permuting_channels_with_their_schema_gives_the_same_actions(
        perm in Just((0..S).collect::<Vec<_>>()).prop_shuffle(),
        raw in any_frames(120),
        plausible in 0u32..300,
        seed in any::<u64>(),
    ) {
        let base = config(seed);
        // perm[old] = new position of channel `old`.
        let mut permuted = base.clone();
        for (old, ch) in base.schema.sensors.iter().enumerate() {
            permuted.schema.sensors[perm[old]] = ch.clone();
        }
        for c in permuted.couplings.iter_mut() {
            match &mut c.transform {
                Transform::Linear { channel }
                | Transform::Onset { channel, .. }
                | Transform::Pain { channel, .. } => permute_index(channel, &perm),
                Transform::ArcTangentEnergy { current, charge, .. } => {
                    permute_index(current, &perm);
                    if let ChargeSource::Channel { channel, .. } = charge {
                        permute_index(channel, &perm);
                    }
                }
                Transform::FuelGauge(g) => {
                    permute_index(&mut g.voltage, &perm);
                    permute_index(&mut g.current, &perm);
                }
            }
        }
        let (mut a, mut b) = configured_pair(&base, &permuted)?;
        let stream = learning_stream(&base, plausible, &raw);
        for f in &stream {
            let mut g = *f;
            for (old, new) in perm.iter().enumerate() {
                g.counts[*new] = f.counts[old];
            }
            prop_assert_eq!(a.tick(f), b.tick(&g));
        }
        prop_assert_eq!(a.life().memory.occupied(), b.life().memory.occupied());
    }

    #[test]
    fn permuting_actuators_with_their_schema_permutes_the_actions(
        perm in Just((0..A).collect::<Vec<_>>()).prop_shuffle(),
        raw in any_frames(120),
        plausible in 0u32..300,
        seed in any::<u64>(),
    ) {
        let base = config(seed);
        let active = base.schema.actuators.len();
        prop_assume!(perm[..active].iter().all(|p| *p < active));
        let mut permuted = base.clone();
        for (old, ch) in base.schema.actuators.iter().enumerate() {
            permuted.schema.actuators[perm[old]] = ch.clone();
        }
        let perm = by_rank(&base.schema.actuators, &permuted.schema.actuators);
        let (mut a, mut b) = configured_pair(&base, &permuted)?;
        let stream = learning_stream(&base, plausible, &raw);
        for f in &stream {
            let x = a.tick(f);
            let y = b.tick(f);
            for (old, new) in perm.iter().enumerate().take(active) {
                prop_assert_eq!(x.counts[old], y.counts[*new], "tick {} actuator {}", f.tick, old);
            }
        }
        prop_assert_eq!(a.life().memory.occupied(), b.life().memory.occupied());
        prop_assert_eq!(a.life().spatial.occupied(), b.life().spatial.occupied());
    }

    #[test]
    fn renaming_channels_changes_nothing(raw in any_frames(200), seed in any::<u64>(), tag in "[a-z]{1,16}") {
        let base = config(seed);
        let mut renamed = base.clone();
        for ch in renamed.schema.sensors.iter_mut() {
            ch.name = ChannelName::try_from(tag.as_str()).unwrap_or_default();
        }
        for ch in renamed.schema.actuators.iter_mut() {
            ch.name.clear();
        }
        prop_assert_eq!(base.schema.fingerprint(), renamed.schema.fingerprint());
        let (mut a, mut b) = configured_pair(&base, &renamed)?;
        for f in frames(&raw) {
            prop_assert_eq!(a.tick(&f), b.tick(&f));
        }
    }
}

/// Words that would mean the core knows what a channel is.
const CHANNEL_WORDS: &[&str] = &[
    "battery",
    "volt",
    "dock",
    "charger",
    "bump",
    "light",
    "lamp",
    "rssi",
    "motor",
    "wheel",
    "led",
    "photodiode",
    "distance",
    "tof",
    "imu",
    "gyro",
    "accel",
    "ina219",
    "mpu",
    "microphone",
];

#[test]
fn the_core_source_names_no_channel() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../firmware/src");
    let mut files = vec![
        root.join("life_state.rs"),
        root.join("snapshot.rs"),
        root.join("schema.rs"),
        root.join("frame.rs"),
        root.join("fixed_point.rs"),
    ];
    for entry in std::fs::read_dir(root.join("organism")).expect("organism sources") {
        files.push(entry.expect("dir entry").path());
    }
    let mut offences = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file).expect("readable source");
        // Only the shipped code: stop at the unit tests, skip comments.
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        for (n, line) in code.lines().enumerate() {
            let line = line.trim_start();
            if line.starts_with("//") {
                continue;
            }
            let lower = line.to_lowercase();
            for word in CHANNEL_WORDS {
                // Whole identifiers only: `range` in `out_of_range` is fine.
                let named = lower
                    .split(|c: char| !c.is_ascii_alphanumeric())
                    .any(|token| token == *word);
                if named {
                    offences.push(format!("{}:{}: {word}: {line}", file.display(), n + 1));
                }
            }
        }
    }
    assert!(files.len() > 10, "the scan found the core's files");
    assert!(
        offences.is_empty(),
        "the core names channels:\n{}",
        offences.join("\n")
    );
}
