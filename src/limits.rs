//! Documented size limits: a number a user (or a file) gives that would need more memory or
//! time than any real experiment is refused before work starts, with the limit in the
//! message, instead of aborting on an allocation or running for hours.
//!
//! | what | limit | why |
//! | --- | --- | --- |
//! | samples per channel of a designed, simulated or stepped record; samples per period or segment | [`MAX_SAMPLES`] = 2²⁷ (134 217 728; 37 h at 1 kHz) | 1 GiB of `f64` per channel |
//! | frequency points of a model's grid | [`crate::frf::MAX_POINTS`] = 10⁷ | |
//! | lines of a CSV experiment | [`crate::io::csv::MAX_LINE_BYTES`] = 1 MiB | |
//! | a record inside an MCAP chunk | the file size, at least [`crate::io::mcap::DECOMPRESSED_RECORD_LIMIT`] = 64 MiB | |

use crate::error::{Error, Result};

/// The most samples per channel a record, a period or a segment may have: 2²⁷.
pub const MAX_SAMPLES: usize = 1 << 27;

/// Refuse `n` samples (of `what`, set by flag `field`) beyond [`MAX_SAMPLES`].
///
/// # Errors
/// `n` above the limit: a usage error naming `what`, `n` and the limit.
pub fn check_samples(what: &str, n: usize, field: &'static str) -> Result<()> {
    if n > MAX_SAMPLES {
        return Err(Error::usage(format!(
            "{what} of {n} samples exceeds the limit of {MAX_SAMPLES} samples (2^27) per channel"
        ))
        .with_field(field));
    }
    Ok(())
}

/// `a·b` samples, refused beyond [`MAX_SAMPLES`] (no overflow for any `a`, `b`).
///
/// # Errors
/// As [`check_samples`].
pub fn product_samples(what: &str, a: usize, b: usize, field: &'static str) -> Result<usize> {
    let n = a.saturating_mul(b);
    check_samples(what, n, field)?;
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_beyond_the_limit_are_refused_naming_what_and_the_limit() {
        assert!(check_samples("a period", MAX_SAMPLES, "period_samples").is_ok());
        let e = check_samples("a period", MAX_SAMPLES + 1, "period_samples").unwrap_err();
        assert_eq!(
            e.to_string(),
            "a period of 134217729 samples exceeds the limit of 134217728 samples (2^27) per channel"
        );
        assert_eq!(product_samples("a record", 1 << 20, 128, "periods").unwrap(), MAX_SAMPLES);
        assert!(product_samples("a record", usize::MAX, 3, "periods").is_err());
    }
}
