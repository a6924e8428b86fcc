//! The organism: the homeostatic core loop, run once per sensor frame.
//!
//! 1. sense: clamp each count into its channel's range, normalise to [0, 1];
//! 2. physiology: couplings feed the seven variables ([`physiology`]);
//! 3. drives: band deviations ([`drives`]);
//! 4. observe and learn: the contingency from last tick's action delta to
//!    this tick's sensor delta ([`contingency_memory`]), credit traced back
//!    over recent contingencies ([`eligibility_traces`]), place values
//!    propagated across transitions ([`spatial_memory`]);
//! 5. act: per actuator, `a = clamp(ρ·a' + (1−ρ)·drift + q·fuzz·√(1−ρ²)·ε +
//!    contingency bias + spatial bias)`, then range, safety envelope and
//!    rate limit. `q` is run-and-tumble: each variable keeps a trend (its
//!    filtered relief per tick); while the variable in charge (the
//!    dominant drive, or a need still being fed: `in_charge`) is
//!    relieved, `q` falls toward `1 − stay_quieting`, so the robot grows
//!    quiet and its baseline (persistence toward the drift) holds its
//!    course; while it stays unrelieved, `q` rises by up to `tumble_gain`
//!    times its drive. It follows one variable, never the sum, which a
//!    novelty spike would swamp.
//!
//! Credit is actor-critic: the TD error `δ = r + critic_weight·(V(here) −
//! V(before))`, with `r` the drive improvement and `V` the place values of
//! [`spatial_memory`], credits the traced contingencies every tick, so a
//! move into a more valuable place is reinforced on the way, not only when
//! the drive itself moves, and a move out of one is pushed away. The same
//! TD error trains the [`taxis`] actor, which steers by the imbalance of
//! mirrored senses.
//!
//! What it must not know: what any channel means. It reads indices,
//! descriptors and the coupling table; it never reads a channel name.
//!
//! Invariants: a tick never allocates and does bounded work (one
//! contingency set to learn, one to bias, the place cells, one trace ring);
//! the same configuration and seed give the same actions bit for bit;
//! every action count lies inside its actuator's envelope and rate limit.

pub mod action_code;
pub mod contingency_memory;
pub mod coupling;
pub mod drives;
pub mod eligibility_traces;
pub mod health;
pub mod keys;
pub mod params;
pub mod physiology;
pub mod rng;
pub mod spatial_memory;
pub mod taxis;

use crate::fixed_point::{Fx, ONE, ZERO, filter_gain, ratio, sqrt, unit};
use crate::frame::{ActionFrame, SensorFrame};
use crate::schema::{ActuatorChannel, BodySchema, SchemaError};
use contingency_memory::{ContingencyKey, ContingencyMemory, DecayTable};
use coupling::{Coupling, CouplingError, MAX_COUPLINGS, Mode, VARIABLES, Variable};
use drives::Drives;
use eligibility_traces::{EligibilityTraces, TraceEntry, TraceWeights};
use heapless::Vec;
use keys::KeySum;
use params::{Ablations, OrganismParams};
use physiology::{Physiology, PhysiologyGains, PhysiologyInputs, PhysiologyRates};
use rng::Rng;
use spatial_memory::{SpatialMemory, TdParams};
use taxis::{CONTEXTS, MirrorPairs, Taxis};

/// The contingency capacity every board and the native link build with:
/// 40 sets of 16 ways. At 640 a full memory's life-state blob fits the
/// 16 KiB a flash snapshot slot may take (about 14.8 KB; 1024 entries took
/// 22.4 KB), and on tuning seeds 1–3 (four hours) the organism docked
/// itself, needed rescues and stalled as at 1024 (5 against 6 self-docks, 2
/// against 3 rescues, stall 0.19 both).
pub const DEFAULT_CAPACITY: usize = 640;

/// The taxis weights return toward the kept ones once in this many ticks:
/// a return of hours per tick is below Q16.16's step.
const TAXIS_RETURN_EVERY: u32 = 64;

/// Relief trends and the mean change are kept times this: a charging cell
/// moves energy about one Q16.16 step per tick, and a slow mean's steps
/// are smaller still.
pub const TREND_SCALE: i32 = 4096;

/// Everything a run configures: the body, its couplings, the numbers, the
/// switches and the seed. The serial link carries exactly this.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OrganismConfig<const S: usize, const A: usize> {
    /// The body.
    pub schema: BodySchema<S, A>,
    /// Which channels feed which variables.
    pub couplings: Vec<Coupling, MAX_COUPLINGS>,
    /// The loop's numbers.
    pub params: OrganismParams,
    /// Mechanisms switched off.
    pub ablations: Ablations,
    /// Seed of the organism's random stream.
    pub seed: u64,
}

impl<const S: usize, const A: usize> OrganismConfig<S, A> {
    /// A body with no channels and default parameters.
    pub const fn empty() -> Self {
        Self {
            schema: BodySchema::empty(),
            couplings: Vec::new(),
            params: OrganismParams::DEFAULT,
            ablations: Ablations {
                no_noise: false,
                frozen_contingencies: false,
                cleared_spatial: false,
                flat_drives: false,
                masked_channels: 0,
                randomised_channels: 0,
                energy_decoupled: false,
                no_trend_stay: false,
                no_critic: false,
                no_taxis: false,
            },
            seed: 0,
        }
    }
}

/// Why a configuration was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConfigError {
    /// The body schema is inconsistent.
    Schema(SchemaError),
    /// A coupling is inconsistent with the body.
    Coupling(CouplingError),
    /// A parameter is outside its range.
    Params(params::ParamError),
}

/// Numbers derived from the configuration once, so the tick needs no
/// transcendental functions.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Derived<const S: usize, const A: usize> {
    descriptor: [u32; S],
    /// The actuators in the order they draw their action noise: by
    /// descriptor, then index. A permuted body draws the same noise for
    /// the same actuator; identical actuators, which nothing can tell
    /// apart, draw in index order.
    noise_order: [u8; A],
    coupling_gain: [Fx; MAX_COUPLINGS],
    physiology: PhysiologyGains,
    decay: DecayTable,
    traces: TraceWeights,
    innovation: Fx,
    place_gain: Fx,
    change_gain: Fx,
    trend_gain: Fx,
    /// Gain of the advantage baseline (0: none).
    advantage_gain: Fx,
    /// Gain of the taxis weights' return toward the kept ones, applied
    /// every [`TAXIS_RETURN_EVERY`] ticks (0: none).
    taxis_return_gain: Fx,
    /// Bit i set: channel i enters contingency keys.
    keyed: u32,
    /// The mirrored channel pairs the taxis actor steers by.
    pairs: MirrorPairs,
    /// Bit v set: variable v is fed from outside, by a level coupling.
    fed: u8,
}

