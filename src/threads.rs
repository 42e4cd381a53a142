//! How many worker threads a run uses. Every parallel part of penfit gives
//! the same numbers whatever the count; this only sets the speed.

/// The most worker threads any part of penfit starts.
pub const MAX_THREADS: usize = 64;

/// The cores this machine offers (1 if it cannot tell).
pub fn available() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// A requested thread count within 1..=[`MAX_THREADS`].
pub fn clamp(n: usize) -> usize {
    n.clamp(1, MAX_THREADS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_stay_within_one_and_the_maximum() {
        assert_eq!(clamp(0), 1);
        assert_eq!(clamp(3), 3);
        assert_eq!(clamp(1000), MAX_THREADS);
        assert!(available() >= 1);
    }
}
