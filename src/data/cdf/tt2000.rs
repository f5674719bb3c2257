//! `CDF_TIME_TT2000`: nanoseconds of Terrestrial Time since J2000 (2000-01-01T12:00:00 TT),
//! leap seconds counted, from UTC. TT = TAI + 32.184 s and TAI = UTC + ΔAT, so a UTC instant
//! `u` (seconds since 1970 without leap seconds) is `u − u(J2000) + ΔAT(u) − 32 s` after
//! J2000, with J2000 at 2000-01-01T11:58:55.816 UTC.

use crate::data::time::days_from_civil;

/// TAI − UTC from each date on (IERS Bulletin C; none added since 2017-01-01, the last entry
/// the CDF library's table has).
const LEAP_SECONDS: [((i64, i64, i64), i64); 28] = [
    ((1972, 1, 1), 10),
    ((1972, 7, 1), 11),
    ((1973, 1, 1), 12),
    ((1974, 1, 1), 13),
    ((1975, 1, 1), 14),
    ((1976, 1, 1), 15),
    ((1977, 1, 1), 16),
    ((1978, 1, 1), 17),
    ((1979, 1, 1), 18),
    ((1980, 1, 1), 19),
    ((1981, 7, 1), 20),
    ((1982, 7, 1), 21),
    ((1983, 7, 1), 22),
    ((1985, 7, 1), 23),
    ((1988, 1, 1), 24),
    ((1990, 1, 1), 25),
    ((1991, 1, 1), 26),
    ((1992, 7, 1), 27),
    ((1993, 7, 1), 28),
    ((1994, 7, 1), 29),
    ((1996, 1, 1), 30),
    ((1997, 7, 1), 31),
    ((1999, 1, 1), 32),
    ((2006, 1, 1), 33),
    ((2009, 1, 1), 34),
    ((2012, 7, 1), 35),
    ((2015, 7, 1), 36),
    ((2017, 1, 1), 37),
];

/// The fill value ISTP gives TT2000 (−2⁶³), and the format's pad value for it.
pub const FILL: i64 = i64::MIN;

/// TAI − UTC at `unix_s` \[s\], or `None` before 1972, when UTC had no whole-second steps.
fn tai_minus_utc_s(unix_s: i64) -> Option<i64> {
    LEAP_SECONDS
        .iter()
        .rev()
        .find(|((y, m, d), _)| unix_s >= days_from_civil(*y, *m, *d) * 86_400)
        .map(|(_, dat)| *dat)
}

/// The TT2000 value of the UTC instant `unix_s` + `nanos` ns (seconds since 1970 without leap
/// seconds), or `None` before 1972 or beyond TT2000's range.
pub fn from_unix(unix_s: i64, nanos: i64) -> Option<i64> {
    // J2000 is 2000-01-01T11:58:55.816 UTC = 946 727 935.816 s after 1970.
    let dat = tai_minus_utc_s(unix_s)?;
    let seconds = unix_s.checked_sub(946_727_935)?.checked_add(dat - 32)?;
    seconds
        .checked_mul(1_000_000_000)?
        .checked_sub(816_000_000)?
        .checked_add(nanos)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::time::parse_utc;

    fn tt2000(text: &str) -> i64 {
        let (s, ns) = parse_utc(text).unwrap();
        from_unix(s, ns).unwrap()
    }

    #[test]
    fn known_values_of_the_cdf_library() {
        // The CDF library's own documented values: 2000-01-01T12:00:00 UTC is 64.184 s
        // after J2000, and J2000 itself is 11:58:55.816 UTC.
        assert_eq!(tt2000("2000-01-01T12:00:00Z"), 64_184_000_000);
        assert_eq!(tt2000("2000-01-01T11:58:55.816Z"), 0);
        // A leap second falls between these: 2017-01-01 is 37 − 36 s further on than the
        // civil seconds say.
        let before = tt2000("2016-12-31T23:59:59Z");
        let after = tt2000("2017-01-01T00:00:00Z");
        assert_eq!(after - before, 2_000_000_000);
        assert!(from_unix(0, 0).is_none(), "1970 is before leap seconds");
    }
}