impl<const S: usize, const A: usize> Derived<S, A> {
    const fn empty() -> Self {
        Self {
            descriptor: [0; S],
            noise_order: [0; A],
            coupling_gain: [ZERO; MAX_COUPLINGS],
            physiology: PhysiologyGains {
                level: [ZERO; VARIABLES],
                arousal: ZERO,
                curiosity: ZERO,
            },
            decay: DecayTable::NONE,
            traces: TraceWeights::NONE,
            innovation: ZERO,
            place_gain: ZERO,
            change_gain: ZERO,
            trend_gain: ZERO,
            advantage_gain: ZERO,
            taxis_return_gain: ZERO,
            keyed: 0,
            pairs: MirrorPairs::NONE,
            fed: 0,
        }
    }

    fn of(config: &OrganismConfig<S, A>) -> Self {
        let p = &config.params;
        let mut descriptor = [0; S];
        for (d, ch) in descriptor.iter_mut().zip(&config.schema.sensors) {
            *d = ch.descriptor_hash();
        }
        let mut coupling_gain = [ZERO; MAX_COUPLINGS];
        for (k, c) in coupling_gain.iter_mut().zip(&config.couplings) {
            *k = c.precomputed_gain();
        }
        let rho = p.persistence.clamp(ZERO, ONE);
        let pairs = MirrorPairs::of(&config.schema.sensors, &descriptor);
        Self {
            descriptor,
            noise_order: noise_order(&config.schema.actuators),
            coupling_gain,
            physiology: PhysiologyGains {
                level: p.level_tau_ticks.map(filter_gain),
                arousal: filter_gain(p.arousal_tau_ticks),
                curiosity: filter_gain(p.curiosity_tau_ticks),
            },
            decay: DecayTable::new(p.decay, p.unmatched_decay_factor),
            traces: TraceWeights::new(p.trace_lambda),
            innovation: sqrt(ONE - rho * rho),
            place_gain: filter_gain(p.place_tau_ticks),
            change_gain: filter_gain(p.change_mean_tau_ticks),
            trend_gain: filter_gain(p.trend_tau_ticks),
            advantage_gain: gain_or_off(p.advantage_tau_ticks),
            taxis_return_gain: gain_or_off(p.taxis_return_tau_ticks / TAXIS_RETURN_EVERY as i32),
            keyed: config
                .schema
                .sensors
                .iter()
                .enumerate()
                .filter(|(_, c)| p.key_max_rate_hz == 0 || c.rate_hz <= p.key_max_rate_hz)
                .fold(0, |m, (i, _)| m | 1 << i),
            pairs,
            fed: config
                .couplings
                .iter()
                .filter(|c| c.mode == Mode::Level)
                .filter(|c| !(config.ablations.energy_decoupled && c.target == Variable::Energy))
                .fold(0, |m, c| m | 1 << c.target.index()),
        }
    }
}

/// Everything the organism has lived: the part a life-state blob carries.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Life<const S: usize, const A: usize, const C: usize> {
    /// Ticks alive.
    pub age: u32,
    /// The slow variables.
    pub physiology: Physiology,
    /// Per coupling row: its transform's state (pain charge, coulombs).
    pub coupling_state: [Fx; MAX_COUPLINGS],
    /// Per channel: last tick's normalised value.
    pub previous: [Fx; S],
    /// Per channel: the slow reading (place cells, taxis, change).
    pub slow: [Fx; S],
    /// Running mean of the per-tick sensor change × [`TREND_SCALE`]: over
    /// two minutes a step is far below one Q16.16 step, and unscaled the
    /// mean never left 0 (so boredom never grew).
    pub change_mean: Fx,
    /// Per actuator: last tick's command in counts.
    pub previous_counts: [i16; A],
    /// Code of last tick's action delta.
    pub previous_action_code: u16,
    /// Context last tick.
    pub previous_context: u16,
    /// Total drive last tick.
    pub previous_total_drive: Fx,
    /// Each variable's trend: its filtered relief per tick (its move the
    /// way its band needs, [`params::Band::need`]) × [`TREND_SCALE`].
    pub relief_trend: [Fx; VARIABLES],
    /// Place value of last tick's cell (the critic's last estimate).
    pub previous_value: Fx,
    /// The variable in charge last tick, plus one (0: none); also the
    /// taxis actor's context.
    pub previous_in_charge: u8,
    /// The learned taxis.
    pub taxis: Taxis<A>,
    /// Per taxis context: the running mean of the TD error, the baseline
    /// the advantage is measured from.
    pub td_baseline: [Fx; CONTEXTS],
    /// Energy and fatigue cost of last tick's action.
    pub effort: (Fx, Fx),
    /// The random stream.
    pub rng: Rng,
    /// Contingencies.
    pub memory: ContingencyMemory<C>,
    /// Recent contingencies, for credit.
    pub traces: EligibilityTraces,
    /// Places.
    pub spatial: SpatialMemory<A>,
}

impl<const S: usize, const A: usize, const C: usize> Life<S, A, C> {
    /// A newborn with the given random stream.
    pub const fn newborn(rng: Rng) -> Self {
        Self {
            age: 0,
            physiology: Physiology::NEWBORN,
            coupling_state: [ZERO; MAX_COUPLINGS],
            previous: [ZERO; S],
            slow: [ZERO; S],
            change_mean: ZERO,
            previous_counts: [0; A],
            previous_action_code: 0,
            previous_context: 0,
            previous_total_drive: ZERO,
            relief_trend: [ZERO; VARIABLES],
            previous_value: ZERO,
            previous_in_charge: 0,
            taxis: Taxis::new(),
            td_baseline: [ZERO; CONTEXTS],
            effort: (ZERO, ZERO),
            rng,
            memory: ContingencyMemory::new(),
            traces: EligibilityTraces::EMPTY,
            spatial: SpatialMemory::new(),
        }
    }

