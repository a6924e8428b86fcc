//! Life state: the whole organism as a versioned blob that restores into the
//! same body or a different one.
//!
//! Layout: a fixed 28-byte little-endian [`Header`] (magic, version,
//! sequence, channel fingerprint, body length, body CRC-32, header CRC-32),
//! then a body of postcard records in a fixed order: the core, one per
//! sensor channel, one per actuator, the trace ring, every contingency slot,
//! every place cell, every transition.
//!
//! Records are small, so the body can be produced a record at a time (the
//! flash snapshot writer spreads that over ticks) and read back through a
//! small window (boot restores from flash without a RAM copy of the blob).
//!
//! Restoring into another body remaps channels that match by descriptor;
//! contingencies that saw channels the new body lacks decay faster.
//!
//! Invariants: decoding never panics; every failure is a [`DecodeError`];
//! a failed restore leaves the organism untouched (records are validated in
//! a first pass and applied in a second).

use crate::fixed_point::Fx;
use crate::organism::Organism;
use crate::organism::contingency_memory::Contingency;
use crate::organism::coupling::{MAX_COUPLINGS, VARIABLES};
use crate::organism::eligibility_traces::{EligibilityTraces, TRACE_LEN, TraceEntry};
use crate::organism::physiology::Physiology;
use crate::organism::rng::Rng;
use crate::organism::spatial_memory::{PLACE_CELLS, PlaceCell, TRANSITION_WAYS, Transition};
use crate::organism::taxis::{CONTEXTS, MAX_PAIRS, Taxis, WEIGHT_LIMIT};
use crate::schema::{ActuatorChannel, SensorChannel};
use heapless::Vec;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// "EMLF", little-endian.
pub const MAGIC: u32 = u32::from_le_bytes(*b"EMLF");
/// Format version this build writes and reads (5: the taxis actor's kept
/// weights).
pub const VERSION: u16 = 5;
/// Bytes of the fixed header.
pub const HEADER_LEN: usize = 28;
/// Largest encoded record; the read window and the writers' scratch.
pub const MAX_RECORD_LEN: usize = 512;

/// The blob's fixed header.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    /// Format version.
    pub version: u16,
    /// Snapshot sequence number (0 for a plain blob).
    pub sequence: u32,
    /// Fingerprint of the body schema it was saved from.
    pub fingerprint: u32,
    /// Length of the body after the header.
    pub body_len: u32,
    /// CRC-32 of the body.
    pub body_crc: u32,
}

impl Header {
    /// The header's bytes, its own CRC last.
    pub fn to_bytes(&self) -> [u8; HEADER_LEN] {
        let mut b = [0u8; HEADER_LEN];
        b[0..4].copy_from_slice(&MAGIC.to_le_bytes());
        b[4..6].copy_from_slice(&self.version.to_le_bytes());
        b[8..12].copy_from_slice(&self.sequence.to_le_bytes());
        b[12..16].copy_from_slice(&self.fingerprint.to_le_bytes());
        b[16..20].copy_from_slice(&self.body_len.to_le_bytes());
        b[20..24].copy_from_slice(&self.body_crc.to_le_bytes());
        let crc = crate::CRC32.checksum(&b[..24]);
        b[24..28].copy_from_slice(&crc.to_le_bytes());
        b
    }

    /// Parses and checks a header.
    pub fn parse(b: &[u8; HEADER_LEN]) -> Result<Self, DecodeError> {
        let word = |i: usize| u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
        if word(0) != MAGIC {
            return Err(DecodeError::BadMagic);
        }
        if crate::CRC32.checksum(&b[..24]) != word(24) {
            return Err(DecodeError::HeaderCrc);
        }
        let version = u16::from_le_bytes([b[4], b[5]]);
        if version != VERSION {
            return Err(DecodeError::UnsupportedVersion(version));
        }
        Ok(Self {
            version,
            sequence: word(8),
            fingerprint: word(12),
            body_len: word(16),
            body_crc: word(20),
        })
    }
}

