//! The last 64 yes/no outcomes in one word: how a watchdog counts invalid frames or commands
//! interleaved with valid ones (a valid one resets an in-a-row count, not this). Shared by the
//! controller's sensor watchdog and the plant's command guard; allocation-free.

/// How many outcomes [`RecentFlags`] remembers.
pub const RECENT_FLAGS_WINDOW: u32 = u64::BITS;

/// The last [`RECENT_FLAGS_WINDOW`] outcomes, newest in bit 0.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RecentFlags(u64);

impl RecentFlags {
    /// Records one outcome (`set`: it counts, e.g. the frame was invalid); the oldest leaves.
    pub fn push(&mut self, set: bool) {
        self.0 = (self.0 << 1) | u64::from(set);
    }

    /// How many of the remembered outcomes were set.
    pub fn count(&self) -> u32 {
        self.0.count_ones()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_the_last_64_and_forgets_older_ones() {
        let mut r = RecentFlags::default();
        for i in 0..64 {
            r.push(i % 8 == 7);
        }
        assert_eq!(r.count(), 8);
        for _ in 0..63 {
            r.push(false);
        }
        assert_eq!(r.count(), 1, "only the newest of the first 64 is left");
        r.push(false);
        assert_eq!(r.count(), 0);
    }
}
