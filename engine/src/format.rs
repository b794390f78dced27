//! Numbers for people: probabilities with four significant digits, bounds without trailing
//! zeros. Every report and message of the engine formats numbers through these two.

/// Formats a probability compactly: 4 significant digits, scientific below 1e-3.
pub fn fmt_probability(p: f64) -> String {
    if p == 0.0 {
        return "0".to_string();
    }
    if p.abs() >= 1e-3 && p.abs() < 1e4 {
        // Four significant digits below 1, as the exponent form below gives (0.004816, not
        // 0.0048); four decimals from 1 up (sums of probabilities such as the coverage).
        let decimals = (3 - p.abs().log10().floor() as i32).max(4) as usize;
        let s = format!("{p:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.')
        } else {
            &s
        };
        return s.to_string();
    }
    let s = format!("{p:.3e}");
    match s.split_once('e') {
        Some((mantissa, exp)) => {
            let m = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{m}e{exp}")
        }
        None => s,
    }
}

/// Formats a bound: integers without a fraction, others with up to six decimals (trailing zeros
/// dropped).
pub fn fmt_number(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e15 {
        return format!("{}", x as i64);
    }
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// Formats a time (or any measured quantity): whole numbers as they are, others with four
/// significant digits ("0.6667", "1.333", "10.67"), so that `k·dt` reads as a time, not as
/// a rounding residue.
pub fn fmt_time(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e15 {
        return format!("{}", x as i64);
    }
    if x.abs() < 1e-3 || x.abs() >= 1e15 {
        return fmt_probability(x);
    }
    let decimals = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        &s
    };
    s.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probabilities_print_compactly() {
        assert_eq!(fmt_probability(0.5), "0.5");
        assert_eq!(fmt_probability(2e-7), "2e-7");
        assert_eq!(fmt_probability(1.0 / 3.0 * 1e-7), "3.333e-8");
        assert_eq!(fmt_probability(1.0), "1");
        // Four significant digits across the fixed-point range too.
        assert_eq!(fmt_probability(0.004816), "0.004816");
        assert_eq!(fmt_probability(0.485381), "0.4854");
        assert_eq!(fmt_probability(0.0012346), "0.001235");
        assert_eq!(fmt_probability(0.99996), "1");
        assert_eq!(fmt_probability(12.5), "12.5");
        assert_eq!(fmt_probability(22.02384), "22.0238");
        assert_eq!(fmt_probability(0.0), "0");
        assert_eq!(fmt_number(-5.0), "-5");
        assert_eq!(fmt_number(std::f64::consts::PI / 3.0), "1.047198");
        assert_eq!(fmt_time(2.0 / 3.0), "0.6667");
        assert_eq!(fmt_time(4.0 / 3.0), "1.333");
        assert_eq!(fmt_time(32.0 / 3.0), "10.67");
        assert_eq!(fmt_time(60.0), "60");
        assert_eq!(fmt_time(1000.0 / 6.0), "166.7");
        assert_eq!(fmt_time(0.5), "0.5");
    }
}