    /// Forgets what was learned in the stores `what` names and keeps what
    /// was lived through (age, physiology, slow readings, trends, the
    /// random stream): the control that tells a learned skill from a body
    /// that has merely settled, and, one store at a time, which store the
    /// skill lives in.
    pub fn forget(&mut self, what: Learned) {
        if what.contingencies {
            self.memory = ContingencyMemory::new();
            self.traces = EligibilityTraces::EMPTY;
        }
        if what.places {
            self.spatial = SpatialMemory::new();
            // The critic's last estimate was a place's value.
            self.previous_value = ZERO;
        }
        if what.taxis {
            self.taxis = Taxis::new();
            // The baselines its advantage is measured from.
            self.td_baseline = [ZERO; CONTEXTS];
        }
    }
}

/// The stores a life learns in, as a selection: which of them
/// [`Life::forget`] clears.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Learned {
    /// The contingencies and their eligibility traces.
    pub contingencies: bool,
    /// The places and their values.
    pub places: bool,
    /// The taxis actor and its advantage baselines.
    pub taxis: bool,
}

impl Learned {
    /// Every store.
    pub const ALL: Self = Self {
        contingencies: true,
        places: true,
        taxis: true,
    };
}

/// What the last tick computed, for telemetry and tests (not life state).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TickTrace {
    /// Drives after this tick's physiology update.
    pub drives: Drives,
    /// The noise scale used.
    pub fuzz: Fx,
    /// Novelty of the contingency observed.
    pub novelty: Fx,
    /// The place cell occupied.
    pub place_cell: u8,
    /// Whether a contingency bias acted.
    pub contingency_bias: bool,
    /// Whether a spatial bias acted.
    pub spatial_bias: bool,
    /// The run-and-tumble noise factor `q` used.
    pub noise_factor: Fx,
    /// The TD error that credited contingencies.
    pub td_error: Fx,
}

/// The organism: configuration, derived constants, and its life.
///
/// `const`-constructible so firmware can place it in a `static` and never
/// move tens of KiB through an MCU stack; configure and restore in place.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Organism<const S: usize, const A: usize, const C: usize = DEFAULT_CAPACITY> {
    config: OrganismConfig<S, A>,
    derived: Derived<S, A>,
    life: Life<S, A, C>,
    last: TickTrace,
}

impl<const S: usize, const A: usize, const C: usize> Default for Organism<S, A, C> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const S: usize, const A: usize, const C: usize> Organism<S, A, C> {
    const CHECKED: () = {
        assert!(S <= 32, "channel masks are u32");
        assert!(
            A <= action_code::MAX_CODED_ACTUATORS,
            "action codes fit u16"
        );
    };

    /// An unconfigured organism with no channels.
    pub const fn new() -> Self {
        let () = Self::CHECKED;
        Self {
            config: OrganismConfig::empty(),
            derived: Derived::empty(),
            life: Life::newborn(Rng::from_seed(0)),
            last: TickTrace {
                drives: Drives {
                    values: [ZERO; VARIABLES],
                },
                fuzz: ZERO,
                novelty: ZERO,
                place_cell: 0,
                contingency_bias: false,
                spatial_bias: false,
                noise_factor: ZERO,
                td_error: ZERO,
            },
        }
    }

    /// Takes a configuration and starts a newborn life in place.
    pub fn configure(&mut self, config: &OrganismConfig<S, A>) -> Result<(), ConfigError> {
        config.schema.validate().map_err(ConfigError::Schema)?;
        config.params.validate().map_err(ConfigError::Params)?;
        for (row, c) in config.couplings.iter().enumerate() {
            c.validate(row, config.schema.sensors.len())
                .map_err(ConfigError::Coupling)?;
        }
        self.config.clone_from(config);
        self.derived = Derived::of(config);
        self.life = Life::newborn(Rng::from_seed(config.seed));
        self.restart_couplings();
        for (count, a) in self
            .life
            .previous_counts
            .iter_mut()
            .zip(&config.schema.actuators)
        {
            *count = centre(a.min, a.max).clamp(a.safe_min, a.safe_max);
        }
        self.last = TickTrace::default();
        Ok(())
    }

    /// Puts every coupling's state back to its first value, so a fuel
    /// gauge takes its next reading from the cell's voltage, as a gauge
    /// chip does at power-up: for a life that wakes on a cell other than
    /// the one it last measured. A boot on the same cell keeps the estimate.
    pub fn restart_couplings(&mut self) {
        let states = self.life.coupling_state.iter_mut();
        for (state, c) in states.zip(&self.config.couplings) {
            *state = c.initial_state();
        }
    }

    /// Forgets what this life learned in the stores `what` names; see
    /// [`Life::forget`].
    pub fn forget(&mut self, what: Learned) {
        self.life.forget(what);
    }

    /// The configuration in force.
    pub fn config(&self) -> &OrganismConfig<S, A> {
        &self.config
    }

    /// The life lived so far.
    pub fn life(&self) -> &Life<S, A, C> {
        &self.life
    }

    /// Mutable life, for restoring a snapshot in place.
    pub(crate) fn life_mut(&mut self) -> &mut Life<S, A, C> {
        &mut self.life
    }

    /// The decay table in force (restoring needs it to reinsert).
    pub(crate) fn decay(&self) -> &DecayTable {
        &self.derived.decay
    }

    /// What the last tick computed.
    pub fn last_tick(&self) -> &TickTrace {
        &self.last
    }

    /// Ticks alive.
    pub fn age(&self) -> u32 {
        self.life.age
    }

    /// How its memories are doing now. Walks every table: for reports and
    /// the board's statistics between ticks, never inside a tick.
    pub fn memory_health(&self) -> health::MemoryHealth {
        health::MemoryHealth::of(&self.life, &self.derived.decay)
    }

