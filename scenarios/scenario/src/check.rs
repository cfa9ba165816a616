//! The one place a scenario's numbers are range-checked: each failure names the file and
//! the field path, and says what the value must be.

use crate::error::InputError;
use doorsim_msgs::Point2;

/// `value` at `path` of file `origin` must be finite and pass `ok`; otherwise the error
/// reads "must {must}, got {value}".
pub fn number<T: Copy + Into<f64> + std::fmt::Display>(
    origin: &str,
    path: &str,
    value: T,
    ok: impl Fn(f64) -> bool,
    must: &str,
) -> Result<(), InputError> {
    let v: f64 = value.into();
    if v.is_finite() && ok(v) {
        Ok(())
    } else {
        Err(InputError::field(
            origin,
            path,
            format!("must {must}, got {value}"),
        ))
    }
}

/// A count within `1..=max`; the message for the caller to place ("must be between 1
/// and {max}, got {value}").
pub fn count(value: u64, max: u64) -> Result<(), String> {
    if (1..=max).contains(&value) {
        Ok(())
    } else {
        Err(format!("must be between 1 and {max}, got {value}"))
    }
}

/// A finite number > 0.
pub fn positive(origin: &str, path: &str, value: f64) -> Result<(), InputError> {
    number(
        origin,
        path,
        value,
        |v| v > 0.0,
        "be a finite positive number",
    )
}

/// A finite number ≥ 0.
pub fn non_negative(origin: &str, path: &str, value: f64) -> Result<(), InputError> {
    number(origin, path, value, |v| v >= 0.0, "be a finite number ≥ 0")
}

/// How far from the map origin a coordinate may lie, metres. Physics runs in single
/// precision: at 1 km its resolution is 0.06 mm, at 16 km already 1 mm, which would blur a
/// door's 4 mm gaps and a robot's contacts.
pub const MAX_COORDINATE_M: f64 = 1000.0;

/// Why a coordinate is unusable: not finite, or further than [`MAX_COORDINATE_M`] out.
pub fn coordinate_problem(v: f64) -> Option<String> {
    if !v.is_finite() {
        Some(format!("coordinates must be finite, got {v}"))
    } else if v.abs() > MAX_COORDINATE_M {
        Some(format!(
            "coordinates must lie within ±{MAX_COORDINATE_M} m of the origin (physics runs in single precision, which resolves a millimetre only that close; shift the map), got {v}"
        ))
    } else {
        None
    }
}

/// A point with finite coordinates within ±[`MAX_COORDINATE_M`] of the origin.
pub fn finite_point(origin: &str, path: &str, p: Point2) -> Result<(), InputError> {
    match coordinate_problem(p.x).or_else(|| coordinate_problem(p.y)) {
        None => Ok(()),
        Some(message) => Err(InputError::field(origin, path, message)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_out_of_range_names_its_field_and_says_what_it_must_be() {
        let e = number(
            "f.toml",
            "camera.rate_hz",
            120.0,
            |v| v <= 100.0,
            "lie in (0, 100] Hz",
        );
        let text = e.map_or_else(|e| e.to_string(), |()| String::new());
        assert!(
            text.contains("camera.rate_hz") && text.contains("must lie in (0, 100] Hz, got 120"),
            "{text}"
        );
        assert!(positive("f", "x", f64::NAN).is_err());
        assert!(non_negative("f", "x", 0.0).is_ok());
    }
}
