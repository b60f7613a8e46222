//! SplitMix64 (Steele, Lea, Flood 2014): the counter-based mixer behind the
//! random schedule's widths and the digital loop's measurement noise.

/// One SplitMix64 output for the state `z` (a pure function: counter-based).
pub(crate) fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The published SplitMix64 outputs for the states 0 and 0x9E3779B97F4A7C15
    /// (the generator's first two outputs from seed 0).
    #[test]
    fn splitmix64_matches_the_reference_outputs() {
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
        assert_eq!(splitmix64(0x9E37_79B9_7F4A_7C15), 0x6E78_9E6A_A1B9_65F4);
    }
}