    /// One turn of the loop: a sensor frame in, an action frame out.
    pub fn tick(&mut self, frame: &SensorFrame<S>) -> ActionFrame<A> {
        let cfg = &self.config;
        let p = &cfg.params;
        let ab = &cfg.ablations;
        let d = &self.derived;
        let life = &mut self.life;
        let sensors = &cfg.schema.sensors;
        let n = sensors.len();

        // 1. Sense.
        let mut counts = [0i16; S];
        let mut now = [ZERO; S];
        let mut change_bits: i64 = 0;
        let mut keyed: i64 = 0;
        for (i, ch) in sensors.iter().enumerate() {
            let bit = 1u32 << i;
            let raw = if ab.masked_channels & bit != 0 {
                centre(ch.min, ch.max)
            } else if ab.randomised_channels & bit != 0 {
                let span = i32::from(ch.max) - i32::from(ch.min);
                let r = (i64::from(life.rng.next_u32() >> 16) * i64::from(span)) >> 16;
                (i32::from(ch.min) + r as i32) as i16
            } else {
                frame.counts[i].clamp(ch.min, ch.max)
            };
            counts[i] = raw;
            now[i] = unit(ratio(
                i32::from(raw) - i32::from(ch.min),
                i32::from(ch.max) - i32::from(ch.min),
            ));
            if life.age == 0 {
                life.previous[i] = now[i];
                life.slow[i] = now[i];
            }
            // The slow reading (place cells and taxis read it) settles
            // toward the new one. Change is measured on it: white noise
            // averages out of a slow reading, so a robot pinned against a
            // wall reads as still and grows bored, where the raw tick-to-tick
            // jitter of a noisy channel (RF) read as motion. Like the keys,
            // change counts the slower channels only: the fast ones
            // (current, inertia) flicker even when nothing moves.
            let settle = (now[i] - life.slow[i]) * d.place_gain;
            life.slow[i] += settle;
            if d.keyed & bit != 0 {
                change_bits += i64::from(settle.abs().to_bits());
                keyed += 1;
            }
        }
        let change = Fx::from_bits((change_bits / keyed.max(1)) as i32);
        let scaled = change.saturating_mul_int(TREND_SCALE);
        life.change_mean += (scaled - life.change_mean) * d.change_gain;

        // 2. Couplings.
        let mut input = PhysiologyInputs {
            effort_energy: life.effort.0,
            effort_fatigue: life.effort.1,
            change,
            change_mean: life.change_mean / TREND_SCALE,
            ..PhysiologyInputs::default()
        };
        for (row, c) in cfg.couplings.iter().enumerate() {
            let state = &mut life.coupling_state[row];
            let v = c.contribution(
                &now[..n],
                &life.previous[..n],
                &counts[..n],
                state,
                d.coupling_gain[row],
            );
            if ab.energy_decoupled && c.target == Variable::Energy {
                continue;
            }
            let t = c.target.index();
            match c.mode {
                Mode::Level => {
                    input.level[t] = input.level[t].saturating_add(v);
                    input.has_level[t] = true;
                }
                Mode::Impulse => input.impulse[t] = input.impulse[t].saturating_add(v),
            }
        }

        // 3. Observe the contingency last tick's action change led to.
        let mut sensor_delta = KeySum::default();
        let mut moved = 0u32;
        for (i, (x, before)) in now[..n].iter().zip(&life.previous[..n]).enumerate() {
            let q = action_code::quantise(*x - *before, p.delta_deadband);
            if q != 0 && d.keyed & (1 << i) != 0 {
                sensor_delta.add(d.descriptor[i], i32::from(q));
                moved |= 1 << i;
            }
        }
        let observed = ContingencyKey {
            action: life.previous_action_code,
            context: life.previous_context,
            sensor: sensor_delta.finish(),
        };
        let frozen = ab.frozen_contingencies;
        input.novelty = ONE;
        if life.age > 0 {
            let obs = life
                .memory
                .observe(observed, moved, life.age, p.learn, &d.decay, frozen);
            input.novelty = obs.novelty;
            if let Some(slot) = obs.slot {
                life.traces.push(TraceEntry {
                    slot,
                    key: observed,
                });
            }
        }

        // 4. Physiology and drives.
        let rates = PhysiologyRates {
            safety_recovery: p.safety_recovery,
            fatigue_recovery: p.fatigue_recovery,
            boredom_rate: p.boredom_rate,
            boredom_relief: p.boredom_relief,
            social_decay: p.social_decay,
            arousal_full_change: p.arousal_full_change,
        };
        let before = life.physiology.values;
        life.physiology.update(&input, &d.physiology, &rates);
        let drives = Drives::of(&life.physiology, &p.bands, ab.flat_drives);
        let total = drives.total();
        let total_change = if life.age > 0 {
            life.previous_total_drive - total
        } else {
            ZERO
        };

        // 5. Trends: each variable's filtered relief per tick, its move the
        // way its band needs (outside the band, the drive's fall).
        for (v, trend) in life.relief_trend.iter_mut().enumerate() {
            let now = life.physiology.values[v];
            let step = if life.age > 0 && !ab.flat_drives {
                let moved = (now - before[v]).saturating_mul_int(TREND_SCALE);
                moved.saturating_mul_int(p.bands[v].need(now))
            } else {
                ZERO
            };
            *trend += (step - *trend) * d.trend_gain;
        }
        let improvement = reward(total_change, life.previous_in_charge, &life.relief_trend, p);

        // 6. Place.
        let mut place = KeySum::default();
        for (i, ch) in sensors.iter().enumerate() {
            if ch.place_bins == 0 {
                continue;
            }
            let bins = i32::from(ch.place_bins);
            let bin = (life.slow[i] * bins).to_num::<i32>().clamp(0, bins - 1);
            place.add(d.descriptor[i], bin);
        }
        let place_key = place.finish();
        if ab.cleared_spatial {
            life.spatial.clear();
        }
        let mut previous_action = [ZERO; A];
        for (a, (count, ch)) in previous_action
            .iter_mut()
            .zip(life.previous_counts.iter().zip(&cfg.schema.actuators))
        {
            *a = normalise(*count, ch.min, ch.max);
        }
        let td = TdParams {
            alpha: p.td_alpha,
            gamma: p.td_gamma,
            action_deadband: p.action_deadband,
        };
        let na = cfg.schema.actuators.len();
        let cell = life.spatial.step(
            place_key,
            life.age,
            improvement,
            &previous_action[..na],
            &td,
        );

        // Credit recent contingencies with the TD error: the drive
        // improvement plus the critic's value change.
        let value = life.spatial.cells[usize::from(cell)].value;
        let critic = if ab.no_critic || life.age == 0 {
            ZERO
        } else {
            (value - life.previous_value) * p.critic_weight
        };
        let full = p.credit_full_scale.max(Fx::DELTA);
        let td_error = improvement
            .saturating_add(critic)
            .saturating_div(full)
            .clamp(-ONE, ONE);
        // The advantage: the TD error above its running mean in the
        // context the last action was taken in.
        let actor_context = usize::from(life.previous_in_charge).min(CONTEXTS - 1);
        let gain = if life.age > 0 { d.advantage_gain } else { ZERO };
        let advantage = advantage(&mut life.td_baseline[actor_context], td_error, gain);
        if !frozen && life.age > 0 {
            life.traces
                .credit(&mut life.memory, &d.traces, advantage, p.credit_rate);
        }
        if !ab.no_taxis && life.age > 0 {
            // Keeping what paid (on unless `taxis_keep` is 0): while fed the
            // actor learns nothing new (a feeding's steady reward would
            // credit whatever the noise did on the charger), and what it
            // knew when the feeding began is kept.
            let keeping = p.taxis_keep > ZERO;
            let fed = if keeping {
                unit(relief(life.previous_in_charge, &life.relief_trend, p))
            } else {
                ZERO
            };
            life.taxis
                .learn(actor_context, advantage, p.taxis_rate * (ONE - fed));
            if keeping {
                let back = if life.age.is_multiple_of(TAXIS_RETURN_EVERY) {
                    d.taxis_return_gain
                } else {
                    ZERO
                };
                life.taxis.keep(actor_context, fed, p.taxis_keep, back);
            }
        }
        let in_charge_drive =
            in_charge(&drives, life.previous_in_charge, &life.relief_trend, d.fed);
        let in_charge = in_charge_drive.map_or(0, |v| v as u32 + 1);
        // The taxis features: slow readings where a channel has them.
        let mut steer = [ZERO; S];
        for (i, ch) in sensors.iter().enumerate() {
            steer[i] = if ch.place_bins > 0 {
                life.slow[i]
            } else {
                now[i]
            };
        }
        let features = d.pairs.features(&steer[..n]);
        let context = keys::mix32(place_key ^ (in_charge << 28)) as u16;

        // 7. Act.
        let fuzz = drives.fuzz(p.noise_floor, p.noise_ceiling);
        let noise_factor = if ab.no_trend_stay {
            ONE
        } else {
            run_and_tumble(&drives, in_charge_drive, &life.relief_trend, p)
        };
        let noise = if ab.no_noise {
            ZERO
        } else {
            fuzz * d.innovation * noise_factor
        };
        let rho = p.persistence.clamp(ZERO, ONE);
        let contingency = life.memory.best_action(context, life.age, &d.decay);
        let spatial = life.spatial.best_action();
        let gate = unit(total);
        let mut out = ActionFrame::zeroed(frame.tick);
        let mut effort = (ZERO, ZERO);
        let mut code_signs = [0i8; A];
        let mut applied_noise = [ZERO; A];
        for i in &d.noise_order[..na] {
            if let Some(n) = applied_noise.get_mut(usize::from(*i)) {
                *n = noise * life.rng.gaussian();
            }
        }
        for (i, ch) in cfg.schema.actuators.iter().enumerate() {
            let before = previous_action[i];
            let mut a = rho * before + (ONE - rho) * ch.drift + applied_noise[i];
            if !ab.no_taxis {
                a += life
                    .taxis
                    .bias(in_charge as usize, &features, i, p.taxis_max);
            }
            if let Some((code, score)) = contingency {
                // Negative credit pushes the action away.
                let away = if score < ZERO { -ONE } else { ONE };
                a += action_code::direction(code, i) * p.contingency_bias * away;
            }
            if let Some((code, _)) = spatial {
                a += action_code::direction(code, i) * p.spatial_bias * gate;
            }
            let wanted = denormalise(a, ch.min, ch.max);
            let prev = i32::from(life.previous_counts[i]);
            let limit = i32::from(ch.rate_limit);
            let count = wanted
                .clamp(prev - limit, prev + limit)
                .clamp(i32::from(ch.safe_min), i32::from(ch.safe_max))
                as i16;
            out.counts[i] = count;
            let issued = normalise(count, ch.min, ch.max);
            code_signs[i] = action_code::quantise(issued - before, p.delta_deadband);
            effort.0 += ch.energy_cost * issued.abs();
            effort.1 += ch.fatigue_cost * issued.abs();
        }

        // 8. Remember this tick for the next.
        life.previous[..n].copy_from_slice(&now[..n]);
        life.previous_counts[..na].copy_from_slice(&out.counts[..na]);
        life.previous_action_code = action_code::encode(code_signs[..na].iter().copied());
        life.previous_context = context;
        life.previous_total_drive = total;
        life.previous_value = value;
        life.previous_in_charge = in_charge as u8;
        if !ab.no_taxis {
            life.taxis.trace(&applied_noise, &features, p.taxis_trace);
        }
        life.effort = effort;
        life.age = life.age.wrapping_add(1);
        self.last = TickTrace {
            drives,
            fuzz,
            novelty: input.novelty,
            place_cell: cell,
            contingency_bias: contingency.is_some(),
            spatial_bias: spatial.is_some(),
            noise_factor,
            td_error,
        };
        out
    }
}

