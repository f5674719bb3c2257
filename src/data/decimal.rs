//! Numbers as text: the shortest decimal that reads back to the same bits, written exactly as
//! Rust's `Display` writes it (no exponent, no trailing `.0`, `-0` for negative zero), so a
//! file written a row at a time into one buffer has the bytes `f64::to_string` would give.
//!
//! `Display` finds the digits with Grisu and Dragon4 and allocates nothing here either, but
//! formatting is most of the cost of writing calibrated samples; zmij (Schubfach) finds the
//! same shortest digits several times faster, and this module places the decimal point and
//! breaks exact ties as `Display` does. The conformance tests hold the two equal on random
//! bit patterns, halfway numbers and the formats' edges.

/// Appends `x` to `out` as `x.to_string()` writes it.
#[inline]
pub fn push_shortest(out: &mut Vec<u8>, x: f64) {
    if !x.is_finite() {
        use std::io::Write;
        let _ = write!(out, "{x}");
        return;
    }
    let mut buffer = zmij::Buffer::new();
    let text = buffer.format_finite(x).as_bytes();
    // Most numbers zmij writes as `d.ddd` with the digits Display writes: taken as they are,
    // unless the number may lie halfway between two candidates (its binary exponent is one
    // below the last digit's decimal one).
    // An exponent, where there is one, is among the last five bytes (`e-324`); the point
    // comes after a few digits.
    let tail = &text[text.len().saturating_sub(5)..];
    if !tail.contains(&b'e') && !text.ends_with(b".0") {
        let dot = text.iter().position(|&b| b == b'.');
        let fraction_digits = dot.map_or(0, |dot| text.len() - dot - 1);
        if odd_part_exponent(x) != -(fraction_digits as i32) - 1 {
            out.extend_from_slice(text);
            return;
        }
    }
    let (negative, text) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    // Otherwise `d.ddd`, `0.000ddd`, `ddd.0` or `d.ddde±x`: the digits and the power of ten.
    let (mantissa, exponent) = match memchr::memchr(b'e', text) {
        Some(at) => (&text[..at], parse_exponent(&text[at + 1..])),
        None => (text, 0),
    };
    let (whole, fraction) = match memchr::memchr(b'.', mantissa) {
        Some(at) => (&mantissa[..at], &mantissa[at + 1..]),
        None => (mantissa, &[][..]),
    };
    // The value is 0.DIGITS × 10^point, DIGITS without leading or trailing zeros.
    let mut digits = [0u8; 40];
    let mut count = 0;
    for &d in whole.iter().chain(fraction) {
        digits[count] = d;
        count += 1;
    }
    let mut point = whole.len() as i32 + exponent;
    let leading = digits[..count].iter().take_while(|&&d| d == b'0').count();
    let trailing = digits[leading..count]
        .iter()
        .rev()
        .take_while(|&&d| d == b'0')
        .count();
    let mut digits = &digits[leading..count - trailing];
    point -= leading as i32;
    // Where the number lies exactly halfway between two shortest candidates, `Display` takes
    // the one further from zero (zmij may take the other).
    let mut rounded_up = [0u8; 20];
    if !digits.is_empty() {
        let value = digits
            .iter()
            .fold(0u64, |n, d| n * 10 + u64::from(d - b'0'));
        let exponent = point - digits.len() as i32;
        if is_halfway_above(x.abs(), value, exponent) {
            let text = (value + 1).to_string();
            let kept = text.trim_end_matches('0');
            rounded_up[..kept.len()].copy_from_slice(kept.as_bytes());
            point += text.len() as i32 - digits.len() as i32;
            digits = &rounded_up[..kept.len()];
        }
    }
    if negative {
        out.push(b'-');
    }
    if digits.is_empty() {
        out.push(b'0');
        return;
    }
    let length = digits.len() as i32;
    if point <= 0 {
        out.extend_from_slice(b"0.");
        out.resize(out.len() + (-point) as usize, b'0');
        out.extend_from_slice(digits);
    } else if point >= length {
        out.extend_from_slice(digits);
        out.resize(out.len() + (point - length) as usize, b'0');
    } else {
        let (before, after) = digits.split_at(point as usize);
        out.extend_from_slice(before);
        out.push(b'.');
        out.extend_from_slice(after);
    }
}

