//! Online decimation into a bounded number of buckets of consecutive ticks.
//!
//! What it does: each tick becomes a one-tick bucket that is merged into the
//! open bucket; a full bucket is closed. When `capacity` buckets are closed,
//! neighbours are merged pairwise and the bucket width doubles. A bucket
//! keeps the minimum and maximum of every series, so a one-tick spike
//! survives any amount of merging.
//!
//! What it must not know: what the series mean or how they are drawn.
//!
//! Invariants: never more than `capacity` closed buckets plus one open one,
//! whatever the run length; buckets are in tick order and cover every
//! observed tick exactly once.

/// Something that summarises a run of consecutive ticks.
pub(crate) trait Merge {
    /// Folds `later`, the ticks right after `self`'s, into `self`.
    fn merge(&mut self, later: &Self);
}

/// A bounded, online sequence of buckets.
#[derive(Clone, Debug)]
pub(crate) struct Decimator<B> {
    closed: Vec<B>,
    open: Option<(B, u64)>,
    width_ticks: u64,
    capacity: usize,
}

impl<B: Merge + Clone> Decimator<B> {
    /// At most `capacity` (rounded up to even, at least 2) buckets.
    pub(crate) fn new(capacity: usize) -> Self {
        let capacity = capacity.max(2).next_multiple_of(2);
        Self {
            closed: Vec::with_capacity(capacity),
            open: None,
            width_ticks: 1,
            capacity,
        }
    }

    /// Adds the next tick, summarised as a one-tick bucket.
    pub(crate) fn push(&mut self, tick: B) {
        let (bucket, n) = match self.open.take() {
            Some((mut b, n)) => {
                b.merge(&tick);
                (b, n + 1)
            }
            None => (tick, 1),
        };
        if n < self.width_ticks {
            self.open = Some((bucket, n));
            return;
        }
        self.closed.push(bucket);
        if self.closed.len() >= self.capacity {
            let old = std::mem::take(&mut self.closed);
            let mut pairs = old.chunks_exact(2);
            for pair in &mut pairs {
                if let [a, b] = pair {
                    let mut a = a.clone();
                    a.merge(b);
                    self.closed.push(a);
                }
            }
            self.closed.extend(pairs.remainder().iter().cloned());
            self.width_ticks *= 2;
        }
    }

    /// Every bucket so far, the open one last.
    pub(crate) fn buckets(&self) -> impl Iterator<Item = &B> {
        self.closed.iter().chain(self.open.as_ref().map(|(b, _)| b))
    }

    /// How many buckets [`Self::buckets`] yields.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.closed.len() + usize::from(self.open.is_some())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Debug, PartialEq)]
    struct MinMax {
        first: u64,
        last: u64,
        min: f32,
        max: f32,
    }

    impl Merge for MinMax {
        fn merge(&mut self, later: &Self) {
            self.last = later.last;
            self.min = self.min.min(later.min);
            self.max = self.max.max(later.max);
        }
    }

    fn sample(i: u64, v: f32) -> MinMax {
        MinMax {
            first: i,
            last: i,
            min: v,
            max: v,
        }
    }

    #[test]
    fn decimation_keeps_the_extremes_of_a_one_tick_spike() {
        let mut d = Decimator::new(1000);
        for i in 0..144_000u64 {
            let v = match i {
                77_777 => 9.0,
                100_001 => -5.0,
                _ => (i as f32 * 0.001).sin(),
            };
            d.push(sample(i, v));
        }
        assert!(d.len() <= 1001);
        let max = d.buckets().map(|b| b.max).fold(f32::MIN, f32::max);
        let min = d.buckets().map(|b| b.min).fold(f32::MAX, f32::min);
        assert_eq!(max, 9.0);
        assert_eq!(min, -5.0);
    }

    #[test]
    fn buckets_cover_every_tick_once_in_order() {
        let mut d = Decimator::new(10);
        for i in 0..1234u64 {
            d.push(sample(i, 0.0));
        }
        let mut next = 0;
        for b in d.buckets() {
            assert_eq!(b.first, next);
            next = b.last + 1;
        }
        assert_eq!(next, 1234);
        assert!(d.len() <= 11);
    }
}
