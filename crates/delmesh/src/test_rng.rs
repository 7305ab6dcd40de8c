//! The unit tests' pseudo-random numbers: a xorshift64 generator, so that a test's random
//! cases are the same on every run and platform without a dependency.

/// The raw 64-bit states of xorshift64 (13, 7, 17) from `seed` (non-zero).
pub(crate) fn bits(mut x: u64) -> impl FnMut() -> u64 {
    move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    }
}

/// Uniform numbers in `[0, 1)` (the top 53 bits of [`bits`]).
pub(crate) fn unit(seed: u64) -> impl FnMut() -> f64 {
    let mut next = bits(seed);
    move || (next() >> 11) as f64 / (1u64 << 53) as f64
}
