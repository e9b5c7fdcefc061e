//! FNV-1a (64 bit): a hash that stays the same across Rust releases and hosts, so the stamp
//! of a virtual environment written by one build is read correctly by the next.

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a of `parts` in order, as 16 hex digits.
pub(crate) fn hex(parts: &[&[u8]]) -> String {
    let mut h = OFFSET;
    for part in parts {
        for &b in *part {
            h ^= u64::from(b);
            h = h.wrapping_mul(PRIME);
        }
        // A separator, so ("ab", "c") and ("a", "bc") differ.
        h ^= 0xff;
        h = h.wrapping_mul(PRIME);
    }
    format!("{h:016x}")
}

#[cfg(test)]
mod tests {
    #[test]
    fn known_value_and_part_boundaries() {
        // FNV-1a 64 of the bytes "a", 0xff (one part and its separator), as the reference
        // algorithm computes it (of "a" alone it is af63dc4c8601ec8c).
        assert_eq!(super::hex(&[b"a"]), "089bc907b544c769");
        assert_ne!(super::hex(&[b"ab", b"c"]), super::hex(&[b"a", b"bc"]));
        assert_ne!(super::hex(&[b"x"]), super::hex(&[b"y"]));
    }
}
