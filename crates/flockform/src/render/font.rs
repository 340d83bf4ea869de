//! A tiny built-in stroke font for text in raster images (no font files).
//!
//! Glyphs live on a 4 × 8 unit grid: x 0..4, y 0 (descender) .. 2
//! (baseline) .. 6 (x-height) .. 8 (cap height), y up. Each glyph is a
//! list of strokes separated by `|`; a stroke is a list of points `xy`
//! (one digit each) separated by spaces. A one-point stroke is a dot.

/// Horizontal advance of every glyph, grid units.
pub const ADVANCE: f32 = 5.0;
/// Cap height above the baseline, grid units.
pub const CAP: f32 = 6.0;

fn glyph(c: char) -> Option<&'static str> {
    Some(match c {
        '0' => "12 32 43 47 38 18 07 03 12",
        '1' => "17 28 22|12 32",
        '2' => "07 18 38 47 46 02 42",
        '3' => "07 18 38 47 46 35 15|35 44 43 32 12 03",
        '4' => "32 38 04 44",
        '5' => "48 08 05 35 44 43 32 12 03",
        '6' => "47 38 18 07 03 12 32 43 44 35 15 04",
        '7' => "08 48 22",
        '8' => "15 06 07 18 38 47 46 35 15 04 03 12 32 43 44 35",
        '9' => "46 35 15 06 07 18 38 47 43 32 12 03",
        'A' => "02 28 42|15 35",
        'B' => "02 08 38 47 46 35 05|35 44 43 32 02",
        'C' => "47 38 18 07 03 12 32 43",
        'D' => "02 08 38 47 43 32 02",
        'E' => "48 08 02 42|05 35",
        'F' => "48 08 02|05 35",
        'G' => "47 38 18 07 03 12 32 43 45 25",
        'H' => "02 08|42 48|05 45",
        'I' => "18 38|28 22|12 32",
        'J' => "48 43 32 12 03",
        'K' => "02 08|48 05 42",
        'L' => "08 02 42",
        'M' => "02 08 25 48 42",
        'N' => "02 08 42 48",
        'O' => "12 32 43 47 38 18 07 03 12",
        'P' => "02 08 38 47 46 35 05",
        'Q' => "12 32 43 47 38 18 07 03 12|33 42",
        'R' => "02 08 38 47 46 35 05|25 42",
        'S' => "47 38 18 07 06 15 35 44 43 32 12 03",
        'T' => "08 48|28 22",
        'U' => "08 03 12 32 43 48",
        'V' => "08 22 48",
        'W' => "08 12 25 32 48",
        'X' => "08 42|02 48",
        'Y' => "08 25 48|25 22",
        'Z' => "08 48 02 42",
        'a' => "16 36 45 42|44 14 03 12 32 43",
        'b' => "08 02|03 12 32 43 45 36 16 05",
        'c' => "45 36 16 05 03 12 32 43",
        'd' => "48 42|43 32 12 03 05 16 36 45",
        'e' => "04 44 45 36 16 05 03 12 42",
        'f' => "38 28 17 12|06 36",
        'g' => "46 41 30 10|45 36 16 05 03 12 32 43",
        'h' => "08 02|05 16 36 45 42",
        'i' => "16 26 22|28",
        'j' => "36 31 20 10|38",
        'k' => "02 08|36 04 42",
        'l' => "18 28 23 32",
        'm' => "02 06|05 16 25 22|25 36 45 42",
        'n' => "02 06|05 16 36 45 42",
        'o' => "12 32 43 45 36 16 05 03 12",
        'p' => "06 00|05 16 36 45 43 32 12 03",
        'q' => "46 40|45 36 16 05 03 12 32 43",
        'r' => "02 06|04 16 36",
        's' => "45 36 16 05 14 34 43 32 12 03",
        't' => "18 13 22 32|06 36",
        'u' => "06 03 12 32 43|46 42",
        'v' => "06 22 46",
        'w' => "06 12 24 32 46",
        'x' => "06 42|02 46",
        'y' => "06 23|46 00",
        'z' => "06 46 02 42",
        '(' => "38 27 23 32",
        ')' => "18 27 23 12",
        '[' => "38 18 11 31",
        ']' => "18 38 31 11",
        '.' => "22",
        ',' => "22 11",
        ':' => "23|26",
        ';' => "23 12|26",
        '-' => "05 35",
        '+' => "05 45|23 27",
        '=' => "04 44|06 46",
        '/' => "02 48",
        '%' => "02 48|17|33",
        '_' => "01 41",
        '|' => "20 28",
        '<' => "46 04 42",
        '>' => "06 44 02",
        '!' => "28 24|22",
        '?' => "07 18 38 47 46 25 24|22",
        '\'' => "28 26",
        '"' => "18 16|38 36",
        '*' => "14 36|16 34|05 45",
        '#' => "13 17|33 37|04 44|06 46",
        '~' => "05 16 34 45",
        '\u{2013}' => "05 45",                 // – en dash
        '\u{2014}' => "05 45",                 // — em dash
        '\u{b1}' => "05 45|23 27|02 42",       // ±
        '\u{d7}' => "13 37|17 33",             // ×
        '\u{b0}' => "17 27 28 18 17",          // °
        '\u{b5}' => "06 00|03 12 32 43|46 42", // µ
        '\u{b7}' => "25",                      // ·
        '\u{2026}' => "02|22|42",              // …
        '\u{2265}' => "07 45 03|01 41",        // ≥
        '\u{2264}' => "47 05 43|01 41",        // ≤
        '\u{b2}' => "17 28 38 47 15 45",       // ²
        '\u{2212}' => "05 45",                 // − minus
        '&' => "42 17 18 28 27 03 12 22 45",
        ' ' => "",
        _ => return None,
    })
}

/// The strokes of `c` in grid units (y up, baseline at 0), or a box for
/// characters the font lacks.
pub fn strokes(c: char) -> Vec<Vec<(f32, f32)>> {
    let src = glyph(c).unwrap_or("02 42 48 08 02");
    src.split('|')
        .filter(|s| !s.trim().is_empty())
        .map(|s| {
            s.split_whitespace()
                .filter_map(|p| {
                    let b = p.as_bytes();
                    (b.len() == 2).then(|| ((b[0] - b'0') as f32, (b[1] - b'0') as f32 - 2.0))
                })
                .collect()
        })
        .collect()
}

/// Whether the font has a glyph for `c` (else it draws a box).
pub fn has_glyph(c: char) -> bool {
    glyph(c).is_some()
}

/// Width of `text` drawn at font size `size`, px (as the raster back end
/// draws it; SVG viewers' fonts differ a little).
pub fn text_width(text: &str, size: f32) -> f32 {
    width_units(text) * size * 0.72 / CAP
}

/// Width of `text` in grid units.
pub fn width_units(text: &str) -> f32 {
    let n = text.chars().count() as f32;
    if n == 0.0 { 0.0 } else { n * ADVANCE - 1.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn label_characters_are_all_defined() {
        for c in
            "(a) t = 12.3 s 0123456789 abcdefghijklmnopqrstuvwxyz ABCDEFGHIJKLMNOPQRSTUVWXYZ-+/%:\
             –—±×°µ·…≥≤²−&"
                .chars()
        {
            assert!(glyph(c).is_some(), "missing glyph {c:?}");
            for s in strokes(c) {
                for (x, y) in s {
                    assert!(
                        (0.0..=4.0).contains(&x) && (-2.0..=6.0).contains(&y),
                        "{c:?}"
                    );
                }
            }
        }
    }
}
