//! Exact numbers: every constant of a problem, a plan, a trace or a certificate is a
//! [`BigRational`](num_rational::BigRational), parsed straight from its text and printed canonically.
//!
//! Accepted text forms (docs/DESIGN.md §4): integers (`-3`, `+7`), decimals with an optional
//! exponent (`0.125`, `1.6e-7`, `.5`, `2.`), and fractions of such numbers (`1/8`,
//! `-3/0.5`). Underscores between digits are allowed as in TOML (`1_000`).
//! Printing is canonical: `"n"` for integers, `"p/q"` (lowest terms, `q > 0`) otherwise.

use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, Signed, Zero};
use thiserror::Error;

/// The exact number type used everywhere.
pub type Rat = num_rational::BigRational;

/// Why a text is not an exact number.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum RationalError {
    /// The text is empty (after trimming white space).
    #[error("expected a number, found an empty string")]
    Empty,
    /// The text is not of one of the accepted forms.
    #[error("expected a number (integer, decimal such as 0.125 or 1.6e-7, or fraction such as 1/8), found `{0}`")]
    Malformed(String),
    /// A fraction with a zero denominator.
    #[error("division by zero in `{0}`")]
    ZeroDenominator(String),
    /// An exponent too large to be meant (|e| > 1000).
    #[error("exponent out of range in `{0}` (at most 1000 in absolute value)")]
    ExponentRange(String),
    /// A number whose numerator or denominator needs more than [`MAX_BITS`] bits.
    #[error("`{0}` is too large a number (at most {MAX_BITS} bits in numerator and denominator)")]
    TooLarge(String),
    /// `inf` and `nan` are not numbers here.
    #[error("`{0}` is not a finite number")]
    NotFinite(String),
}

/// Largest exponent accepted in a decimal's `e` part; guards against `1e999999999`.
const MAX_EXPONENT: i64 = 1_000;

/// Largest numerator or denominator of a number read from text, in bits (`1e±1000` has
/// 3,322). Exact arithmetic on larger numbers gets slow (num-bigint's gcd is quadratic:
/// about 10 ms per operation at 33,000 bits), and fuzzing found inputs that multiply
/// such costs.
pub const MAX_BITS: u64 = 4096;

/// Parses an exact rational from text (see the module docs for the forms).
pub fn parse_rational(text: &str) -> Result<Rat, RationalError> {
    let t = text.trim();
    if t.is_empty() {
        return Err(RationalError::Empty);
    }
    let lower = t.to_ascii_lowercase();
    let bare = lower.trim_start_matches(['+', '-']);
    if bare == "inf" || bare == "nan" || bare == "infinity" {
        return Err(RationalError::NotFinite(t.to_string()));
    }
    if t.len() > 3 * MAX_BITS as usize {
        return Err(RationalError::TooLarge(format!("{}…", head(t))));
    }
    let v = match t.split_once('/') {
        Some((num, den)) => {
            let n = parse_decimal(num.trim(), t)?;
            let d = parse_decimal(den.trim(), t)?;
            if d.is_zero() {
                return Err(RationalError::ZeroDenominator(t.to_string()));
            }
            n / d
        }
        None => parse_decimal(t, t)?,
    };
    if v.numer().bits() > MAX_BITS || v.denom().bits() > MAX_BITS {
        return Err(RationalError::TooLarge(if t.len() > 40 {
            format!("{}…", head(t))
        } else {
            t.to_string()
        }));
    }
    Ok(v)
}

/// The first 20 characters of `t` (for messages about huge numbers).
fn head(t: &str) -> String {
    t.chars().take(20).collect()
}