/// The TD error above its running mean `baseline`, which then moves
/// toward it by `gain` (0: no baseline, the raw TD error). A steady reward
/// stops crediting within a few time constants; a change still counts.
fn advantage(baseline: &mut Fx, td_error: Fx, gain: Fx) -> Fx {
    let above = (td_error - *baseline).clamp(-ONE, ONE);
    *baseline += (td_error - *baseline) * gain;
    above
}

/// The variable in charge: the dominant drive, except that a need fed from
/// outside (a level coupling: energy from the gauge) takes charge while it
/// is being relieved, whatever else rises, and keeps it back inside its
/// band for as long as the relief lasts: feeding, once begun, goes on until
/// it stops helping (the cell full, the charger tapering). So the bump of
/// arriving at the pins and the boredom of sitting still do not throw a
/// feeding robot off, and it does not leave as soon as hunger first lifts.
/// Intrinsic recovery (safety healing) never takes charge this way: quiet
/// after a bump would pin a robot on the wall it hit.
fn in_charge(drives: &Drives, previous: u8, relief: &[Fx; VARIABLES], fed: u8) -> Option<Variable> {
    let feeding = Variable::ALL.into_iter().find(|v| {
        let hungry_or_held = drives.get(*v) > ZERO || *v as u8 + 1 == previous;
        fed & 1 << v.index() != 0 && relief[v.index()] > ZERO && hungry_or_held
    });
    feeding.or_else(|| drives.dominant())
}

