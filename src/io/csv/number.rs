//! Numbers in experiment CSV fields: exact decimal parsing (correctly rounded, so shortest
//! round-trip files read back bit-exactly) and the per-field error naming file, line and column.

use crate::error::{Error, Result};

/// Parse a decimal number exactly: `[+-]digits[.digits][(e|E)[+-]digits]`. With at most 19
/// significant digits forming a mantissa `m < 2^53` and a decimal exponent `|e| ≤ 22`, the
/// result `m·10^e` (or `m/10^−e`) is one correctly rounded operation on exact operands
/// (Clinger 1990, "How to read floating point numbers accurately", the fast path); anything
/// else (17-digit mantissas, `inf`, `nan`, other syntax) goes to `fast-float2`, which is also
/// correctly rounded. Either way the result is the nearest double, so shortest round-trip
/// files read back bit-exactly.
pub fn parse_number(field: &[u8]) -> Option<f64> {
    const POW10: [f64; 23] = [
        1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17,
        1e18, 1e19, 1e20, 1e21, 1e22,
    ];
    // beyond the exact fast path (more than 15–16 digits, large exponents): the Eisel–Lemire
    // algorithm of `fast-float2` on the bytes (correctly rounded, as `str::parse`, without the
    // UTF-8 check; a unit test holds its grammar to `str::parse`'s)
    let fallback = || fast_float2::parse::<f64, _>(field).ok();
    let len = field.len();
    let mut i = 0;
    let neg = match field.first() {
        Some(b'-') => {
            i = 1;
            true
        }
        Some(b'+') => {
            i = 1;
            false
        }
        _ => false,
    };
    // digits accumulate with wrapping arithmetic; more than 19 of them go to the fallback
    let mut m: u64 = 0;
    let int_start = i;
    digit_run(field, &mut i, &mut m);
    let int_digits = i - int_start;
    let mut frac_digits = 0;
    if i < len && field[i] == b'.' {
        i += 1;
        let frac_start = i;
        digit_run(field, &mut i, &mut m);
        frac_digits = i - frac_start;
    }
    let digits = int_digits + frac_digits;
    if digits == 0 || digits > 19 {
        return fallback();
    }
    let mut exp10 = -(frac_digits as i32);
    if i < len && (field[i] | 0x20) == b'e' {
        i += 1;
        let eneg = match field.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let start = i;
        let mut e: i32 = 0;
        while i < len && field[i].is_ascii_digit() && i - start < 6 {
            e = e * 10 + i32::from(field[i] - b'0');
            i += 1;
        }
        if i == start {
            return fallback();
        }
        exp10 += if eneg { -e } else { e };
    }
    if i != len || m >= (1u64 << 53) || exp10.unsigned_abs() > 22 {
        return fallback();
    }
    let v = m as f64;
    let v = if exp10 >= 0 { v * POW10[exp10 as usize] } else { v / POW10[(-exp10) as usize] };
    Some(if neg { -v } else { v })
}

/// Append the run of decimal digits at `field[*i..]` to `m` (wrapping; callers bound the
/// count), eight at a time where possible (Lemire, "Quickly parsing eight digits", 2018).
#[inline]
fn digit_run(field: &[u8], i: &mut usize, m: &mut u64) {
    while *i + 8 <= field.len() {
        let v = u64::from_le_bytes(field[*i..*i + 8].try_into().expect("8 bytes"));
        // all eight bytes are ASCII digits
        let digits = ((v & 0xF0F0_F0F0_F0F0_F0F0)
            | (((v.wrapping_add(0x0606_0606_0606_0606)) & 0xF0F0_F0F0_F0F0_F0F0) >> 4))
            == 0x3333_3333_3333_3333;
        if !digits {
            break;
        }
        let mut x = v - 0x3030_3030_3030_3030;
        x = x.wrapping_mul(10) + (x >> 8);
        let eight = (((x & 0x0000_00FF_0000_00FF).wrapping_mul(100 + (1_000_000 << 32)))
            .wrapping_add(((x >> 16) & 0x0000_00FF_0000_00FF).wrapping_mul(1 + (10_000 << 32))))
            >> 32;
        *m = m.wrapping_mul(100_000_000).wrapping_add(eight);
        *i += 8;
    }
    while *i < field.len() && field[*i].is_ascii_digit() {
        *m = m.wrapping_mul(10).wrapping_add(u64::from(field[*i] - b'0'));
        *i += 1;
    }
}

/// Trim blanks and one pair of surrounding double quotes.
pub fn clean(field: &[u8]) -> &[u8] {
    let mut f = field.trim_ascii();
    if f.len() >= 2 && f[0] == b'"' && f[f.len() - 1] == b'"' {
        f = f[1..f.len() - 1].trim_ascii();
    }
    f
}

/// [`parse_number`] of a field written with a decimal comma (`1,5`) when `decimal_comma`: the
/// comma read as the point (in a stack buffer for fields of up to 64 bytes).
pub fn parse_field(field: &[u8], decimal_comma: bool) -> Option<f64> {
    if !decimal_comma || !field.contains(&b',') {
        return parse_number(field);
    }
    let mut stack = [0u8; 64];
    let mut heap = Vec::new();
    let buf: &mut [u8] = if field.len() <= stack.len() {
        &mut stack[..field.len()]
    } else {
        heap.resize(field.len(), 0);
        &mut heap
    };
    for (d, &b) in buf.iter_mut().zip(field) {
        *d = if b == b',' { b'.' } else { b };
    }
    parse_number(buf)
}

/// The number in `field` (blanks and one pair of quotes trimmed), or the error naming the
/// file, line and column.
pub fn number(file: &str, line: u64, column: &str, field: &[u8], decimal_comma: bool) -> Result<f64> {
    let f = clean(field);
    match parse_field(f, decimal_comma) {
        Some(v) => match crate::limits::sample_fault(v) {
            None => Ok(v),
            Some(_) if v.is_finite() => Err(Error::data(format!(
                "{file}: line {line}, column '{column}': {}",
                crate::limits::sample_fault(v).unwrap_or_default()
            ))),
            Some(_) => Err(Error::data(format!(
                "{file}: line {line}, column '{column}': {} is not a finite number",
                crate::io::names::clip(&String::from_utf8_lossy(f))
            ))),
        },
        None => {
            let (hint, field) = if f.contains(&b';') || f.contains(&b'\t') {
                (" (fields separated by ';' or a tab? say so)", Some("csv_separator"))
            } else if !decimal_comma && f.contains(&b',') {
                (" (a decimal comma? say so)", Some("decimal_comma"))
            } else {
                ("", None)
            };
            let e = Error::data(format!(
                "{file}: line {line}, column '{column}': '{}' is not a number{hint}",
                crate::io::names::clip(&String::from_utf8_lossy(f))
            ));
            Err(match field {
                Some(k) => e.with_field(k),
                None => e,
            })
        }
    }
}