/// Parses `[+-]digits[.digits][e[+-]digits]` exactly.
fn parse_decimal(s: &str, whole: &str) -> Result<Rat, RationalError> {
    let bad = || RationalError::Malformed(whole.to_string());
    let (neg, rest) = match s.as_bytes().first() {
        Some(b'-') => (true, &s[1..]),
        Some(b'+') => (false, &s[1..]),
        _ => (false, s),
    };
    let (mantissa, exponent) = match rest.find(['e', 'E']) {
        Some(i) => (&rest[..i], Some(&rest[i + 1..])),
        None => (rest, None),
    };
    let (int_part, frac_part) = match mantissa.split_once('.') {
        Some((a, b)) => (a, b),
        None => (mantissa, ""),
    };
    let int_digits = digits(int_part).ok_or_else(bad)?;
    let frac_digits = digits(frac_part).ok_or_else(bad)?;
    if int_digits.is_empty() && frac_digits.is_empty() {
        return Err(bad());
    }
    let mut exp: i64 = 0;
    if let Some(e) = exponent {
        let (eneg, edigits) = match e.as_bytes().first() {
            Some(b'-') => (true, &e[1..]),
            Some(b'+') => (false, &e[1..]),
            _ => (false, e),
        };
        let ed = digits(edigits).ok_or_else(bad)?;
        if ed.is_empty() {
            return Err(bad());
        }
        let v: i64 = ed
            .parse::<i64>()
            .ok()
            .filter(|v| *v <= MAX_EXPONENT)
            .ok_or_else(|| RationalError::ExponentRange(whole.to_string()))?;
        exp = if eneg { -v } else { v };
    }
    let all = format!("{int_digits}{frac_digits}");
    let mut n: BigInt = if all.is_empty() {
        BigInt::zero()
    } else {
        all.parse().map_err(|_| bad())?
    };
    if neg {
        n = -n;
    }
    let scale = exp - frac_digits.len() as i64;
    let ten = BigInt::from(10u32);
    let value = if scale >= 0 {
        Rat::from_integer(n * num_traits::pow(ten, scale as usize))
    } else {
        Rat::new(n, num_traits::pow(ten, (-scale) as usize))
    };
    Ok(value)
}

/// The digits of `s` with TOML-style underscores removed, or `None` when `s` holds
/// anything but ASCII digits and single underscores between digits.
fn digits(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = String::with_capacity(s.len());
    for (i, &b) in bytes.iter().enumerate() {
        match b {
            b'0'..=b'9' => out.push(b as char),
            b'_' if i > 0
                && i + 1 < bytes.len()
                && bytes[i - 1].is_ascii_digit()
                && bytes[i + 1].is_ascii_digit() => {}
            _ => return None,
        }
    }
    Some(out)
}

/// Canonical text of a rational: `"n"` or `"p/q"` in lowest terms with `q > 0`.
pub fn format_rational(r: &Rat) -> String {
    if r.denom().is_one() {
        r.numer().to_string()
    } else {
        format!("{}/{}", r.numer(), r.denom())
    }
}

/// A short decimal rendering for humans (never used for decisions): `digits` places.
pub fn approx_decimal(r: &Rat, digits: usize) -> String {
    let neg = r.is_negative();
    let a = r.abs();
    let scale = num_traits::pow(BigInt::from(10u32), digits);
    let scaled = (a * Rat::from_integer(scale.clone())).round().to_integer();
    let (q, rem) = scaled.div_rem(&scale);
    let sign = if neg && !(q.is_zero() && rem.is_zero()) {
        "-"
    } else {
        ""
    };
    if digits == 0 {
        format!("{sign}{q}")
    } else {
        format!("{sign}{q}.{:0>width$}", rem.to_string(), width = digits)
    }
}

/// An amount for a sentence (how far a bound is left, a robustness): exact, followed when
/// that is long by its decimal, in scientific notation when it is tiny so that rounding
/// noise reads as such: `3/1250000000000000 (≈ 2.4e-15)`, `-443/800 (≈ -0.553750)`.
pub fn amount_text(r: &Rat) -> String {
    let exact = format_rational(r);
    if exact.len() <= 8 {
        exact
    } else if r.abs() < Rat::new(BigInt::one(), BigInt::from(1000u32)) {
        format!("{exact} (≈ {:.1e})", to_f64(r))
    } else {
        format!("{exact} (≈ {})", approx_decimal(r, 6))
    }
}

/// The longest exact text (`p/q`) human output shows as it is; a longer rational is shown
/// by its decimal approximation first ([`human_rational`]).
pub const HUMAN_EXACT_CHARS: usize = 40;

