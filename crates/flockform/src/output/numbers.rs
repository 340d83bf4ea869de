//! The precision of the summaries: `summary.json`, `events.json`, and a
//! comparison's (or sweep's) `runs.csv/json`, `summary.csv/json` and
//! `paired.csv/json`. Every number is rounded once, where it is written,
//! by the unit its key names ([`decimals_for`]), so no file carries float
//! noise (`114.60000000000001`). The values in memory (and the state hash,
//! computed from the simulation) are untouched; a comparison's journal
//! keeps full precision, so a resumed comparison writes the same files.
//!
//! | key | unit | precision |
//! |---|---|---|
//! | `…_s`, `t` | s | 6 decimals (1 µs) |
//! | `…_m`, `x`, `y` | m | 4 decimals (0.1 mm) |
//! | `…_mps` | m/s | 4 decimals (0.1 mm/s) |
//! | `…_mps2` | m/s² | 4 decimals |
//! | `…_radps2` | rad/s² | 3 decimals |
//! | `…_ms` | ms (wall clock) | 4 decimals (0.1 µs) |
//! | anything else (ratios, fractions, means, p-values, speeds v_f/v_a) | – | 6 significant digits |

use crate::math::Real;
use serde::Serialize;
use serde_json::Value;

/// Significant digits of a number whose key names no unit.
pub const SIGNIFICANT_DIGITS: usize = 6;

/// Decimal places for a number under `key` (`None`: no unit in the key,
/// [`SIGNIFICANT_DIGITS`] apply).
pub fn decimals_for(key: &str) -> Option<usize> {
    let p = super::PRECISION;
    let suffix = |s: &str| key.ends_with(s);
    if suffix("_radps2") {
        Some(3)
    } else if suffix("_mps2") {
        Some(4)
    } else if suffix("_mps") {
        Some(p.speed)
    } else if suffix("_ms") {
        Some(4)
    } else if suffix("_m") || key == "x" || key == "y" {
        Some(p.position)
    } else if suffix("_s") || key == "t" {
        Some(p.time)
    } else {
        None
    }
}

/// `x` at [`SIGNIFICANT_DIGITS`] significant digits (the nearest double,
/// which prints as its short decimal).
pub fn round_significant(x: Real) -> Real {
    if !x.is_finite() || x == 0.0 {
        return x;
    }
    format!("{x:.*e}", SIGNIFICANT_DIGITS - 1)
        .parse()
        .unwrap_or(x)
}

/// `x` as written under `key`.
pub fn round_for(key: &str, x: Real) -> Real {
    let r = match decimals_for(key) {
        Some(d) => super::round_to(x, d),
        None => round_significant(x),
    };
    // `-0` is written `0`.
    if r == 0.0 { 0.0 } else { r }
}

/// Rounds every float in `v` by its key ([`round_for`]; array items by
/// the array's key); integers are left alone.
pub fn round_json(v: &mut Value) {
    round_under("", v);
}

fn round_under(key: &str, v: &mut Value) {
    match v {
        Value::Number(n) if n.is_f64() => {
            if let Some(x) = n.as_f64()
                && let Some(r) = serde_json::Number::from_f64(round_for(key, x))
            {
                *n = r;
            }
        }
        Value::Array(items) => items.iter_mut().for_each(|x| round_under(key, x)),
        Value::Object(map) => map.iter_mut().for_each(|(k, x)| round_under(k, x)),
        _ => {}
    }
}

/// `v` as pretty JSON with every number at its precision (as
/// [`round_json`] rounds, keys in the order `v` serialises them).
pub fn to_json_pretty<T: Serialize + ?Sized>(v: &T) -> serde_json::Result<String> {
    Ok(round_json_text(&serde_json::to_string_pretty(v)?))
}

/// JSON text with every number that has a fraction or an exponent
/// rounded by its key ([`round_for`]; array items by the array's key),
/// everything else (strings, integers, layout, key order) as it was.
pub fn round_json_text(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    // Each open object or array: its key, and whether it is an array.
    let mut open: Vec<(&str, bool)> = Vec::new();
    let mut key = "";
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'"' => {
                let start = i;
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i = (i + 1).min(b.len());
                let s = &text[start..i];
                out.push_str(s);
                if text[i..].trim_start().starts_with(':') {
                    key = &s[1..s.len() - 1];
                }
                continue;
            }
            c @ (b'{' | b'[') => {
                let inherited = open.last().map_or("", |o| o.0);
                open.push((if key.is_empty() { inherited } else { key }, c == b'['));
                key = "";
            }
            b'}' | b']' => {
                open.pop();
                key = "";
            }
            b',' if open.last().is_some_and(|o| o.1) => key = "",
            c if c == b'-' || c.is_ascii_digit() => {
                let start = i;
                while i < b.len() && matches!(b[i], b'-' | b'+' | b'.' | b'e' | b'E' | b'0'..=b'9')
                {
                    i += 1;
                }
                let literal = &text[start..i];
                let under = if key.is_empty() {
                    open.last().map_or("", |o| o.0)
                } else {
                    key
                };
                let rounded = literal
                    .contains(['.', 'e', 'E'])
                    .then(|| literal.parse::<Real>().ok())
                    .flatten()
                    .and_then(|x| serde_json::Number::from_f64(round_for(under, x)));
                match rounded {
                    Some(n) => out.push_str(&n.to_string()),
                    None => out.push_str(literal),
                }
                continue;
            }
            _ => {}
        }
        out.push(char::from(b[i]));
        i += 1;
    }
    out
}