/// The order of `actuators` by descriptor, then index.
fn noise_order<const A: usize>(actuators: &[ActuatorChannel]) -> [u8; A] {
    let mut order = [0u8; A];
    let mut keys = [(0u32, 0u8); A];
    let n = actuators.len().min(A);
    for (k, (i, ch)) in keys.iter_mut().zip(actuators.iter().enumerate()) {
        *k = (ch.descriptor_hash(), i as u8);
    }
    keys[..n].sort_unstable();
    for (o, (_, i)) in order.iter_mut().zip(&keys[..n]) {
        *o = *i;
    }
    order
}

/// Run-and-tumble: the noise factor from the drive in charge and its trend.
/// While its variable is relieved, the noise falls (`up`, 0..1); while it
/// stays unrelieved, the noise rises with the drive's size:
/// `q = 1 − quieting·up + tumble·d·(1 − up)`. Only the variable in charge
/// counts: a lesser drive relieved (novelty wearing off) is not what the
/// robot is after, and a sum would let it swamp the need. A drive stuck
/// high, even a saturated one with no trend at all, makes the robot tumble
/// until it gets better.
fn run_and_tumble(
    drives: &Drives,
    in_charge: Option<Variable>,
    trend: &[Fx; VARIABLES],
    p: &OrganismParams,
) -> Fx {
    let Some(var) = in_charge else {
        return ONE;
    };
    let up = unit(relief(var.index() as u8 + 1, trend, p));
    let down = unit(drives.get(var));
    ONE - p.stay_quieting.clamp(ZERO, ONE) * up + p.tumble_gain.max(ZERO) * down * (ONE - up)
}

/// The reward of the last transition: the total drive's change, or, in
/// the share [`OrganismParams::relief_reward`], the relief of the variable
/// that was in charge (`in_charge` is its index + 1, 0 for none), scaled so
/// that full relief is full credit.
fn reward(total_change: Fx, in_charge: u8, trend: &[Fx; VARIABLES], p: &OrganismParams) -> Fx {
    let w = p.relief_reward.clamp(ZERO, ONE);
    if w == ZERO {
        return total_change;
    }
    (ONE - w) * total_change + w * relief(in_charge, trend, p) * p.credit_full_scale
}

/// The relief of the variable in charge (`in_charge` its index + 1, 0 for
/// none): its trend over [`OrganismParams::trend_full_scale`], −1..1.
fn relief(in_charge: u8, trend: &[Fx; VARIABLES], p: &OrganismParams) -> Fx {
    match usize::from(in_charge).checked_sub(1) {
        Some(v) if v < VARIABLES => trend[v]
            .saturating_div(p.trend_full_scale.max(Fx::DELTA))
            .clamp(-ONE, ONE),
        _ => ZERO,
    }
}

/// The gain of a first-order filter of time constant `tau_ticks`; 0 for 0.
fn gain_or_off(tau_ticks: Fx) -> Fx {
    if tau_ticks > ZERO {
        filter_gain(tau_ticks)
    } else {
        ZERO
    }
}

/// The count at the middle of `min..=max`.
fn centre(min: i16, max: i16) -> i16 {
    ((i32::from(min) + i32::from(max)) / 2) as i16
}

/// A count as −1..1 over `min..=max`.
fn normalise(count: i16, min: i16, max: i16) -> Fx {
    let span = i32::from(max) - i32::from(min);
    ratio(2 * i32::from(count) - i32::from(min) - i32::from(max), span).clamp(-ONE, ONE)
}

/// −1..1 back to a count over `min..=max` (wide arithmetic: spans reach 65535).
fn denormalise(a: Fx, min: i16, max: i16) -> i32 {
    let a = a.clamp(-ONE, ONE);
    let span = i64::from(max) - i64::from(min);
    let offset = (i64::from(a.to_bits()) * span) >> 16;
    ((offset + i64::from(min) + i64::from(max)) / 2) as i32
}

#[cfg(test)]
pub(crate) mod tests {
    use super::coupling::{ChargeSource, Transform};
    use super::*;
    use crate::schema::{ActuatorChannel, ChannelKind, SensorChannel};

    pub(crate) type Small = Organism<4, 2, 64>;

    fn sensor(kind: u16, min: i16, max: i16, place_bins: u8) -> SensorChannel {
        SensorChannel {
            name: ChannelName::new(),
            kind: ChannelKind(kind),
            min,
            max,
            rate_hz: 20,
            mount_deg: 0,
            place_bins,
        }
    }

    use crate::schema::ChannelName;

    #[test]
    fn a_steady_reward_stops_crediting_and_a_change_still_counts() {
        let gain = filter_gain(Fx::lit("600"));
        let mut baseline = ZERO;
        let steady = Fx::lit("0.5");
        let first = advantage(&mut baseline, steady, gain);
        assert_eq!(first, steady, "the first of a new reward counts whole");
        let mut last = first;
        for _ in 0..6000 {
            last = advantage(&mut baseline, steady, gain);
        }
        assert!(
            last.abs() < Fx::lit("0.01"),
            "after ten time constants: {last}"
        );
        let worse = advantage(&mut baseline, ZERO, gain);
        assert!(
            worse < Fx::lit("-0.49"),
            "the reward's end reads as a loss: {worse}"
        );

        let mut none = ZERO;
        for _ in 0..100 {
            assert_eq!(advantage(&mut none, steady, ZERO), steady, "gain 0: raw");
        }
    }

