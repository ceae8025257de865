//! XML Schema `xs:double` and `xs:boolean` as text.

/// `xs:double` text that reads back to the same `f64`: the shortest round-trip
/// digits (`1`, not `1.0`; an exponent for very large or small magnitudes), `INF`,
/// `-INF` or `NaN`.
pub fn format_double(x: f64) -> String {
    if x.is_nan() {
        "NaN".to_owned()
    } else if x == f64::INFINITY {
        "INF".to_owned()
    } else if x == f64::NEG_INFINITY {
        "-INF".to_owned()
    } else {
        // `{:?}` is the shortest text that round-trips, with an exponent for very large
        // or small magnitudes.
        let s = format!("{x:?}");
        match s.strip_suffix(".0") {
            Some(int) => int.to_owned(),
            None => s,
        }
    }
}

/// Reads `xs:double` text: decimal or exponent notation, `INF`, `+INF` (XML Schema
/// 1.1), `-INF` and `NaN`, surrounded by whitespace or not. Rust's other spellings
/// (`inf`, `infinity`, `nan`) are not `xs:double` and are refused.
pub fn parse_double(text: &str) -> Option<f64> {
    match text.trim() {
        "INF" | "+INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        t if t
            .bytes()
            .all(|b| b.is_ascii_digit() || b"+-.eE".contains(&b)) =>
        {
            t.parse().ok()
        }
        _ => None,
    }
}

/// Reads `xs:boolean` text: `true`, `false`, `1` or `0`, surrounded by whitespace or
/// not.
pub fn parse_boolean(text: &str) -> Option<bool> {
    match text.trim() {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doubles_are_written_as_before() {
        for (x, text) in [
            (0.0, "0"),
            (-0.0, "-0"),
            (1.0, "1"),
            (-2.5, "-2.5"),
            (0.1, "0.1"),
            (1e-4, "0.0001"),
            (5e-4, "0.0005"),
            (122.15, "122.15"),
            (1e21, "1e21"),
            (1.5e-300, "1.5e-300"),
            (f64::MAX, "1.7976931348623157e308"),
            (f64::INFINITY, "INF"),
            (f64::NEG_INFINITY, "-INF"),
            (f64::NAN, "NaN"),
        ] {
            assert_eq!(format_double(x), text, "{x:?}");
        }
    }

    #[test]
    fn doubles_round_trip() {
        for x in [
            0.0,
            -0.0,
            1.0 / 3.0,
            -7.25e-12,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            let back = parse_double(&format_double(x));
            assert_eq!(back.map(f64::to_bits), Some(x.to_bits()), "{x:?}");
        }
        assert!(parse_double(&format_double(f64::NAN)).is_some_and(f64::is_nan));
    }

    #[test]
    fn doubles_are_read_as_xml_schema_spells_them() {
        for (text, x) in [
            ("1", 1.0),
            (" 2.5 ", 2.5),
            ("+1.5E2", 150.0),
            ("-.5", -0.5),
            ("3.", 3.0),
            ("1e-3", 1e-3),
            ("INF", f64::INFINITY),
            ("+INF", f64::INFINITY),
            ("-INF", f64::NEG_INFINITY),
            ("\tINF\n", f64::INFINITY),
        ] {
            assert_eq!(parse_double(text), Some(x), "{text:?}");
        }
        assert!(parse_double("NaN").is_some_and(f64::is_nan));
        for text in [
            "", " ", "inf", "-inf", "+inf", "Infinity", "infinity", "nan", "NAN", "+NaN", "-NaN",
            "1,5", "0x10", "1_000", "e5", "1e", "--1", "1.2.3", "INF5",
        ] {
            assert_eq!(parse_double(text), None, "{text:?}");
        }
    }

    #[test]
    fn booleans() {
        for (text, b) in [
            ("true", true),
            ("1", true),
            (" true ", true),
            ("false", false),
            ("0", false),
            ("\n0\t", false),
        ] {
            assert_eq!(parse_boolean(text), Some(b), "{text:?}");
        }
        for text in ["", "True", "FALSE", "yes", "no", "2", "-1", "01", "t"] {
            assert_eq!(parse_boolean(text), None, "{text:?}");
        }
    }
}
