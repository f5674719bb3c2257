//! The number styles of the MASCOT report, in one place, so every text block, table and
//! parameter file prints a quantity the same way.
//!
//! | style | example | used for |
//! | --- | --- | --- |
//! | [`signed_fixed`] | `+0.997848` | matrix elements |
//! | [`fixed`] | `21.089`, `-4.858` | fields, standard deviations, temperatures |
//! | [`dms`] | `+89°41'1"` | angles |
//! | [`scientific`] | `9.98815E-1`, `8.9684E+1` | polynomial coefficients |

use nalgebra::{Matrix3, Vector3};

/// Rounds to `decimals` places and removes the sign of a result that rounds to zero, so no
/// table ever shows `-0.000`.
fn rounded(value: f64, decimals: usize) -> f64 {
    let scale = 10f64.powi(decimals as i32);
    let r = (value * scale).round() / scale;
    if r == 0.0 { 0.0 } else { value }
}

/// `value` with `decimals` places and an explicit sign: `+0.997848`, `-0.013611`, `+0.000000`.
pub fn signed_fixed(value: f64, decimals: usize) -> String {
    format!("{:+.*}", decimals, rounded(value, decimals))
}

/// `value` with `decimals` places, a sign only when negative: `21.089`, `-4.858`.
pub fn fixed(value: f64, decimals: usize) -> String {
    format!("{:.*}", decimals, rounded(value, decimals))
}

/// An angle in degrees as signed degrees, arc minutes and whole arc seconds: `+89°41'1"`.
/// Rounds the total to the nearest second first, so `60"` never appears.
pub fn dms(angle_deg: f64) -> String {
    let total_arcsec = (angle_deg.abs() * 3600.0).round() as u64;
    let sign = if angle_deg < 0.0 && total_arcsec > 0 {
        '-'
    } else {
        '+'
    };
    let degrees = total_arcsec / 3600;
    let minutes = (total_arcsec % 3600) / 60;
    let seconds = total_arcsec % 60;
    format!("{sign}{degrees}°{minutes}'{seconds}\"")
}

/// Parses an angle printed as `+89°41'1"` (sign optional, minutes and seconds optional) into
/// degrees.
pub fn parse_dms(text: &str) -> Option<f64> {
    let text = text.trim();
    let (sign, rest) = match text.strip_prefix('-') {
        Some(rest) => (-1.0, rest),
        None => (1.0, text.strip_prefix('+').unwrap_or(text)),
    };
    let (degrees, rest) = rest.split_once('°')?;
    let degrees: f64 = degrees.trim().parse().ok()?;
    let (minutes, rest) = match rest.split_once('\'') {
        Some((m, r)) => (m.trim().parse::<f64>().ok()?, r),
        None => (0.0, rest),
    };
    let seconds = match rest.trim().strip_suffix('"') {
        Some(s) => s.trim().parse::<f64>().ok()?,
        None if rest.trim().is_empty() => 0.0,
        None => return None,
    };
    if minutes >= 60.0 || seconds >= 60.0 || minutes < 0.0 || seconds < 0.0 {
        return None;
    }
    Some(sign * (degrees + minutes / 60.0 + seconds / 3600.0))
}

/// `value` in the report's scientific style with `decimals` mantissa places and a signed,
/// unpadded exponent: `9.98815E-1`, `-1.78666E-5`, `8.9684E+1`, `5.47776E+0`.
pub fn scientific(value: f64, decimals: usize) -> String {
    let text = format!("{:.*E}", decimals, value);
    match text.split_once('E') {
        Some((mantissa, exponent)) if !exponent.starts_with('-') => {
            format!("{mantissa}E+{exponent}")
        }
        _ => text,
    }
}

/// A vector as the report prints `B^or`: `(21.089, 11.377, -4.858)`.
pub fn vector(v: &Vector3<f64>, decimals: usize) -> String {
    format!(
        "({}, {}, {})",
        fixed(v.x, decimals),
        fixed(v.y, decimals),
        fixed(v.z, decimals)
    )
}