/// Why a blob could not be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// Shorter than its header or than the length the header gives.
    Truncated,
    /// Not a life-state blob.
    BadMagic,
    /// A version this build does not read.
    UnsupportedVersion(u16),
    /// The header is corrupt.
    HeaderCrc,
    /// The body is corrupt.
    BodyCrc,
    /// A record does not decode; the offset is from the start of the body.
    Malformed {
        /// Body offset of the bad record.
        offset: u32,
    },
    /// The saved body has more channels than this build's maxima.
    DoesNotFit,
    /// The source itself failed (flash read error).
    Read,
}

/// Why a blob could not be written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EncodeError {
    /// The output buffer is too small.
    BufferTooSmall,
}

/// Random-access bytes a blob is read from: a slice, or a flash region.
pub trait BlobSource {
    /// Total bytes available.
    fn len(&self) -> u32;
    /// Whether there are no bytes.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Fills `buf` from `offset`.
    fn read(&mut self, offset: u32, buf: &mut [u8]) -> Result<(), DecodeError>;
}

impl BlobSource for &[u8] {
    fn len(&self) -> u32 {
        <[u8]>::len(self).min(u32::MAX as usize) as u32
    }

    fn read(&mut self, offset: u32, buf: &mut [u8]) -> Result<(), DecodeError> {
        let start = offset as usize;
        let src = self
            .get(start..start + buf.len())
            .ok_or(DecodeError::Truncated)?;
        buf.copy_from_slice(src);
        Ok(())
    }
}

/// The core record: everything of a life that is not a table.
#[derive(Serialize, Deserialize)]
struct CoreRecord<const A: usize> {
    age: u32,
    physiology: Physiology,
    coupling_state: [Fx; MAX_COUPLINGS],
    change_mean: Fx,
    previous_counts: Vec<i16, A>,
    previous_action_code: u16,
    previous_context: u16,
    previous_total_drive: Fx,
    relief_trend: [Fx; VARIABLES],
    previous_value: Fx,
    previous_in_charge: u8,
    td_baseline: [Fx; CONTEXTS],
    effort: (Fx, Fx),
    rng: Rng,
    trace_head: u8,
    trace_len: u8,
    spatial_current: Option<u8>,
    dwell_reward: Fx,
    dwell_ticks: u32,
    dwell_action: Vec<i64, A>,
    sensors: u8,
    actuators: u8,
    capacity: u16,
}

/// One sensor channel as it was, with its per-channel state.
#[derive(Serialize, Deserialize)]
struct SensorRecord {
    channel: SensorChannel,
    previous: Fx,
    slow: Fx,
}

/// Where a flat record index falls.
enum Section {
    Core,
    Sensor(usize),
    Actuator(usize),
    Trace(usize),
    Contingency(usize),
    Place(usize),
    Transition(usize),
    /// Taxis weights (`CONTEXTS × actuators` rows), the kept weights (as
    /// many), then the eligibility (`actuators` rows), each a row of
    /// [`MAX_PAIRS`] numbers.
    Taxis(usize),
    End,
}

fn section(index: usize, sensors: usize, actuators: usize, capacity: usize) -> Section {
    let mut i = index;
    if i == 0 {
        return Section::Core;
    }
    i -= 1;
    for (len, make) in [
        (sensors, Section::Sensor as fn(usize) -> Section),
        (actuators, Section::Actuator),
        (TRACE_LEN, Section::Trace),
        (capacity, Section::Contingency),
        (PLACE_CELLS, Section::Place),
        (PLACE_CELLS * TRANSITION_WAYS, Section::Transition),
        (TAXIS_ROWS_PER_ACTUATOR * actuators, Section::Taxis),
    ] {
        if i < len {
            return make(i);
        }
        i -= len;
    }
    Section::End
}

