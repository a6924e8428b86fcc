//! Order-independent memory keys.
//!
//! A key over several channels is a wrapping *sum* of per-channel hashes,
//! each mixing the channel's descriptor hash (its schema entry without name
//! or index) with a small quantised value. Addition commutes, so permuting
//! channels together with their schema leaves every key unchanged: this is
//! what makes the organism exactly equivariant to channel order.
//!
//! Invariant: no function here takes a channel index.

/// A 32-bit finaliser (murmur3 fmix32): good avalanche, cheap on RV32.
pub const fn mix32(mut h: u32) -> u32 {
    h ^= h >> 16;
    h = h.wrapping_mul(0x85eb_ca6b);
    h ^= h >> 13;
    h = h.wrapping_mul(0xc2b2_ae35);
    h ^= h >> 16;
    h
}

/// One channel's share of a key: its descriptor hash mixed with a value.
pub const fn term(descriptor: u32, value: i32) -> u32 {
    mix32(descriptor ^ mix32((value as u32).wrapping_add(0x9e37_79b9)))
}

/// Accumulates terms into an order-independent key.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct KeySum(u32);

impl KeySum {
    /// Adds one channel's term.
    pub fn add(&mut self, descriptor: u32, value: i32) {
        self.0 = self.0.wrapping_add(term(descriptor, value));
    }

    /// The finished key, mixed once more so sums of few terms spread well.
    pub const fn finish(self) -> u32 {
        mix32(self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_sum_ignores_the_order_of_its_terms() {
        let mut a = KeySum::default();
        a.add(11, 1);
        a.add(22, -1);
        a.add(33, 0);
        let mut b = KeySum::default();
        b.add(33, 0);
        b.add(11, 1);
        b.add(22, -1);
        assert_eq!(a.finish(), b.finish());
    }

    #[test]
    fn key_sum_tells_apart_which_channel_moved() {
        let mut a = KeySum::default();
        a.add(11, 1);
        a.add(22, 0);
        let mut b = KeySum::default();
        b.add(11, 0);
        b.add(22, 1);
        assert_ne!(a.finish(), b.finish());
    }
}