/// The rows of a matrix in [`signed_fixed`] style with six places, separated by two spaces,
/// one row per line.
pub fn matrix_rows(m: &Matrix3<f64>) -> [String; 3] {
    [0, 1, 2].map(|r| {
        (0..3)
            .map(|c| signed_fixed(m[(r, c)], 6))
            .collect::<Vec<_>>()
            .join("  ")
    })
}

/// `value` with `decimals` decimals as the report prints it, unless that would print a
/// non-zero value as zero: then in scientific notation, so a tiny uncertainty stays visible.
pub fn precise(value: f64, decimals: usize) -> String {
    let limit = 0.5 * 10f64.powi(-(decimals as i32));
    if value != 0.0 && value.abs() < limit {
        scientific(value, 2)
    } else {
        fixed(value, decimals)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tiny_value_is_not_printed_as_zero() {
        assert_eq!(precise(0.000280, 6), "0.000280");
        assert_eq!(precise(0.0, 6), "0.000000");
        assert_eq!(precise(1.3e-8, 6), "1.30E-8");
    }

    #[test]
    fn matrix_elements_print_like_the_report() {
        assert_eq!(signed_fixed(0.997848, 6), "+0.997848");
        assert_eq!(signed_fixed(-0.013611, 6), "-0.013611");
        assert_eq!(signed_fixed(0.0, 6), "+0.000000");
        assert_eq!(signed_fixed(-0.0, 6), "+0.000000");
        assert_eq!(signed_fixed(-1e-9, 6), "+0.000000");
        assert_eq!(signed_fixed(1.000015, 6), "+1.000015");
    }

    #[test]
    fn plain_numbers_print_like_the_report() {
        assert_eq!(fixed(21.089, 3), "21.089");
        assert_eq!(fixed(-4.858, 3), "-4.858");
        assert_eq!(fixed(0.0596, 3), "0.060");
        assert_eq!(fixed(-0.0004, 3), "0.000");
        assert_eq!(fixed(16.6, 1), "16.6");
        assert_eq!(fixed(10.00006, 4), "10.0001");
        assert_eq!(
            vector(&Vector3::new(21.089, 11.377, -4.858), 3),
            "(21.089, 11.377, -4.858)"
        );
    }

    #[test]
    fn angles_print_like_the_report() {
        let deg = |d: f64, m: f64, s: f64| d + m / 60.0 + s / 3600.0;
        assert_eq!(dms(deg(89.0, 41.0, 1.0)), "+89°41'1\"");
        assert_eq!(dms(deg(90.0, 7.0, 4.0)), "+90°7'4\"");
        assert_eq!(dms(deg(0.0, 33.0, 16.0)), "+0°33'16\"");
        assert_eq!(dms(deg(1.0, 43.0, 42.0)), "+1°43'42\"");
        assert_eq!(dms(-deg(0.0, 11.0, 52.0)), "-0°11'52\"");
        // 59.6" rounds up into the next minute, never to 60".
        assert_eq!(dms(deg(89.0, 40.0, 59.6)), "+89°41'0\"");
        assert_eq!(dms(-0.0001), "+0°0'0\"");
    }

    #[test]
    fn printed_angles_parse_back() {
        for text in [
            "+89°41'1\"",
            "+90°7'4\"",
            "+0°33'16\"",
            "-0°11'52\"",
            "+89°22'42\"",
        ] {
            assert_eq!(dms(parse_dms(text).unwrap()), text);
        }
        assert_eq!(parse_dms("45°"), Some(45.0));
        assert_eq!(parse_dms("+1°61'0\""), None);
        assert_eq!(parse_dms("abc"), None);
    }

    #[test]
    fn coefficients_print_like_the_report() {
        assert_eq!(scientific(0.998815, 5), "9.98815E-1");
        assert_eq!(scientific(-1.78666e-5, 5), "-1.78666E-5");
        assert_eq!(scientific(89.684, 4), "8.9684E+1");
        assert_eq!(scientific(22.20, 3), "2.220E+1");
        assert_eq!(scientific(-4.415, 3), "-4.415E+0");
        assert_eq!(scientific(5.47776, 5), "5.47776E+0");
        assert_eq!(scientific(-3.514e-4, 3), "-3.514E-4");
    }
}