/// One CSV cell for the value `v` under column `key`: numbers at their
/// precision, booleans and strings bare (a string is quoted only when it
/// holds a comma, a quote or a line break, quotes doubled: RFC 4180),
/// null empty; arrays and objects as their JSON text, quoted.
pub fn csv_cell(key: &str, v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::Number(n) if n.is_f64() => n
            .as_f64()
            .and_then(|x| serde_json::Number::from_f64(round_for(key, x)))
            .map_or_else(String::new, |n| n.to_string()),
        Value::Number(n) => n.to_string(),
        Value::Bool(b) => b.to_string(),
        Value::String(s) => csv_text(s),
        other => {
            let mut other = other.clone();
            round_under(key, &mut other);
            csv_text(&other.to_string())
        }
    }
}

/// `s` as a CSV field (RFC 4180 quoting only when needed).
pub fn csv_text(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn numbers_are_rounded_by_the_unit_their_key_names() {
        let mut v = json!({
            "first_arrival_s": 6.050000000000001,
            "route_length_m": 0.7999999999999998,
            "speed_mps": 0.10344883002405832,
            "accel_p99_mps2": 0.12466010377966574,
            "angular_accel_p99_radps2": 26.982219403884542,
            "step_max_ms": 4.116881,
            "order_mean": 0.9698170372192075,
            "p": 1.9073486328125e-6,
            "lost": [{"x": -0.24918192142541454, "y": -3.9534769236450}],
            "arrival_times_s": [6.2, null, 114.60000000000001],
            "n": 20,
            "tiny": -1e-9,
        });
        round_json(&mut v);
        assert_eq!(
            v.to_string(),
            json!({
                "first_arrival_s": 6.05,
                "route_length_m": 0.8,
                "speed_mps": 0.1034,
                "accel_p99_mps2": 0.1247,
                "angular_accel_p99_radps2": 26.982,
                "step_max_ms": 4.1169,
                "order_mean": 0.969817,
                "p": 1.90735e-6,
                "lost": [{"x": -0.2492, "y": -3.9535}],
                "arrival_times_s": [6.2, null, 114.6],
                "n": 20,
                "tiny": -1e-9,
            })
            .to_string()
        );
        // Rounding twice changes nothing (a resumed comparison writes the
        // same files).
        let once = v.clone();
        round_json(&mut v);
        assert_eq!(v, once);
        assert_eq!(round_for("t", -1e-9), 0.0);
        assert_eq!(round_for("t", -1e-9).to_string(), "0");
    }

    #[test]
    fn json_text_is_rounded_in_place_keeping_key_order_and_strings() {
        let text = r#"{"z_s": 6.050000000000001, "a": "x 0.30000000000000004", "n": 12345678, "xs_m": [0.1, 0.7999999999999998], "o": {"order": 0.9698170372192075}}"#;
        assert_eq!(
            round_json_text(text),
            r#"{"z_s": 6.05, "a": "x 0.30000000000000004", "n": 12345678, "xs_m": [0.1, 0.8], "o": {"order": 0.969817}}"#
        );
        // The text and the value are rounded alike.
        let mut v: Value = serde_json::from_str(text).unwrap();
        round_json(&mut v);
        assert_eq!(
            v,
            serde_json::from_str::<Value>(&round_json_text(text)).unwrap()
        );
    }

    #[test]
    fn csv_cells_are_bare_unless_they_must_be_quoted() {
        assert_eq!(csv_cell("g0.method", &json!("frf")), "frf");
        assert_eq!(csv_cell("x", &json!("a,b")), "\"a,b\"");
        assert_eq!(csv_cell("x", &json!("say \"hi\"")), "\"say \"\"hi\"\"\"");
        assert_eq!(csv_cell("time_s", &json!(114.60000000000001)), "114.6");
        assert_eq!(csv_cell("n", &json!(3)), "3");
        assert_eq!(csv_cell("n", &Value::Null), "");
        assert_eq!(csv_cell("ok", &json!(true)), "true");
    }
}