/// Encodes record `index` of the organism's life into `buf`; `Ok(None)`
/// past the last record. Reads the organism as it is now, so a writer that
/// spreads records over ticks saves each record as it was when written.
pub fn encode_record<'b, const S: usize, const A: usize, const C: usize>(
    organism: &Organism<S, A, C>,
    index: usize,
    buf: &'b mut [u8],
) -> Result<Option<&'b [u8]>, EncodeError> {
    let schema = &organism.config().schema;
    let life = organism.life();
    let (ns, na) = (schema.sensors.len(), schema.actuators.len());
    let out = match section(index, ns, na, C) {
        Section::Core => {
            let (_, head, len) = life.traces.raw();
            let sp = &life.spatial;
            let core = CoreRecord::<A> {
                age: life.age,
                physiology: life.physiology,
                coupling_state: life.coupling_state,
                change_mean: life.change_mean,
                previous_counts: Vec::from_slice(&life.previous_counts[..na]).unwrap_or_default(),
                previous_action_code: life.previous_action_code,
                previous_context: life.previous_context,
                previous_total_drive: life.previous_total_drive,
                relief_trend: life.relief_trend,
                previous_value: life.previous_value,
                previous_in_charge: life.previous_in_charge,
                td_baseline: life.td_baseline,
                effort: life.effort,
                rng: life.rng,
                trace_head: head,
                trace_len: len,
                spatial_current: sp.current,
                dwell_reward: sp.dwell_reward,
                dwell_ticks: sp.dwell_ticks,
                dwell_action: Vec::from_slice(&sp.dwell_action[..na]).unwrap_or_default(),
                sensors: ns as u8,
                actuators: na as u8,
                capacity: C as u16,
            };
            postcard::to_slice(&core, buf)
        }
        Section::Sensor(i) => postcard::to_slice(
            &SensorRecord {
                channel: schema.sensors[i].clone(),
                previous: life.previous[i],
                slow: life.slow[i],
            },
            buf,
        ),
        Section::Actuator(i) => postcard::to_slice(&schema.actuators[i], buf),
        Section::Trace(i) => postcard::to_slice(&life.traces.raw().0[i], buf),
        Section::Contingency(i) => postcard::to_slice(&life.memory.slots()[i], buf),
        Section::Place(i) => postcard::to_slice(&life.spatial.cells[i], buf),
        Section::Transition(i) => postcard::to_slice(
            &life.spatial.transitions[i / TRANSITION_WAYS][i % TRANSITION_WAYS],
            buf,
        ),
        Section::Taxis(i) => postcard::to_slice(taxis_row(&life.taxis, i, na), buf),
        Section::End => return Ok(None),
    };
    out.map(|b| Some(&*b))
        .map_err(|_| EncodeError::BufferTooSmall)
}

/// Writes the whole life as one blob into `out`; returns its length.
pub fn encode<const S: usize, const A: usize, const C: usize>(
    organism: &Organism<S, A, C>,
    sequence: u32,
    out: &mut [u8],
) -> Result<usize, EncodeError> {
    let mut digest = crate::CRC32.digest();
    let mut at = HEADER_LEN;
    let mut scratch = [0u8; MAX_RECORD_LEN];
    let mut index = 0;
    while let Some(bytes) = encode_record(organism, index, &mut scratch)? {
        let dst = out
            .get_mut(at..at + bytes.len())
            .ok_or(EncodeError::BufferTooSmall)?;
        dst.copy_from_slice(bytes);
        digest.update(bytes);
        at += bytes.len();
        index += 1;
    }
    let header = Header {
        version: VERSION,
        sequence,
        fingerprint: organism.config().schema.fingerprint(),
        body_len: (at - HEADER_LEN) as u32,
        body_crc: digest.finalize(),
    };
    out.get_mut(..HEADER_LEN)
        .ok_or(EncodeError::BufferTooSmall)?
        .copy_from_slice(&header.to_bytes());
    Ok(at)
}

/// An upper bound on the blob size for a build, for sizing host buffers.
pub const fn max_blob_len(sensors: usize, actuators: usize, capacity: usize) -> usize {
    HEADER_LEN
        + 400
        + actuators * 20
        + sensors * 48
        + actuators * 56
        + TRACE_LEN * 14
        + capacity * 27
        + PLACE_CELLS * 16
        + PLACE_CELLS * TRANSITION_WAYS * 13
        + TAXIS_ROWS_PER_ACTUATOR * actuators * MAX_PAIRS * 5
}