    /// Current, voltage, bump, light: enough to exercise every transform.
    pub(crate) fn small_config(seed: u64) -> OrganismConfig<4, 2> {
        let mut c = OrganismConfig::empty();
        for s in [
            sensor(1, -2000, 2000, 0),
            sensor(2, 3000, 4300, 0),
            sensor(3, 0, 1, 0),
            sensor(4, 0, 4095, 6),
        ] {
            let _ = c.schema.sensors.push(s);
        }
        for _ in 0..2 {
            let _ = c.schema.actuators.push(ActuatorChannel {
                name: ChannelName::new(),
                kind: ChannelKind(9),
                min: -1000,
                max: 1000,
                rate_limit: 50,
                safe_min: -800,
                safe_max: 800,
                energy_cost: Fx::lit("0.0002"),
                fatigue_cost: Fx::lit("0.0001"),
                drift: Fx::lit("0.12"),
            });
        }
        let energy = Transform::ArcTangentEnergy {
            current: 0,
            current_full_scale: 1000,
            charge: ChargeSource::Channel {
                channel: 1,
                empty: 3300,
                full: 4200,
            },
        };
        let bump = Transform::Onset {
            channel: 2,
            threshold: Fx::lit("0.5"),
        };
        for row in [
            Coupling::level(Variable::Energy, energy).scaled(-ONE, ONE),
            Coupling::impulse(Variable::Safety, bump, Fx::lit("-0.25")),
        ] {
            let _ = c.couplings.push(row);
        }
        c.seed = seed;
        c
    }

    pub(crate) fn frame(t: u32) -> SensorFrame<4> {
        // A slowly varying, deterministic world.
        let wave = ((t * 37) % 200) as i16;
        SensorFrame {
            tick: t,
            counts: [
                300 - wave,
                3900 - (t / 10) as i16 % 400,
                i16::from(t.is_multiple_of(97)),
                1000 + wave * 10,
            ],
        }
    }

    pub(crate) fn small(seed: u64) -> Small {
        let mut o = Small::new();
        assert_eq!(o.configure(&small_config(seed)), Ok(()));
        o
    }

    #[test]
    fn the_same_seed_gives_the_same_actions_and_another_seed_others() {
        let (mut a, mut b, mut c) = (small(1), small(1), small(2));
        let mut differs = false;
        for t in 0..500 {
            let (x, y, z) = (a.tick(&frame(t)), b.tick(&frame(t)), c.tick(&frame(t)));
            assert_eq!(x, y);
            differs |= x != z;
        }
        assert!(differs);
        assert_eq!(a, b);
    }

    #[test]
    fn actions_respect_envelope_and_rate_limit() {
        let mut o = small(3);
        let mut prev = [0i16; 2];
        for t in 0..2000 {
            let out = o.tick(&frame(t));
            for (i, count) in out.counts.iter().enumerate() {
                assert!((-800..=800).contains(count));
                assert!((i32::from(*count) - i32::from(prev[i])).abs() <= 50);
            }
            prev = out.counts;
        }
    }

    #[test]
    fn persistence_and_drift_move_a_differential_drive_forward() {
        let mut cfg = small_config(4);
        cfg.ablations.no_noise = true;
        let mut o = Small::new();
        o.configure(&cfg).unwrap();
        let mut last = ActionFrame::zeroed(0);
        for t in 0..400 {
            last = o.tick(&frame(t));
        }
        // The AR(1) baseline settles on the drift, 0.12 of a ±1000 range;
        // the biases may shift it by at most bias/(1 − ρ) = 0.05 + 0.13.
        for c in last.counts {
            assert!((0..=310).contains(&c) && c > 50, "{:?}", last.counts);
        }
    }

    #[test]
    fn the_reward_is_the_total_change_unless_a_share_comes_from_the_relief_in_charge() {
        let mut p = OrganismParams::DEFAULT;
        let mut trend = [ZERO; VARIABLES];
        trend[0] = p.trend_full_scale * 2; // energy fully relieved, and then some
        trend[2] = -p.trend_full_scale; // safety worsening
        let change = Fx::lit("-0.08"); // a bump swamps the total
        assert_eq!(
            reward(change, 1, &trend, &p),
            change,
            "the default: the total"
        );
        p.relief_reward = ONE;
        assert_eq!(reward(change, 1, &trend, &p), p.credit_full_scale);
        assert_eq!(reward(change, 3, &trend, &p), -p.credit_full_scale);
        assert_eq!(reward(change, 0, &trend, &p), ZERO, "nothing in charge");
        assert_eq!(reward(change, 200, &trend, &p), ZERO, "a damaged index");
        p.relief_reward = Fx::lit("0.5");
        let half = reward(change, 1, &trend, &p);
        let expected = change / 2 + p.credit_full_scale / 2;
        assert!(
            (half - expected).abs() <= Fx::DELTA * 2,
            "{half} vs {expected}"
        );
    }

    #[test]
    fn an_improving_drive_quiets_the_noise_and_worsening_everywhere_raises_it() {
        let p = OrganismParams::DEFAULT;
        let full = p.trend_full_scale;
        let content = Drives::default();
        let mut trend = [ZERO; VARIABLES];
        assert_eq!(
            run_and_tumble(&content, content.dominant(), &trend, &p),
            ONE,
            "content: plain noise"
        );
        // Hunger dominant and relieved at full rate while curiosity spikes
        // (contact is new): the dominant drive decides, not the sum.
        let mut feeding = Drives::default();
        feeding.values[Variable::Energy.index()] = Fx::lit("0.5");
        feeding.values[Variable::Curiosity.index()] = Fx::lit("0.3");
        trend[0] = full;
        trend[4] = -full * 3;
        assert_eq!(
            run_and_tumble(&feeding, feeding.dominant(), &trend, &p),
            ONE - p.stay_quieting
        );
        // Stuck: safety saturated (no trend at all), the dominant drive.
        let mut hurt = Drives::default();
        hurt.values[Variable::Safety.index()] = Fx::lit("0.5");
        let still = [ZERO; VARIABLES];
        assert_eq!(
            run_and_tumble(&hurt, hurt.dominant(), &still, &p),
            ONE + p.tumble_gain * Fx::lit("0.5")
        );
    }