/// The mantissa and binary exponent of `|x|` (finite), the mantissa odd: `|x| = odd × 2^k`;
/// `(0, 0)` for zero.
#[inline]
fn odd_part(x: f64) -> (u64, i32) {
    let bits = x.abs().to_bits();
    let (mantissa, power_of_two) = match (bits >> 52) as i32 {
        0 => (bits, -1074),
        biased => ((bits & ((1 << 52) - 1)) | (1 << 52), biased - 1075),
    };
    if mantissa == 0 {
        return (0, 0);
    }
    let zeros = mantissa.trailing_zeros();
    (mantissa >> zeros, power_of_two + zeros as i32)
}

/// The `k` of [`odd_part`].
#[inline]
fn odd_part_exponent(x: f64) -> i32 {
    odd_part(x).1
}

/// Whether `x` (positive, finite) is exactly `(digits + ½) × 10^exponent`.
fn is_halfway_above(x: f64, digits: u64, exponent: i32) -> bool {
    // x = odd × 2^k; the halfway point is (2 digits + 1) × 5^e × 2^(e − 1).
    let (odd, k) = odd_part(x);
    if odd == 0 || k != exponent - 1 {
        return false;
    }
    let odd = u128::from(odd);
    let halfway_odd = u128::from(2 * digits + 1);
    let five_power = |n: u32| 5u128.checked_pow(n);
    if exponent >= 0 {
        five_power(exponent as u32)
            .and_then(|p| halfway_odd.checked_mul(p))
            .is_some_and(|h| h == odd)
    } else {
        five_power((-exponent) as u32)
            .and_then(|p| odd.checked_mul(p))
            .is_some_and(|o| o == halfway_odd)
    }
}

/// The exponent written after `e`: an optional sign and up to three digits.
fn parse_exponent(text: &[u8]) -> i32 {
    let (negative, digits) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, text),
    };
    let magnitude = digits
        .iter()
        .fold(0i32, |n, d| n * 10 + i32::from(d - b'0'));
    if negative { -magnitude } else { magnitude }
}

#[cfg(test)]
mod tests {
    use super::push_shortest;
    use proptest::prelude::*;

    fn shortest(x: f64) -> String {
        let mut out = Vec::new();
        push_shortest(&mut out, x);
        String::from_utf8(out).unwrap()
    }

    /// The edges of the formats: zeros, powers of ten around where zmij switches to an
    /// exponent, the smallest and largest numbers, non-finite values.
    #[test]
    fn edges_are_written_as_display_writes_them() {
        let mut cases = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.3,
            1.5,
            16.6,
            -4.623764215564435,
            1460510116973141.2,
            10000.0 + 2f64.powi(-13),
            123456789012345680.0,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            5e-324,
            -5e-324,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for k in -30..=30 {
            cases.push(10f64.powi(k));
            cases.push(-1.25 * 10f64.powi(k));
            cases.push(9.999999999999999 * 10f64.powi(k));
        }
        for x in cases {
            assert_eq!(shortest(x), x.to_string(), "{x:e}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(50_000))]

        /// Any bit pattern: the same text as `Display`.
        #[test]
        fn any_bits_are_written_as_display_writes_them(bits in any::<u64>()) {
            let x = f64::from_bits(bits);
            prop_assert_eq!(shortest(x), x.to_string());
        }

        /// Numbers exactly halfway between two shortest candidates, where the rounding rule
        /// decides: a whole number and a quarter or three quarters, at any size.
        #[test]
        fn halfway_numbers_are_written_as_display_writes_them(
            whole in 0u64..(1 << 53), quarters in 0u32..4, shift in -60i32..60, negative: bool
        ) {
            let x = (whole as f64 + f64::from(quarters) / 4.0) * 2f64.powi(shift);
            let x = if negative { -x } else { x };
            prop_assert_eq!(shortest(x), x.to_string());
        }

        /// Numbers of the sizes measurements hold, with few and many digits.
        #[test]
        fn measured_values_are_written_as_display_writes_them(
            x in -1e6f64..1e6, digits in 0u32..12
        ) {
            let scale = 10f64.powi(digits as i32);
            let rounded = (x * scale).round() / scale;
            prop_assert_eq!(shortest(x), x.to_string());
            prop_assert_eq!(shortest(rounded), rounded.to_string());
        }
    }
}
