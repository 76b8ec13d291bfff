//! The number formats of sfc-tune's text reports, HTML reports, SVG figures and exports, in
//! one place so that every output writes a number the same way.

/// Fixed-point with `decimals` decimals for 0 and magnitudes in [1e-3, 1e6), else the
/// exponent form with `decimals` decimals (`12.345600`, `1.234560e-5`; NaN is `NaN`,
/// infinities `inf`/`-inf`). The format of the `check` text report (6 decimals).
pub fn general(x: f64, decimals: usize) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!("{x:.decimals$}")
    } else {
        format!("{x:.decimals$e}")
    }
}

/// [`general`] with the trailing zeros of the fixed-point form (and a bare trailing point)
/// removed: `12.3456` with 4 decimals of 12.34560, `2` of 2.0000. The format of the HTML
/// report (4 decimals).
pub fn general_trimmed(x: f64, decimals: usize) -> String {
    let s = general(x, decimals);
    if s.contains('.') && !s.contains('e') {
        trim_zeros(&s).to_string()
    } else {
        s
    }
}

/// `x` with `digits` significant digits (at least 1), trailing zeros dropped; the exponent
/// form outside [1e-3, 1e6): `-149.9` for -149.91449746532504 with 4 digits, `0.5877` for
/// 0.58771, `1.235e-5`, `0` for zero. The format of figure legends and of the words the
/// tuner prints, where a reader wants the digits that mean something.
pub fn significant(x: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if x == 0.0 || !x.is_finite() {
        return general_trimmed(x, 0);
    }
    let e = x.abs().log10().floor() as i64;
    if (-3..6).contains(&e) {
        let decimals = (digits as i64 - 1 - e).max(0) as usize;
        let s = format!("{x:.decimals$}");
        // Rounding can carry into a new digit (999.96 -> 1000.0): still at most `digits`.
        trim_zeros(&s).to_string()
    } else {
        let s = format!("{:.*e}", digits - 1, x);
        match s.split_once('e') {
            Some((m, exp)) => format!("{}e{exp}", trim_zeros(m)),
            None => s,
        }
    }
}

/// `s` without trailing zeros after a decimal point, and without the point if nothing
/// follows it: `1.2500` gives `1.25`, `3.000` gives `3`; a string without a point is returned
/// unchanged.
pub fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// The shortest form that reads back as the same `f64`, always with a decimal point or an
/// exponent (`15.0`, `6.518`, `1e-7`); `-0.0` is written `0.0`. Accepted by C, fuzzylite and
/// MATLAB alike: the format of the exports.
pub fn shortest(x: f64) -> String {
    let s = format!("{x:?}");
    if s == "-0.0" {
        "0.0".to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_keeps_the_leading_digits() {
        assert_eq!(significant(-149.91449746532504, 4), "-149.9");
        assert_eq!(significant(0.587713, 4), "0.5877");
        assert_eq!(significant(15.0, 4), "15");
        assert_eq!(significant(1234.6, 4), "1235");
        assert_eq!(significant(123456.7, 4), "123457");
        assert_eq!(significant(1.23456e-5, 4), "1.235e-5");
        assert_eq!(significant(2.5e7, 4), "2.5e7");
        assert_eq!(significant(0.0, 4), "0");
        assert_eq!(significant(0.001, 3), "0.001");
    }

    #[test]
    fn general_switches_to_the_exponent_outside_the_range() {
        assert_eq!(general(0.0, 6), "0.000000");
        assert_eq!(general(12.3456, 6), "12.345600");
        assert_eq!(general(-0.001, 2), "-0.00");
        assert_eq!(general(1.5e-5, 6), "1.500000e-5");
        assert_eq!(general(2.0e6, 1), "2.0e6");
        assert_eq!(general(f64::NAN, 6), "NaN");
        assert_eq!(general(f64::INFINITY, 6), "inf");
    }

    #[test]
    fn trimmed_drops_zeros_but_never_digits_of_an_exponent() {
        assert_eq!(general_trimmed(2.0, 4), "2");
        assert_eq!(general_trimmed(0.0, 4), "0");
        assert_eq!(general_trimmed(1.25, 4), "1.25");
        assert_eq!(general_trimmed(120.0, 4), "120");
        assert_eq!(general_trimmed(1.0e-7, 4), "1.0000e-7");
        assert_eq!(general_trimmed(f64::NAN, 4), "NaN");
        assert_eq!(trim_zeros("10"), "10");
        assert_eq!(trim_zeros("-0.50"), "-0.5");
    }

    #[test]
    fn shortest_round_trips_and_has_a_point() {
        assert_eq!(shortest(15.0), "15.0");
        assert_eq!(shortest(6.518), "6.518");
        assert_eq!(shortest(1e-7), "1e-7");
        assert_eq!(shortest(-0.0), "0.0");
        let x = 0.1 + 0.2;
        assert_eq!(shortest(x).parse::<f64>().unwrap(), x);
    }
}