/// A rational for humans (never used for decisions): `p/q (≈ 0.123457)` when its exact
/// text is at most [`HUMAN_EXACT_CHARS`] long; else the decimal approximation first and the
/// exact value abbreviated, `≈ 3.141593e0 (exact: 314159…793238/100000…000000, 412
/// digits)` — the full value is in the machine output (`--json`, the certificate).
pub fn human_rational(r: &Rat) -> String {
    let exact = format_rational(r);
    if exact.len() <= HUMAN_EXACT_CHARS {
        return format!("{exact} (≈ {})", approx_decimal(r, 6));
    }
    let cut = |d: String| {
        let digits = d.trim_start_matches('-');
        if digits.len() <= 15 {
            d
        } else {
            let sign = if d.starts_with('-') { "-" } else { "" };
            format!("{sign}{}…{}", &digits[..6], &digits[digits.len() - 6..])
        }
    };
    let n = r.numer().abs().to_string().len()
        + if r.denom().is_one() {
            0
        } else {
            r.denom().to_string().len()
        };
    let shown = if r.denom().is_one() {
        cut(r.numer().to_string())
    } else {
        format!(
            "{}/{}",
            cut(r.numer().to_string()),
            cut(r.denom().to_string())
        )
    };
    format!("≈ {} (exact: {shown}, {n} digits)", scientific(r, 7))
}

/// [`human_rational`] of a rational's text (`"p/q"`); text that is not one (`inf`) as it is.
pub fn human_text(text: &str) -> String {
    match parse_rational(text) {
        Ok(r) => human_rational(&r),
        Err(_) => text.to_string(),
    }
}

/// `r` in scientific notation with `sig` significant digits, computed exactly
/// (`1.234568e-300` is no `f64`).
pub fn scientific(r: &Rat, sig: usize) -> String {
    if r.is_zero() {
        return "0".into();
    }
    let sig = sig.max(1);
    let a = r.abs();
    let pow10 = |k: i64| -> Rat {
        let p = num_traits::pow(BigInt::from(10u32), k.unsigned_abs() as usize);
        if k >= 0 {
            Rat::from_integer(p)
        } else {
            Rat::new(BigInt::one(), p)
        }
    };
    let mut e = a.numer().to_string().len() as i64 - a.denom().to_string().len() as i64;
    while a < pow10(e) {
        e -= 1;
    }
    while a >= pow10(e + 1) {
        e += 1;
    }
    let mut m = (&a / pow10(e) * pow10(sig as i64 - 1)).round().to_integer();
    if m.to_string().len() > sig {
        m /= BigInt::from(10u32);
        e += 1;
    }
    let digits = m.to_string();
    let sign = if r.is_negative() { "-" } else { "" };
    if sig == 1 {
        format!("{sign}{digits}e{e}")
    } else {
        format!("{sign}{}.{}e{e}", &digits[..1], &digits[1..])
    }
}

/// The simplest rational (least denominator, then least magnitude) within `tol` of `x`:
/// the Stern–Brocot search of `[x − tol, x + tol]` by continued fractions. What
/// `check --snap` puts in place of a floating-point solver's numbers.
pub fn simplest_within(x: &Rat, tol: &Rat) -> Rat {
    let tol = tol.abs();
    simplest_between(&(x - &tol), &(x + &tol))
}

/// The simplest rational in the closed interval `[lo, hi]` (`lo ≤ hi`).
fn simplest_between(lo: &Rat, hi: &Rat) -> Rat {
    if !lo.is_positive() && !hi.is_negative() {
        return Rat::zero();
    }
    if hi.is_negative() {
        return -simplest_between(&-hi, &-lo);
    }
    // 0 < lo ≤ hi; the continued fraction's terms, one per loop, then folded back
    let (mut lo, mut hi) = (lo.clone(), hi.clone());
    let mut terms: Vec<Rat> = Vec::new();
    let last = loop {
        let fl = lo.floor();
        if fl == lo {
            break lo;
        }
        let next = &fl + Rat::one();
        if next <= hi {
            break next;
        }
        // fl < lo ≤ hi < fl + 1: the rest is 1 / (simplest in [1/(hi − fl), 1/(lo − fl)])
        terms.push(fl.clone());
        let (a, b) = ((&hi - &fl).recip(), (&lo - &fl).recip());
        (lo, hi) = (a, b);
    };
    terms.into_iter().rev().fold(last, |acc, t| t + acc.recip())
}