/// Taxis rows per actuator: a weight row and a kept row per context, and
/// an eligibility row.
const TAXIS_ROWS_PER_ACTUATOR: usize = 2 * CONTEXTS + 1;

/// A row of the taxis section: weights and kept weights by (context,
/// actuator), eligibility by actuator.
enum TaxisRow {
    Weights(usize, usize),
    Kept(usize, usize),
    Eligibility(usize),
}

impl TaxisRow {
    /// Row `i` of the taxis section of a body with `na` actuators.
    fn at(i: usize, na: usize) -> Self {
        let na = na.max(1);
        let rows = CONTEXTS * na;
        if i < rows {
            Self::Weights(i / na, i % na)
        } else if i < 2 * rows {
            Self::Kept((i - rows) / na, i % na)
        } else {
            Self::Eligibility((i - 2 * rows) % na)
        }
    }
}

/// Row `i` of the taxis section of a body with `na` actuators.
fn taxis_row<const A: usize>(t: &Taxis<A>, i: usize, na: usize) -> &[Fx; MAX_PAIRS] {
    match TaxisRow::at(i, na) {
        TaxisRow::Weights(c, a) => &t.weights[c][a],
        TaxisRow::Kept(c, a) => &t.kept[c][a],
        TaxisRow::Eligibility(a) => &t.eligibility[a],
    }
}

/// Reads and checks the header of a source.
pub fn read_header(src: &mut impl BlobSource) -> Result<Header, DecodeError> {
    if src.len() < HEADER_LEN as u32 {
        return Err(DecodeError::Truncated);
    }
    let mut b = [0u8; HEADER_LEN];
    src.read(0, &mut b)?;
    let header = Header::parse(&b)?;
    if u64::from(header.body_len) + HEADER_LEN as u64 > u64::from(src.len()) {
        return Err(DecodeError::Truncated);
    }
    Ok(header)
}

/// Streams the body through its CRC.
fn check_body(src: &mut impl BlobSource, header: &Header) -> Result<(), DecodeError> {
    let mut digest = crate::CRC32.digest();
    let mut buf = [0u8; 256];
    let mut at = 0u32;
    while at < header.body_len {
        let n = (header.body_len - at).min(buf.len() as u32) as usize;
        src.read(HEADER_LEN as u32 + at, &mut buf[..n])?;
        digest.update(&buf[..n]);
        at += n as u32;
    }
    if digest.finalize() == header.body_crc {
        Ok(())
    } else {
        Err(DecodeError::BodyCrc)
    }
}

/// A small sliding window over the body: records decode from it one by one.
struct Window<'s, Src> {
    src: &'s mut Src,
    next: u32,
    end: u32,
    buf: [u8; MAX_RECORD_LEN],
    lo: usize,
    hi: usize,
}

impl<'s, Src: BlobSource> Window<'s, Src> {
    fn new(src: &'s mut Src, header: &Header) -> Self {
        Self {
            src,
            next: HEADER_LEN as u32,
            end: HEADER_LEN as u32 + header.body_len,
            buf: [0; MAX_RECORD_LEN],
            lo: 0,
            hi: 0,
        }
    }

    fn offset(&self) -> u32 {
        self.next - (self.hi - self.lo) as u32 - HEADER_LEN as u32
    }

    fn take<T: DeserializeOwned>(&mut self) -> Result<T, DecodeError> {
        loop {
            if let Ok((value, rest)) = postcard::take_from_bytes::<T>(&self.buf[self.lo..self.hi]) {
                self.lo = self.hi - rest.len();
                return Ok(value);
            }
            let room = MAX_RECORD_LEN - (self.hi - self.lo);
            let more = (self.end - self.next).min(room as u32) as usize;
            if more == 0 {
                return Err(DecodeError::Malformed {
                    offset: self.offset(),
                });
            }
            self.buf.copy_within(self.lo..self.hi, 0);
            self.hi -= self.lo;
            self.lo = 0;
            self.src
                .read(self.next, &mut self.buf[self.hi..self.hi + more])?;
            self.hi += more;
            self.next += more as u32;
        }
    }
}

