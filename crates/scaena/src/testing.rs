//! Helpers shared by the library's unit tests.

/// Xorshift64 from `seed` (not 0): a small deterministic generator of
/// test inputs, one `u64` per call.
pub(crate) fn xorshift64(seed: u64) -> impl FnMut() -> u64 {
    let mut x = seed;
    move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    }
}
