//! The group colours every output draws with: the pictures
//! (`render::palette::GROUPS`), the replay page (handed to its viewer in
//! the page's data) and `run.mcap`'s scene entities. One definition, so a
//! group has the same colour everywhere.

/// Group colours, sRGB: the Okabe–Ito palette, safe for the common colour
/// vision deficiencies, its yellow darkened to read on white; group `k`
/// gets `GROUPS[k % 8]`.
pub const GROUPS: [[u8; 3]; 8] = [
    [0, 114, 178],
    [213, 94, 0],
    [0, 158, 115],
    [204, 121, 167],
    [230, 159, 0],
    [86, 180, 233],
    [0, 0, 0],
    [170, 150, 0],
];

/// Colour of group `g`, sRGB.
pub fn group(g: usize) -> [u8; 3] {
    GROUPS[g % GROUPS.len()]
}

/// Colour of group `g` as `#rrggbb`.
pub fn group_hex(g: usize) -> String {
    let [r, gr, b] = group(g);
    format!("#{r:02x}{gr:02x}{b:02x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_repeat_after_eight_and_print_as_hex() {
        assert_eq!(group(8), group(0));
        assert_eq!(group_hex(0), "#0072b2");
        assert_eq!(group_hex(7), "#aa9600");
        // Eight different colours.
        for (i, a) in GROUPS.iter().enumerate() {
            for b in &GROUPS[..i] {
                assert_ne!(a, b, "group {i}");
            }
        }
    }
}