    #[test]
    fn a_feeding_robot_grows_quiet_and_the_switch_turns_that_off() {
        // Hunger unrelieved raises the noise factor above 1; relieved tick
        // after tick (the charge climbing under a steady draw), below 1.
        let run = |no_trend_stay: bool| {
            let mut cfg = small_config(9);
            cfg.ablations.no_trend_stay = no_trend_stay;
            let mut o = Small::new();
            o.configure(&cfg).unwrap();
            let mut f = frame(0);
            let mut factors = [ZERO; 2];
            for t in 0..450 {
                f.tick = t;
                f.counts[0] = 300;
                // Flat, then climbing.
                f.counts[1] = 3300 + (t.saturating_sub(150) / 3) as i16;
                o.tick(&f);
                if t == 149 {
                    factors[0] = o.last_tick().noise_factor;
                }
            }
            factors[1] = o.last_tick().noise_factor;
            (factors, o.last_tick().drives.get(Variable::Energy))
        };
        let ([hungry, feeding], energy_drive) = run(false);
        assert!(energy_drive > ZERO, "still hungry at the end");
        assert!(hungry > ONE, "unrelieved hunger tumbles: {hungry}");
        assert!(feeding < ONE, "relieved hunger quiets: {feeding}");
        assert_eq!(run(true).0, [ONE; 2]);
    }

    #[test]
    fn a_fed_need_keeps_charge_until_the_feeding_stops_helping() {
        let mut cfg = small_config(9);
        cfg.params.bands[Variable::Energy.index()] = params::Band::lit("0.3", "1.0");
        let mut o = Small::new();
        o.configure(&cfg).unwrap();
        let mut f = frame(0);
        f.counts[0] = 300;
        let (mut sated_and_fed, mut fed_ticks) = (0, 0);
        for t in 0..2400u32 {
            f.tick = t;
            // Climbing for 1600 ticks, then flat: the cell is full.
            f.counts[1] = 3300 + (t.min(1600) / 2) as i16;
            o.tick(&f);
            let trace = o.last_tick();
            let energy = trace.drives.get(Variable::Energy);
            if (1000..1600).contains(&t) && energy == ZERO {
                fed_ticks += 1;
                sated_and_fed += u32::from(trace.noise_factor < ONE);
            }
            if t == 2399 {
                assert!(trace.noise_factor >= ONE, "fed: {}", trace.noise_factor);
            }
        }
        assert!(fed_ticks > 100, "energy re-entered its band while climbing");
        assert_eq!(sated_and_fed, fed_ticks, "quiet while feeding helps");
    }

    #[test]
    fn only_a_need_fed_from_outside_and_relieved_takes_and_holds_charge() {
        let mut drives = Drives::default();
        drives.values[Variable::Curiosity.index()] = Fx::lit("0.05");
        let mut relief = [ZERO; VARIABLES];
        relief[Variable::Energy.index()] = Fx::lit("0.1");
        let energy = Variable::Energy as u8 + 1;
        let fed = 1 << Variable::Energy.index();
        assert_eq!(
            in_charge(&drives, energy, &relief, fed),
            Some(Variable::Energy)
        );
        assert_eq!(
            in_charge(&drives, energy, &relief, 0),
            Some(Variable::Curiosity)
        );
        // Hungry and fed: feeding takes charge from a louder drive.
        let safety = Variable::Safety as u8 + 1;
        drives.values[Variable::Safety.index()] = Fx::lit("0.7");
        drives.values[Variable::Energy.index()] = Fx::lit("0.1");
        let took = in_charge(&drives, safety, &relief, fed);
        assert_eq!(took, Some(Variable::Energy));
        // Sated and not in charge before: the dominant drive.
        drives.values[Variable::Energy.index()] = ZERO;
        let sated = in_charge(&drives, safety, &relief, fed);
        assert_eq!(sated, Some(Variable::Safety));
        // No longer relieved: the dominant drive.
        relief[Variable::Energy.index()] = ZERO;
        let done = in_charge(&drives, energy, &relief, fed);
        assert_eq!(done, Some(Variable::Safety));
    }

    #[test]
    fn a_robot_whose_world_stops_changing_grows_bored() {
        let mut o = small(12);
        let mut f = frame(0);
        let mut bored_while_moving = ZERO;
        for t in 0..3000u32 {
            f.tick = t;
            // A light sweeping for 2.5 minutes at 20 Hz, then still.
            if t < 3000 - 600 {
                f.counts[3] = (2000 + (t % 200) * 10) as i16;
            }
            o.tick(&f);
            if t == 3000 - 601 {
                bored_while_moving = o.life().physiology.get(Variable::Boredom);
            }
        }
        let bored = o.life().physiology.get(Variable::Boredom);
        assert!(bored_while_moving < Fx::lit("0.1"), "{bored_while_moving}");
        assert!(bored > Fx::lit("0.5"), "still for 30 s: {bored}");
    }

    #[test]
    fn a_bump_onset_costs_safety() {
        let mut o = small(5);
        let mut f = frame(1);
        o.tick(&f);
        f.counts[2] = 1;
        f.tick = 1;
        o.tick(&f);
        let s = o.life().physiology.get(Variable::Safety);
        assert!(s < Fx::lit("0.8"), "safety {s}");
    }

    #[test]
    fn charging_current_lifts_energy() {
        let mut o = small(6);
        let mut f = frame(0);
        f.counts[1] = 3400; // nearly empty
        for t in 0..200 {
            f.tick = t;
            f.counts[0] = 500;
            o.tick(&f);
        }
        let hungry = o.life().physiology.get(Variable::Energy);
        for t in 200..400 {
            f.tick = t;
            f.counts[0] = -800; // charging
            o.tick(&f);
        }
        let fed = o.life().physiology.get(Variable::Energy);
        assert!(
            hungry < Fx::lit("0.5") && fed > Fx::lit("0.9"),
            "{hungry} → {fed}"
        );
    }

    #[test]
    fn ablations_switch_mechanisms_off() {
        let mut cfg = small_config(7);
        cfg.ablations.no_noise = true;
        cfg.ablations.flat_drives = true;
        cfg.ablations.frozen_contingencies = true;
        let mut o = Small::new();
        assert_eq!(o.configure(&cfg), Ok(()));
        for t in 0..300 {
            o.tick(&frame(t));
        }
        assert_eq!(o.life().memory.occupied(), 0);
        assert_eq!(o.last_tick().drives.total(), ZERO);
        let mut twin = Small::new();
        cfg.seed = 8;
        assert_eq!(twin.configure(&cfg), Ok(()));
        for t in 0..300 {
            twin.tick(&frame(t));
        }
        assert_eq!(
            o.life().previous_counts,
            twin.life().previous_counts,
            "no noise: the seed no longer matters"
        );
    }
}