/// The exact rational value of a finite `f64` (every finite double is a dyadic rational).
/// Returns `None` for NaN and infinities. Used to read floating-point solver output
/// *as a candidate*: the value is then judged exactly.
pub fn rational_from_f64(x: f64) -> Option<Rat> {
    Rat::from_float(x)
}

/// The nearest `f64` (for handing a model to a floating-point solver, or for drawing;
/// never for a verdict). Values beyond `f64`'s range become ±∞.
pub fn to_f64(r: &Rat) -> f64 {
    use num_traits::ToPrimitive;
    r.to_f64().unwrap_or(if r.is_negative() {
        f64::NEG_INFINITY
    } else {
        f64::INFINITY
    })
}

/// Builds `n/d` from machine integers (test and table convenience).
pub fn rat(n: i64, d: i64) -> Rat {
    Rat::new(BigInt::from(n), BigInt::from(d))
}

/// Builds the integer `n` as a rational.
pub fn int(n: i64) -> Rat {
    Rat::from_integer(BigInt::from(n))
}

/// Reads a Z3 real numeral as printed (`3.0`, `(- 3.0)`, `(/ 1.0 3.0)`,
/// `(- (/ 1.0 3.0))`, `(/ (- 1.0) 3.0)`), exactly and without size limits.
/// `None` for anything else (e.g. an algebraic number `(root-obj …)`).
pub fn numeral(text: &str) -> Option<Rat> {
    // the bound reader without its infinitesimal: a numeral has no `epsilon` at all
    if tokens(text).iter().any(|t| t == "epsilon") {
        return None;
    }
    infinitesimal(text).map(|(v, _)| v)
}

/// A printed term's tokens (an S-expression's: parentheses and the words between them).
pub(crate) fn tokens(text: &str) -> Vec<String> {
    text.replace('(', " ( ")
        .replace(')', " ) ")
        .split_whitespace()
        .map(str::to_string)
        .collect()
}

/// Reads a Z3 optimizer's bound as printed (`get_lower`, `get_upper`): a real numeral
/// plus a multiple of the infinitesimal `epsilon` (`(+ (- (/ 79.0 4.0)) (* (/ 99.0 100.0)
/// epsilon))` is `−79/4 + 99/100·ε`), as `(standard part, ε's coefficient)`. An open
/// infimum or supremum (a strict constraint) prints that way. `None` for anything else:
/// an infinite bound (`oo`), a product of two infinitesimals, an algebraic number.
pub fn infinitesimal(text: &str) -> Option<(Rat, Rat)> {
    let toks = tokens(text);
    let mut pos = 0;
    let v = eps_sexpr(&toks, &mut pos, 0)?;
    (pos == toks.len()).then_some(v)
}

/// One S-expression of `toks` from `pos` as `a + b·ε`.
fn eps_sexpr(toks: &[String], pos: &mut usize, depth: usize) -> Option<(Rat, Rat)> {
    if depth > 64 {
        return None;
    }
    let tok = toks.get(*pos)?;
    *pos += 1;
    if tok == "epsilon" {
        return Some((Rat::zero(), Rat::one()));
    }
    if tok != "(" {
        return decimal(tok).map(|v| (v, Rat::zero()));
    }
    let op = toks.get(*pos)?.clone();
    *pos += 1;
    let mut args = Vec::new();
    while toks.get(*pos)? != ")" {
        args.push(eps_sexpr(toks, pos, depth + 1)?);
    }
    *pos += 1;
    let neg = |(a, b): &(Rat, Rat)| (-a.clone(), -b.clone());
    let add = |(a, b): (Rat, Rat), (c, d): &(Rat, Rat)| (a + c, b + d);
    match (op.as_str(), args.as_slice()) {
        ("-", [a]) => Some(neg(a)),
        ("-", [a, rest @ ..]) => Some(rest.iter().fold(a.clone(), |acc, b| add(acc, &neg(b)))),
        ("+", _) => Some(args.iter().fold((Rat::zero(), Rat::zero()), add)),
        ("*", _) => args
            .iter()
            .try_fold((Rat::one(), Rat::zero()), |(a, b), (c, d)| {
                // (a + bε)(c + dε) with bd = 0: no ε² term
                (b.is_zero() || d.is_zero()).then(|| (&a * c, a * d + b * c))
            }),
        ("/", [(a, b), (c, d)]) if d.is_zero() && !c.is_zero() => Some((a / c, b / c)),
        _ => None,
    }
}

