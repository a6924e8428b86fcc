//! A fault-injecting byte stream, in the manner of smoltcp's fault-injecting
//! device: it sits between the host's [`super::serial::SerialLink`] and the
//! port and corrupts, drops, duplicates and delays bytes in both directions,
//! presses the board's reset button, cuts the wire for good, or turns the
//! board into one that babbles garbage and no longer listens.
//!
//! What it must not know: frames or messages. It decides per byte, from a
//! seeded generator, so the same seed and the same traffic give the same
//! faults.
//!
//! Invariants: with every rate at zero and no reset or cut scheduled it
//! passes bytes through unchanged; a cut wire stays cut (writes vanish,
//! reads time out); a babbling board stays babbling (writes vanish, reads
//! give random bytes); an unplugged port fails every read, write and
//! flush until its time is up; delays only sleep, they never reorder
//! bytes.

use std::io::{ErrorKind, Read, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use super::serial::ByteStream;

/// What to do to the bytes, as probabilities per byte.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FaultRates {
    /// A byte has one random bit flipped.
    pub corrupt: f64,
    /// A byte is lost.
    pub drop: f64,
    /// A byte arrives twice.
    pub duplicate: f64,
    /// A read is held back for [`FaultRates::delay_ms`] first.
    pub delay: f64,
    /// How long a delayed read waits, milliseconds.
    pub delay_ms: u64,
}

/// Faults and when the board suffers them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FaultPlan {
    /// Per-byte faults, host to board and board to host alike.
    pub rates: FaultRates,
    /// Press the board's reset button once the host has written this many
    /// bytes.
    pub reset_after_host_bytes: Option<u64>,
    /// Cut the wire for good once the host has written this many bytes.
    pub cut_after_host_bytes: Option<u64>,
    /// From this many host bytes on, the board only babbles: every read
    /// gives random bytes and nothing the host writes reaches it.
    pub babble_after_host_bytes: Option<u64>,
    /// Pull the plug once the host has written this many bytes: every
    /// read and write fails, as on a port that went away, for
    /// [`FaultPlan::unplugged_ms`]; then the port is back.
    pub unplug_after_host_bytes: Option<u64>,
    /// How long the port stays away, milliseconds.
    pub unplugged_ms: u64,
}

/// Where the line stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Wire {
    Connected,
    Cut,
    Babbling,
    Unplugged { until: Instant },
}

impl Wire {
    /// Where it stands now: an unplugged port comes back when its time
    /// is up.
    fn now(self) -> Self {
        match self {
            Wire::Unplugged { until } if Instant::now() >= until => Wire::Connected,
            w => w,
        }
    }
}

fn gone() -> std::io::Error {
    std::io::Error::new(ErrorKind::BrokenPipe, "the port went away")
}

/// SplitMix64: small, seedable, good enough to place faults.
struct FaultDice(u64);

impl FaultDice {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn chance(&mut self, p: f64) -> bool {
        p > 0.0 && (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64 <= p
    }

    /// Applies the per-byte faults of `rates` to `bytes`, appending to `out`.
    fn mangle(&mut self, rates: &FaultRates, bytes: &[u8], out: &mut Vec<u8>) {
        for &b in bytes {
            if self.chance(rates.drop) {
                continue;
            }
            let b = if self.chance(rates.corrupt) {
                b ^ (1 << (self.next_u64() % 8))
            } else {
                b
            };
            out.push(b);
            if self.chance(rates.duplicate) {
                out.push(b);
            }
        }
    }
}

/// A byte stream with seeded faults.
pub struct FaultyStream<T> {
    inner: T,
    plan: FaultPlan,
    /// Each direction has its own dice, so the faults one way do not
    /// depend on the traffic the other way.
    to_board: FaultDice,
    to_host: FaultDice,
    host_bytes: u64,
    reset_button: Option<Arc<AtomicBool>>,
    wire: Wire,
    scratch: Vec<u8>,
}

impl<T: ByteStream> FaultyStream<T> {
    /// Wraps `inner`; `seed` is the run's fault stream (derive it with
    /// `crate::scenario::scenario_stream_seed(seed, "fault")`). `reset_button` is
    /// what a scheduled reset presses (a [`super::board_emu::BoardEmu`]'s).
    pub fn new(
        inner: T,
        plan: FaultPlan,
        seed: u64,
        reset_button: Option<Arc<AtomicBool>>,
    ) -> Self {
        Self {
            inner,
            plan,
            to_board: FaultDice(seed ^ 0x9e37_79b9_7f4a_7c15),
            to_host: FaultDice(seed ^ 0x6a09_e667_f3bc_c908),
            host_bytes: 0,
            reset_button,
            wire: Wire::Connected,
            scratch: Vec::new(),
        }
    }
}

impl<T: ByteStream> Read for FaultyStream<T> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        self.wire = self.wire.now();
        match self.wire {
            Wire::Connected => {}
            Wire::Unplugged { .. } => {
                std::thread::sleep(Duration::from_millis(5));
                return Err(gone());
            }
            Wire::Cut => {
                std::thread::sleep(Duration::from_millis(5));
                return Err(ErrorKind::TimedOut.into());
            }
            Wire::Babbling => {
                // About what a 115 200 baud line carries in a millisecond.
                std::thread::sleep(Duration::from_millis(1));
                let len = out.len().min(12);
                for b in &mut out[..len] {
                    *b = self.to_host.next_u64() as u8;
                }
                return Ok(len);
            }
        }
        if self.to_host.chance(self.plan.rates.delay) {
            std::thread::sleep(Duration::from_millis(self.plan.rates.delay_ms));
        }
        // Read at most half, so a duplicated byte always has room.
        let room = (out.len() / 2).max(1);
        let mut raw = vec![0u8; room];
        let n = self.inner.read(&mut raw)?;
        let mut mangled = Vec::with_capacity(2 * n);
        self.to_host.mangle(
            &self.plan.rates,
            raw.get(..n).unwrap_or_default(),
            &mut mangled,
        );
        if n > 0 && mangled.is_empty() {
            return Err(ErrorKind::TimedOut.into());
        }
        let len = mangled.len().min(out.len());
        out[..len].copy_from_slice(&mangled[..len]);
        Ok(len)
    }
}