/// What a restore did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RestoreReport {
    /// The blob's header.
    pub header: Header,
    /// The saved body differs from the current one.
    pub remapped: bool,
    /// Saved sensor channels with no match in the current body.
    pub unmatched_sensors: u8,
    /// Contingencies set to fade faster.
    pub faded: u16,
}

/// Restores a life from `src` into `organism`, in place, keeping its
/// configuration. On error the organism is untouched.
pub fn restore<const S: usize, const A: usize, const C: usize>(
    organism: &mut Organism<S, A, C>,
    src: &mut impl BlobSource,
) -> Result<RestoreReport, DecodeError> {
    let header = read_header(src)?;
    check_body(src, &header)?;
    apply(organism, src, &header, false)?;
    apply(organism, src, &header, true)
}

/// Decodes every record; writes them into the organism only if `write`.
fn apply<const S: usize, const A: usize, const C: usize>(
    organism: &mut Organism<S, A, C>,
    src: &mut impl BlobSource,
    header: &Header,
    write: bool,
) -> Result<RestoreReport, DecodeError> {
    let mut w = Window::new(src, header);
    let offset = w.offset();
    let core: CoreRecord<A> = w.take()?;
    let (ns, na) = (usize::from(core.sensors), usize::from(core.actuators));
    if ns > S || na > A || core.previous_counts.len() != na || core.dwell_action.len() != na {
        return Err(if ns > S || na > A {
            DecodeError::DoesNotFit
        } else {
            DecodeError::Malformed { offset }
        });
    }
    let same_body = header.fingerprint == organism.config().schema.fingerprint();
    let current = &organism.config().schema;
    if same_body && (ns != current.sensors.len() || na != current.actuators.len()) {
        return Err(DecodeError::Malformed { offset });
    }

    // Match saved channels to current ones by descriptor.
    let mut map: [Option<u8>; S] = [None; S];
    let mut taken = 0u32;
    let mut saved_state = [(Fx::ZERO, Fx::ZERO); S];
    for (i, slot) in map.iter_mut().enumerate().take(ns) {
        let rec: SensorRecord = w.take()?;
        let current = &organism.config().schema.sensors;
        let found = if same_body {
            Some(i)
        } else {
            (0..current.len())
                .find(|&j| taken & (1 << j) == 0 && current[j].same_descriptor(&rec.channel))
        };
        if let Some(j) = found {
            taken |= 1 << j;
            *slot = Some(j as u8);
        }
        saved_state[i] = (rec.previous, rec.slow);
    }
    let mut saved_actuators: Vec<ActuatorChannel, A> = Vec::new();
    for _ in 0..na {
        let rec: ActuatorChannel = w.take()?;
        saved_actuators
            .push(rec)
            .map_err(|_| DecodeError::DoesNotFit)?;
    }
    let mut ring = [TraceEntry::default(); TRACE_LEN];
    for e in &mut ring {
        *e = w.take()?;
    }
    let unmatched_mask: u32 = (0..ns)
        .filter(|&i| map[i].is_none())
        .fold(0, |m, i| m | 1 << i);
    let same_capacity = usize::from(core.capacity) == C;

    if write {
        let current_actuators = organism.config().schema.actuators.clone();
        let life = organism.life_mut();
        life.age = core.age;
        life.physiology = core.physiology;
        life.coupling_state = core.coupling_state;
        life.change_mean = core.change_mean;
        for (j, a) in current_actuators.iter().enumerate() {
            let saved = saved_actuators.iter().position(|s| s == a);
            life.previous_counts[j] = match saved {
                Some(_) if same_body => core.previous_counts[j],
                Some(i) => core.previous_counts[i],
                None => ((i32::from(a.min) + i32::from(a.max)) / 2)
                    .clamp(i32::from(a.safe_min), i32::from(a.safe_max))
                    as i16,
            };
        }
        life.previous_action_code = core.previous_action_code;
        life.previous_context = core.previous_context;
        life.previous_total_drive = core.previous_total_drive;
        life.relief_trend = core.relief_trend;
        life.previous_value = core.previous_value;
        life.td_baseline = core.td_baseline.map(|b| b.clamp(-Fx::ONE, Fx::ONE));
        life.effort = core.effort;
        life.rng = core.rng;
        for (i, m) in map.iter().enumerate().take(ns) {
            if let Some(j) = m {
                life.previous[usize::from(*j)] = saved_state[i].0;
                life.slow[usize::from(*j)] = saved_state[i].1;
            }
        }
        life.traces = if same_capacity {
            EligibilityTraces::from_raw(ring, core.trace_head, core.trace_len)
        } else {
            EligibilityTraces::EMPTY
        };
        life.memory = crate::organism::contingency_memory::ContingencyMemory::new();
        life.spatial.clear();
        life.spatial.current = core
            .spatial_current
            .filter(|c| usize::from(*c) < PLACE_CELLS);
        life.spatial.dwell_reward = core.dwell_reward;
        life.spatial.dwell_ticks = core.dwell_ticks;
        life.spatial.dwell_action[..na].copy_from_slice(&core.dwell_action);
    }

    let mut faded = 0u16;
    for i in 0..usize::from(core.capacity) {
        let mut e: Contingency = w.take()?;
        if !write {
            continue;
        }
        let touches_unmatched = e.channels & unmatched_mask != 0;
        if !same_body {
            e.channels = remap_mask(e.channels, &map[..ns]);
        }
        if touches_unmatched && e.strength > 0 {
            e.fast_fade = true;
            faded = faded.saturating_add(1);
        }
        let decay = *organism.decay();
        let life = organism.life_mut();
        if same_capacity {
            life.memory.restore_slot(i, e);
        } else {
            life.memory.reinsert(e, core.age, &decay);
        }
    }
    for i in 0..PLACE_CELLS {
        let c: PlaceCell = w.take()?;
        if write {
            organism.life_mut().spatial.cells[i] = c;
        }
    }
    for i in 0..PLACE_CELLS * TRANSITION_WAYS {
        let mut t: Transition = w.take()?;
        if usize::from(t.to) >= PLACE_CELLS {
            t = Transition::default();
        }
        if write {
            organism.life_mut().spatial.transitions[i / TRANSITION_WAYS][i % TRANSITION_WAYS] = t;
        }
    }
    // A learned taxis is kept only in the body it was learned in: its rows
    // are per actuator, and another body's actuators are another story.
    let mut taxis = Taxis::<A>::new();
    for i in 0..TAXIS_ROWS_PER_ACTUATOR * na {
        let row: [Fx; MAX_PAIRS] = w.take()?;
        let clamp = |limit: Fx| row.map(|x| x.clamp(-limit, limit));
        match TaxisRow::at(i, na) {
            TaxisRow::Weights(c, a) => taxis.weights[c][a] = clamp(WEIGHT_LIMIT),
            TaxisRow::Kept(c, a) => taxis.kept[c][a] = clamp(WEIGHT_LIMIT),
            TaxisRow::Eligibility(a) => taxis.eligibility[a] = clamp(Fx::ONE),
        }
    }
    if write {
        let life = organism.life_mut();
        life.taxis = if same_body { taxis } else { Taxis::new() };
        life.previous_in_charge = core.previous_in_charge.min(CONTEXTS as u8 - 1);
    }
    if w.offset() != header.body_len {
        // Bytes after the last record: not a blob this build wrote.
        return Err(DecodeError::Malformed { offset: w.offset() });
    }
    Ok(RestoreReport {
        header: *header,
        remapped: !same_body,
        unmatched_sensors: unmatched_mask.count_ones() as u8,
        faded,
    })
}