fn decimal(tok: &str) -> Option<Rat> {
    if !tok.bytes().all(|b| b.is_ascii_digit() || b == b'.') || tok.is_empty() {
        return None;
    }
    let (int, frac) = tok.split_once('.').unwrap_or((tok, ""));
    let digits = format!("{int}{frac}");
    let n: BigInt = digits.parse().ok()?;
    let d = num_traits::pow(BigInt::from(10u32), frac.len());
    Some(Rat::new(n, d))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_optimizers_bound_is_read_with_its_infinitesimal() {
        let q = |t: &str| parse_rational(t).unwrap();
        let read =
            |t: &str| infinitesimal(t).map(|(a, b)| (format_rational(&a), format_rational(&b)));
        assert_eq!(
            read("(+ (- (/ 79.0 4.0)) (* (/ 99.0 100.0) epsilon))"),
            Some(("-79/4".into(), "99/100".into()))
        );
        assert_eq!(
            read("(- (/ 173.0 5.0))"),
            Some(("-173/5".into(), "0".into()))
        );
        assert_eq!(read("(- 2.0 epsilon)"), Some(("2".into(), "-1".into())));
        assert_eq!(read("(* (- 1.0) epsilon)"), Some(("0".into(), "-1".into())));
        assert_eq!(read("(/ epsilon 2.0)"), Some(("0".into(), "1/2".into())));
        assert_eq!(infinitesimal("(* epsilon epsilon)"), None);
        assert_eq!(infinitesimal("oo"), None);
        assert_eq!(infinitesimal("(* (- 1.0) oo)"), None);
        assert_eq!(infinitesimal("(/ 1.0 epsilon)"), None);
        assert_eq!(infinitesimal("(+ 1.0"), None);
        assert_eq!(infinitesimal("3.0").map(|v| v.0), Some(q("3")));
    }

    #[test]
    fn the_simplest_rational_within_a_tolerance() {
        let q = |t: &str| parse_rational(t).unwrap();
        let snap = |x: &str, tol: &str| format_rational(&simplest_within(&q(x), &q(tol)));
        // a float's rounding of a simple number snaps back to it
        assert_eq!(snap("2.373433333333331", "1e-9"), "71203/30000");
        assert_eq!(snap("3.0000000000000004", "1e-9"), "3");
        assert_eq!(snap("-1.012533333333319", "1e-9"), "-3797/3750");
        assert_eq!(snap("0.000999999999", "1e-9"), "1/1000");
        assert_eq!(snap("0.1", "0"), "1/10");
        assert_eq!(snap("-0.0000001", "1e-6"), "0");
        assert_eq!(snap("3.14159", "0.01"), "22/7");
        assert_eq!(snap("0.33", "0.01"), "1/3");
        // always within the tolerance, and never more complex than the value itself
        for (x, tol) in [
            ("0.123456789", "1e-4"),
            ("-7.25", "1/8"),
            ("1e-20", "1e-30"),
        ] {
            let (v, t) = (q(x), q(tol));
            let s = simplest_within(&v, &t);
            assert!((&s - &v).abs() <= t, "{x} ± {tol}: {s}");
            assert!(s.denom() <= v.denom(), "{x} ± {tol}: {s}");
        }
    }

    #[test]
    fn long_rationals_show_their_decimal_first() {
        assert_eq!(human_rational(&rat(47, 128)), "47/128 (≈ 0.367188)");
        assert_eq!(human_rational(&int(-1)), "-1 (≈ -1.000000)");
        // 1/3 + 10^-300: 301-digit numerator and denominator
        let big = num_traits::pow(BigInt::from(10u32), 300);
        let r = Rat::new(big.clone() + BigInt::from(3u32), BigInt::from(3u32) * big);
        let shown = human_rational(&r);
        assert_eq!(
            shown,
            "≈ 3.333333e-1 (exact: 100000…000003/300000…000000, 602 digits)"
        );
        let tiny = Rat::new(
            BigInt::from(-5i32),
            num_traits::pow(BigInt::from(10u32), 400),
        );
        assert_eq!(scientific(&tiny, 7), "-5.000000e-400");
        assert_eq!(scientific(&rat(99999999, 1), 7), "1.000000e8");
        assert_eq!(human_text("inf"), "inf");
    }

    fn p(s: &str) -> Rat {
        parse_rational(s).unwrap()
    }

    #[test]
    fn integers_decimals_fractions() {
        assert_eq!(p("3"), int(3));
        assert_eq!(p("-3"), int(-3));
        assert_eq!(p("+7"), int(7));
        assert_eq!(p("0.125"), rat(1, 8));
        assert_eq!(p("1.6e-7"), rat(16, 100_000_000));
        assert_eq!(p("1.6E+2"), int(160));
        assert_eq!(p(".5"), rat(1, 2));
        assert_eq!(p("2."), int(2));
        assert_eq!(p("1/8"), rat(1, 8));
        assert_eq!(p("-6/4"), rat(-3, 2));
        assert_eq!(p("1/0.5"), int(2));
        assert_eq!(p("1_000"), int(1000));
        assert_eq!(p(" 0.01 "), rat(1, 100));
        assert_eq!(p("-0.0"), int(0));
    }

    #[test]
    fn huge_values_are_exact() {
        let r = p("123456789012345678901234567890.5");
        assert_eq!(format_rational(&r), "246913578024691357802469135781/2");
        assert_eq!(
            format_rational(&p("1e-30")),
            format!("1/1{}", "0".repeat(30))
        );
    }

    #[test]
    fn rejects_malformed() {
        for s in [
            "", "abc", "1..2", "1e", "e5", "1/", "/2", "--1", "1_", "_1", "1__0", "0x10", "1 2",
        ] {
            assert!(parse_rational(s).is_err(), "{s:?} should be rejected");
        }
        assert!(matches!(
            parse_rational("1/0"),
            Err(RationalError::ZeroDenominator(_))
        ));
        assert!(matches!(
            parse_rational("nan"),
            Err(RationalError::NotFinite(_))
        ));
        assert!(matches!(
            parse_rational("-inf"),
            Err(RationalError::NotFinite(_))
        ));
        assert!(matches!(
            parse_rational("1e99999"),
            Err(RationalError::ExponentRange(_))
        ));
    }

    #[test]
    fn canonical_printing() {
        assert_eq!(format_rational(&rat(2, 4)), "1/2");
        assert_eq!(format_rational(&rat(3, -6)), "-1/2");
        assert_eq!(format_rational(&int(-5)), "-5");
        assert_eq!(format_rational(&int(0)), "0");
        for s in ["1/3", "-7/2", "0", "42", "1/400"] {
            assert_eq!(format_rational(&p(s)), s);
        }
    }

    #[test]
    fn f64_is_read_exactly() {
        assert_eq!(rational_from_f64(0.5), Some(rat(1, 2)));
        let tenth = rational_from_f64(0.1).unwrap();
        assert_ne!(tenth, rat(1, 10), "0.1 as a double is not 1/10");
        assert_eq!(rational_from_f64(f64::NAN), None);
    }

    #[test]
    fn approx_rendering() {
        assert_eq!(approx_decimal(&rat(607, 1600), 4), "0.3794");
        assert_eq!(approx_decimal(&rat(-1, 3), 3), "-0.333");
        assert_eq!(approx_decimal(&rat(-1, 100000), 2), "0.00");
    }
}