impl<T: ByteStream> Write for FaultyStream<T> {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.host_bytes += bytes.len() as u64;
        if let Some(at) = self.plan.reset_after_host_bytes
            && self.host_bytes >= at
        {
            self.plan.reset_after_host_bytes = None;
            if let Some(button) = &self.reset_button {
                button.store(true, Ordering::Relaxed);
            }
        }
        let reached = |at: Option<u64>| at.is_some_and(|at| self.host_bytes >= at);
        self.wire = self.wire.now();
        if self.wire == Wire::Connected {
            if reached(self.plan.cut_after_host_bytes) {
                self.wire = Wire::Cut;
            } else if reached(self.plan.babble_after_host_bytes) {
                self.wire = Wire::Babbling;
            } else if reached(self.plan.unplug_after_host_bytes) {
                self.plan.unplug_after_host_bytes = None;
                let until = Instant::now() + Duration::from_millis(self.plan.unplugged_ms);
                self.wire = Wire::Unplugged { until };
            }
        }
        match self.wire {
            Wire::Connected => {}
            Wire::Unplugged { .. } => return Err(gone()),
            Wire::Cut | Wire::Babbling => return Ok(bytes.len()),
        }
        let mut mangled = std::mem::take(&mut self.scratch);
        mangled.clear();
        self.to_board.mangle(&self.plan.rates, bytes, &mut mangled);
        let result = self.inner.write_all(&mangled);
        self.scratch = mangled;
        result.map(|()| bytes.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.wire = self.wire.now();
        match self.wire {
            Wire::Connected => {}
            Wire::Unplugged { .. } => return Err(gone()),
            Wire::Cut | Wire::Babbling => return Ok(()),
        }
        self.inner.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Loop(std::collections::VecDeque<u8>);

    impl Read for Loop {
        fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
            let n = out.len().min(self.0.len());
            for slot in out.iter_mut().take(n) {
                *slot = self.0.pop_front().unwrap_or(0);
            }
            if n == 0 {
                return Err(ErrorKind::TimedOut.into());
            }
            Ok(n)
        }
    }

    impl Write for Loop {
        fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
            self.0.extend(bytes);
            Ok(bytes.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    fn through(plan: FaultPlan, seed: u64) -> Vec<u8> {
        let mut s = FaultyStream::new(Loop(Default::default()), plan, seed, None);
        let data: Vec<u8> = (0..=255).cycle().take(4000).collect();
        s.write_all(&data).unwrap();
        s.inner.0.iter().copied().collect()
    }

    #[test]
    fn zero_rates_pass_bytes_through_unchanged() {
        let data: Vec<u8> = (0..=255).cycle().take(4000).collect();
        assert_eq!(through(FaultPlan::default(), 1), data);
    }

    #[test]
    fn the_same_seed_gives_the_same_faults_and_another_seed_others() {
        let plan = FaultPlan {
            rates: FaultRates {
                corrupt: 0.01,
                drop: 0.01,
                duplicate: 0.01,
                ..FaultRates::default()
            },
            ..FaultPlan::default()
        };
        let data: Vec<u8> = (0..=255).cycle().take(4000).collect();
        assert_eq!(through(plan, 7), through(plan, 7));
        assert_ne!(through(plan, 7), through(plan, 8));
        assert_ne!(through(plan, 7), data);
    }

    #[test]
    fn a_cut_wire_swallows_writes_and_times_out_reads() {
        let plan = FaultPlan {
            cut_after_host_bytes: Some(10),
            ..FaultPlan::default()
        };
        let mut s = FaultyStream::new(Loop(Default::default()), plan, 0, None);
        s.write_all(&[1; 20]).unwrap();
        assert!(s.inner.0.is_empty());
        let mut buf = [0u8; 4];
        assert_eq!(s.read(&mut buf).unwrap_err().kind(), ErrorKind::TimedOut);
    }

    #[test]
    fn a_babbling_board_swallows_writes_and_answers_every_read_with_noise() {
        let plan = FaultPlan {
            babble_after_host_bytes: Some(10),
            ..FaultPlan::default()
        };
        let mut s = FaultyStream::new(Loop(Default::default()), plan, 3, None);
        s.write_all(&[1; 20]).unwrap();
        assert!(s.inner.0.is_empty());
        let mut reads = [[0u8; 8]; 2];
        for r in &mut reads {
            assert_eq!(s.read(r).unwrap(), 8);
        }
        assert_ne!(reads[0], reads[1], "noise, not a repeated pattern");
    }
}
