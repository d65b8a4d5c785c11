//! Numbers for people: a fixed count of significant digits, positional for
//! ordinary magnitudes and scientific for extreme ones, so a message never
//! prints hundreds of zeros (`1e-300`, not `0.000…0001`).

/// `x` to `digits` significant digits (at least 1), like C's `%g`:
/// positional when the decimal exponent e of the rounded value is in
/// -5 < e < `digits`, scientific (`3.49096e-17`) otherwise; trailing zeros
/// of the fraction are dropped. Non-finite values print as `NaN`, `inf`
/// and `-inf`.
pub fn sig(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".to_string();
    }
    let d = digits.max(1);
    let sci = format!("{:.*e}", d - 1, x);
    let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    if exp > -5 && exp < d as i32 {
        let decimals = (d as i32 - 1 - exp).max(0) as usize;
        trim_fraction(&format!("{x:.decimals$}")).to_string()
    } else {
        format!("{}e{exp}", trim_fraction(mantissa))
    }
}

/// The shortest text that reads back as exactly `x`, scientific for
/// extreme magnitudes (`1e-300`, `0.4466`, `1e20`): for echoing a value a
/// user gave.
pub fn exact(x: f64) -> String {
    let s = format!("{x:?}");
    s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
}

/// `s` without trailing zeros after a decimal point (and without the point
/// if nothing follows it).
fn trim_fraction(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits_positional_and_scientific() {
        assert_eq!(sig(1e-300, 6), "1e-300");
        assert_eq!(sig(3.4909590835607456e-17, 6), "3.49096e-17");
        assert_eq!(sig(7.0, 12), "7");
        assert_eq!(sig(0.16300163001630014, 6), "0.163002");
        assert_eq!(sig(79_832_919_681.106_96, 12), "79832919681.1");
        assert_eq!(sig(-0.00012345, 3), "-0.000123");
        assert_eq!(sig(0.000012345, 3), "1.23e-5");
        assert_eq!(sig(123456.0, 3), "1.23e5");
        // Rounding that carries into the next decade.
        assert_eq!(sig(9.99996, 5), "10");
        assert_eq!(sig(99999.6, 5), "1e5");
        assert_eq!(sig(0.0, 4), "0");
        assert_eq!(sig(f64::NAN, 4), "NaN");
        assert_eq!(sig(f64::NEG_INFINITY, 4), "-inf");
    }

    #[test]
    fn exact_reads_back_bit_for_bit() {
        for x in [1e-300, 0.4466, 1e20, -2.5, 7.0, 0.1 + 0.2, 5e-324, f64::MAX] {
            let s = exact(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
            assert!(s.len() <= 24, "{s}");
        }
        assert_eq!(exact(7.0), "7");
        assert_eq!(exact(1e-300), "1e-300");
    }
}
