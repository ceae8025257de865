//! Magnitudes in decibels: the one conversion every Nichols chart, bound and report uses.

/// `20 log10(x)`: a linear magnitude in dB.
#[inline]
pub fn db(x: f64) -> f64 {
    20.0 * x.log10()
}

/// `10^(db / 20)`: the linear magnitude of a value in dB (inverse of [`db`]).
#[inline]
pub fn from_db(db: f64) -> f64 {
    10f64.powf(db / 20.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn db_and_its_inverse() {
        assert_eq!(db(10.0), 20.0);
        assert_eq!(db(1.0), 0.0);
        assert_eq!(from_db(-40.0), 0.01);
        assert!((from_db(db(1.2345)) - 1.2345).abs() < 1e-15);
        assert_eq!(db(0.0), f64::NEG_INFINITY);
    }
}