/// Moves channel bits from saved indices to current ones; unmatched drop.
fn remap_mask(mask: u32, map: &[Option<u8>]) -> u32 {
    map.iter()
        .enumerate()
        .filter(|(i, _)| mask & (1 << i) != 0)
        .filter_map(|(_, j)| *j)
        .fold(0, |m, j| m | 1 << j)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::organism::tests::{Small, frame, small, small_config};

    const LEN: usize = max_blob_len(4, 2, 64);

    fn lived(ticks: u32) -> Small {
        let mut o = small(11);
        for t in 0..ticks {
            o.tick(&frame(t));
        }
        o
    }

    #[test]
    fn a_blob_round_trips_exactly_and_the_life_continues_identically() {
        let mut original = lived(300);
        let mut buf = [0u8; LEN];
        let n = encode(&original, 0, &mut buf).unwrap();
        let mut restored = small(99);
        let report = restore(&mut restored, &mut &buf[..n]).unwrap();
        assert!(!report.remapped);
        // The seed differs, but the RNG state came with the blob.
        assert_eq!(restored.life(), original.life());
        for t in 300..600 {
            assert_eq!(restored.tick(&frame(t)), original.tick(&frame(t)));
        }
    }

    #[test]
    fn every_truncation_is_a_typed_error_and_leaves_the_organism_untouched() {
        let original = lived(100);
        let mut buf = [0u8; LEN];
        let n = encode(&original, 0, &mut buf).unwrap();
        let mut target = small(1);
        let before = target.clone();
        for cut in 0..n {
            assert!(restore(&mut target, &mut &buf[..cut]).is_err(), "cut {cut}");
            assert_eq!(target, before);
        }
    }

    #[test]
    fn a_permuted_body_remaps_channels_by_descriptor() {
        let original = lived(200);
        let mut buf = [0u8; LEN];
        let n = encode(&original, 0, &mut buf).unwrap();
        let mut cfg = small_config(11);
        cfg.schema.sensors.swap(0, 3);
        cfg.couplings.clear();
        let mut other = Small::new();
        other.configure(&cfg).unwrap();
        let report = restore(&mut other, &mut &buf[..n]).unwrap();
        assert!(report.remapped);
        assert_eq!(report.unmatched_sensors, 0);
        assert_eq!(other.life().previous[3], original.life().previous[0]);
        assert_eq!(
            other.life().memory.occupied(),
            original.life().memory.occupied()
        );
    }

    #[test]
    fn contingencies_on_channels_the_new_body_lacks_fade_faster() {
        let original = lived(300);
        let mut buf = [0u8; LEN];
        let n = encode(&original, 0, &mut buf).unwrap();
        let mut cfg = small_config(11);
        cfg.schema.sensors[3].max = 1023; // a different light sensor
        let mut other = Small::new();
        other.configure(&cfg).unwrap();
        let report = restore(&mut other, &mut &buf[..n]).unwrap();
        assert_eq!(report.unmatched_sensors, 1);
        assert!(report.faded > 0);
        let faded = other
            .life()
            .memory
            .slots()
            .iter()
            .filter(|e| e.fast_fade)
            .count();
        assert_eq!(faded, usize::from(report.faded));
    }

    #[test]
    fn a_header_claiming_a_huge_body_is_refused_before_reading_it() {
        let original = lived(10);
        let mut buf = [0u8; LEN];
        let n = encode(&original, 0, &mut buf).unwrap();
        let mut header = Header::parse(buf[..HEADER_LEN].try_into().unwrap()).unwrap();
        header.body_len = u32::MAX;
        buf[..HEADER_LEN].copy_from_slice(&header.to_bytes());
        let mut target = small(1);
        let before = target.clone();
        assert_eq!(
            restore(&mut target, &mut &buf[..n]),
            Err(DecodeError::Truncated)
        );
        assert_eq!(target, before);
    }

    #[test]
    fn header_damage_is_named() {
        let original = lived(10);
        let mut buf = [0u8; LEN];
        let n = encode(&original, 0, &mut buf).unwrap();
        let mut target = small(1);
        let mut bad = buf;
        bad[0] ^= 1;
        assert_eq!(
            restore(&mut target, &mut &bad[..n]),
            Err(DecodeError::BadMagic)
        );
        let mut bad = buf;
        bad[13] ^= 1;
        assert_eq!(
            restore(&mut target, &mut &bad[..n]),
            Err(DecodeError::HeaderCrc)
        );
        let mut bad = buf;
        bad[HEADER_LEN + 5] ^= 1;
        assert_eq!(
            restore(&mut target, &mut &bad[..n]),
            Err(DecodeError::BodyCrc)
        );
    }
}
