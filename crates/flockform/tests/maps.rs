//! ROS occupancy-grid maps (issue 12): the loader against hand-made PGM
//! and PNG files with known pixels, origins, yaws and resolutions; the
//! map_server rules for `negate`, thresholds and modes; the grid world
//! sensed exactly to the cell; scenarios on maps; and whole runs on a
//! shipped map.

use flockform::math::{Vec2, v2};
use flockform::scenario::{self, Overrides};
use flockform::world::World;
use flockform::world::map::{Cell, MapMode, OccupancyMap, UnknownCells, parse_pgm, read_meta};
use std::path::{Path, PathBuf};

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn yaml(image: &str, res: f64, origin: [f64; 3], extra: &str) -> String {
    format!(
        "image: {image}\nresolution: {res}\norigin: [{}, {}, {}]\n{extra}",
        origin[0], origin[1], origin[2]
    )
}

/// A P5 image, rows top first.
fn p5(w: usize, h: usize, maxval: u32, px: &[u32]) -> Vec<u8> {
    let mut b = format!("P5\n# hand-made\n{w} {h}\n{maxval}\n").into_bytes();
    for &v in px {
        if maxval < 256 {
            b.push(v as u8);
        } else {
            b.extend_from_slice(&(v as u16).to_be_bytes());
        }
    }
    b
}

/// A PNG of colour type `ct`, 8-bit, `samples` per pixel, rows top first.
fn png(w: u32, h: u32, ct: png::ColorType, data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut e = png::Encoder::new(&mut out, w, h);
        e.set_color(ct);
        e.set_depth(png::BitDepth::Eight);
        let mut wr = e.write_header().unwrap();
        wr.write_image_data(data).unwrap();
    }
    out
}

fn load(dir: &Path, yaml_text: &str) -> OccupancyMap {
    let y = write(dir, "map.yaml", yaml_text.as_bytes());
    OccupancyMap::load(&y).unwrap_or_else(|e| panic!("{e}: {}", e.hint))
}

/// 3 × 2 pixels: row 0 (top) black, white, grey 205; row 1 white, white, black.
const PX: [u32; 6] = [0, 255, 205, 255, 255, 0];

#[test]
fn a_pixel_lands_at_its_world_cell_row_zero_on_top() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "m.pgm", &p5(3, 2, 255, &PX));
    let m = load(
        d.path(),
        &yaml("m.pgm", 0.5, [1.0, 2.0, 0.0], "free_thresh: 0.196\n"),
    );
    assert_eq!((m.width, m.height), (3, 2));
    // Pixel (col 0, row 0) is the top-left: cell (0, 1), centre at
    // origin + (0.25, 0.75).
    assert_eq!(m.pixel_center(0, 0), v2(1.25, 2.75));
    assert_eq!(m.cell(0, 1), Cell::Occupied);
    assert_eq!(m.value(0, 1), 100);
    assert_eq!(m.cell(1, 1), Cell::Free);
    // 205: p = 0.196… between free 0.196 and occupied 0.65: unknown.
    assert_eq!(m.cell(2, 1), Cell::Unknown);
    assert_eq!(m.value(2, 1), -1);
    // Bottom row: white, white, black.
    assert_eq!(m.cell(0, 0), Cell::Free);
    assert_eq!(m.cell(2, 0), Cell::Occupied);
    assert_eq!(m.cell_of(v2(2.4, 2.1)), Some((2, 0)));
    assert_eq!(m.cell_of(v2(0.9, 2.1)), None);
    let e = m.extent();
    assert_eq!((e.min, e.max), (v2(1.0, 2.0), v2(2.5, 3.0)));
    // The world: occupied and (by default) unknown cells are solid.
    let w = World::new(e, &m.obstacles(UnknownCells::Occupied));
    assert!(w.inside_obstacle(m.pixel_center(0, 0)));
    assert!(w.inside_obstacle(m.pixel_center(2, 0)));
    assert!(!w.inside_obstacle(m.pixel_center(1, 0)));
    assert!(w.inside_obstacle(m.pixel_center(2, 1)));
    let w = World::new(e, &m.obstacles(UnknownCells::Free));
    assert!(!w.inside_obstacle(m.pixel_center(2, 0)), "unknown = free");
    assert!(w.inside_obstacle(m.pixel_center(0, 0)));
}

#[test]
fn negate_and_thresholds_follow_map_server() {
    let d = tempfile::tempdir().unwrap();
    // maxval 4: shades 0–4, p = 1 − v/4 = 1, .75, .5, .25, 0 (exact in binary).
    write(d.path(), "m.pgm", b"P2\n5 1\n4\n0 1 2 3 4\n");
    let thresholds = "occupied_thresh: 0.75\nfree_thresh: 0.25\n";
    let row = |m: &OccupancyMap| (0..5).map(|x| m.cell(x, 0)).collect::<Vec<_>>();
    use Cell::*;
    let m = load(d.path(), &yaml("m.pgm", 0.1, [0.0; 3], thresholds));
    // p > 0.75 occupied (0.75 itself is not), p < 0.25 free (0.25 is not).
    assert_eq!(row(&m), [Occupied, Unknown, Unknown, Unknown, Free]);
    let negated = format!("negate: 1\n{thresholds}");
    let m = load(d.path(), &yaml("m.pgm", 0.1, [0.0; 3], &negated));
    // negate: p = v/4 = 0, .25, .5, .75, 1.
    assert_eq!(row(&m), [Free, Unknown, Unknown, Unknown, Occupied]);
    // The defaults are 0.65 and 0.25: 0.75 is occupied.
    let m = load(d.path(), &yaml("m.pgm", 0.1, [0.0; 3], "negate: false\n"));
    assert_eq!(row(&m), [Occupied, Occupied, Unknown, Unknown, Free]);
    assert_eq!(m.meta.mode, MapMode::Trinary);
    assert_eq!((m.meta.occupied_thresh, m.meta.free_thresh), (0.65, 0.25));
}

#[test]
fn scale_and_raw_modes_behave_as_documented() {
    let d = tempfile::tempdir().unwrap();
    let px = [0, 102, 153, 255];
    write(d.path(), "m.pgm", &p5(4, 1, 255, &px));
    let m = load(
        d.path(),
        &yaml(
            "m.pgm",
            0.1,
            [0.0; 3],
            "mode: scale\noccupied_thresh: 0.8\nfree_thresh: 0.2\n",
        ),
    );
    // p = 1, .6, .4, 0: scale gives round(99 (p − .2)/.6) between the thresholds.
    assert_eq!(m.value(0, 0), 100);
    assert_eq!(m.value(1, 0), 66);
    assert_eq!(m.value(2, 0), 33);
    assert_eq!(m.value(3, 0), 0);
    // Between the thresholds is not known to be free: unknown for us.
    assert_eq!(m.cell(1, 0), Cell::Unknown);
    assert_eq!(m.cell(3, 0), Cell::Free);
    // raw: the value is the occupancy in percent; > 100 is unknown; negate ignored.
    let px = [0, 30, 90, 100, 255];
    write(d.path(), "r.pgm", &p5(5, 1, 255, &px));
    let m = load(
        d.path(),
        &yaml("r.pgm", 0.1, [0.0; 3], "mode: raw\nnegate: 1\n"),
    );
    let vals: Vec<i8> = (0..5).map(|x| m.value(x, 0)).collect();
    assert_eq!(vals, [0, 30, 90, 100, -1]);
    let cells: Vec<Cell> = (0..5).map(|x| m.cell(x, 0)).collect();
    use Cell::*;
    assert_eq!(cells, [Free, Unknown, Occupied, Occupied, Unknown]);
}

#[test]
fn p2_sixteen_bit_and_odd_maxvals_are_scaled() {
    let d = tempfile::tempdir().unwrap();
    // P2 with comments everywhere, maxval 15: 0 black, 15 white, 12 → p 0.2.
    write(
        d.path(),
        "a.pgm",
        b"P2 # comment\n# another\n3 1\n15\n0 15 # trailing\n 12\n",
    );
    let m = load(d.path(), &yaml("a.pgm", 0.2, [0.0; 3], ""));
    assert_eq!(
        (0..3).map(|x| m.cell(x, 0)).collect::<Vec<_>>(),
        [Cell::Occupied, Cell::Free, Cell::Free]
    );
    // 16-bit P5: 65535 white, 0 black, 30000 → p 0.54 unknown.
    write(d.path(), "b.pgm", &p5(3, 1, 65535, &[65535, 0, 30000]));
    let m = load(d.path(), &yaml("b.pgm", 0.2, [0.0; 3], ""));
    assert_eq!(
        (0..3).map(|x| m.cell(x, 0)).collect::<Vec<_>>(),
        [Cell::Free, Cell::Occupied, Cell::Unknown]
    );
}

#[test]
fn png_grey_colour_and_alpha() {
    let d = tempfile::tempdir().unwrap();
    // Greyscale 2 × 2, top row black, white.
    write(
        d.path(),
        "g.png",
        &png(2, 2, png::ColorType::Grayscale, &[0, 255, 255, 0]),
    );
    let m = load(d.path(), &yaml("g.png", 0.05, [-1.0, -1.0, 0.0], ""));
    assert_eq!(m.cell(0, 1), Cell::Occupied);
    assert_eq!(m.cell(1, 1), Cell::Free);
    assert_eq!(m.cell(1, 0), Cell::Occupied);
    assert!((m.pixel_center(1, 1) - v2(-0.925, -0.975)).length() < 1e-12);
    // RGB: channels averaged. (255, 0, 0) → 85 → p 0.67 occupied;
    // (255, 255, 0) → 170 → p 0.33 unknown; white free.
    let rgb = [255, 0, 0, 255, 255, 0, 255, 255, 255];
    write(d.path(), "c.png", &png(3, 1, png::ColorType::Rgb, &rgb));
    let m = load(d.path(), &yaml("c.png", 0.05, [0.0; 3], ""));
    assert_eq!(
        (0..3).map(|x| m.cell(x, 0)).collect::<Vec<_>>(),
        [Cell::Occupied, Cell::Unknown, Cell::Free]
    );
    // Grey + alpha: a transparent white pixel is unknown in scale mode,
    // free in trinary (alpha ignored).
    let ga = [255, 0, 255, 255];
    write(
        d.path(),
        "a.png",
        &png(2, 1, png::ColorType::GrayscaleAlpha, &ga),
    );
    let m = load(d.path(), &yaml("a.png", 0.05, [0.0; 3], "mode: scale\n"));
    assert_eq!(m.cell(0, 0), Cell::Unknown);
    assert_eq!(m.cell(1, 0), Cell::Free);
    let m = load(d.path(), &yaml("a.png", 0.05, [0.0; 3], ""));
    assert_eq!(m.cell(0, 0), Cell::Free);
    // 16-bit greyscale: 65535 white, 0 black, 26214 → p 0.6 unknown.
    let mut out = Vec::new();
    {
        let mut e = png::Encoder::new(&mut out, 3, 1);
        e.set_color(png::ColorType::Grayscale);
        e.set_depth(png::BitDepth::Sixteen);
        let mut wr = e.write_header().unwrap();
        let px: Vec<u8> = [65535u16, 0, 26214]
            .iter()
            .flat_map(|v| v.to_be_bytes())
            .collect();
        wr.write_image_data(&px).unwrap();
    }
    write(d.path(), "s.png", &out);
    let m = load(d.path(), &yaml("s.png", 0.05, [0.0; 3], ""));
    assert_eq!(
        (0..3).map(|x| m.cell(x, 0)).collect::<Vec<_>>(),
        [Cell::Free, Cell::Occupied, Cell::Unknown]
    );
    // A palette image, expanded: index 0 black, 1 white.
    let mut out = Vec::new();
    {
        let mut e = png::Encoder::new(&mut out, 2, 1);
        e.set_color(png::ColorType::Indexed);
        e.set_depth(png::BitDepth::Eight);
        e.set_palette(vec![0, 0, 0, 255, 255, 255]);
        let mut wr = e.write_header().unwrap();
        wr.write_image_data(&[1, 0]).unwrap();
    }
    write(d.path(), "p.png", &out);
    let m = load(d.path(), &yaml("p.png", 0.05, [0.0; 3], ""));
    assert_eq!((m.cell(0, 0), m.cell(1, 0)), (Cell::Free, Cell::Occupied));
}

#[test]
fn a_yawed_origin_rotates_the_grid_about_its_corner() {
    let d = tempfile::tempdir().unwrap();
    // 4 × 2 cells of 1 m, black top-left pixel, rotated 90° about (10, 0).
    let mut px = vec![255u32; 8];
    px[0] = 0;
    write(d.path(), "m.pgm", &p5(4, 2, 255, &px));
    let yaw = std::f64::consts::FRAC_PI_2;
    let m = load(d.path(), &yaml("m.pgm", 1.0, [10.0, 0.0, yaw], ""));
    // Cell (0, 1) centre is (0.5, 1.5) in the map frame → (10 − 1.5, 0.5).
    let c = m.pixel_center(0, 0);
    assert!((c - v2(8.5, 0.5)).length() < 1e-9, "{c}");
    assert_eq!(m.cell_of(v2(8.6, 0.4)), Some((0, 1)));
    let e = m.extent();
    assert!((e.min - v2(8.0, 0.0)).length() < 1e-9 && (e.max - v2(10.0, 4.0)).length() < 1e-9);
    let w = World::new(e, &m.obstacles(UnknownCells::Occupied));
    assert!(w.inside_obstacle(c));
    assert!(!w.inside_obstacle(v2(9.5, 3.5)));
    // At 30°, the box around the map has corners off the map: they are solid.
    let m = load(d.path(), &yaml("m.pgm", 1.0, [0.0, 0.0, yaw / 3.0], ""));
    let e = m.extent();
    let w = World::new(e, &m.obstacles(UnknownCells::Occupied));
    assert!(w.inside_obstacle(v2(e.max.x - 0.05, e.min.y + 0.05)));
    assert!(w.inside_obstacle(v2(e.min.x + 0.05, e.min.y + 0.05)));
    let free = m.cell_center(2, 0);
    assert!(!w.inside_obstacle(free));
    // A start in the box but off the rotated map is refused as such.
    let y = d.path().join("map.yaml");
    let corner = [e.max.x - 0.05, e.min.y + 0.05];
    let mut sc = scenario::Scenario::on_map(
        y.to_str().unwrap(),
        (corner, None),
        ([free.x, free.y], None),
    );
    scenario::attach_map(&mut sc, None).unwrap();
    let p = scenario::validate(&sc);
    assert!(
        p.iter()
            .any(|p| p.path == "start.position" && p.message.contains("outside the (rotated) map")),
        "{p:?}"
    );
}

/// A deterministic pseudo-random grid: every blocked cell is covered by
/// exactly one merged rectangle and no free cell by any.
#[test]
fn merged_rectangles_cover_exactly_the_blocked_cells() {
    let d = tempfile::tempdir().unwrap();
    let (w, h) = (37usize, 23usize);
    let mut s = 0x9e3779b97f4a7c15u64;
    let px: Vec<u32> = (0..w * h)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            [0, 255, 205][(s % 3) as usize]
        })
        .collect();
    write(d.path(), "m.pgm", &p5(w, h, 255, &px));
    let m = load(d.path(), &yaml("m.pgm", 0.05, [0.0; 3], ""));
    for unknown in [UnknownCells::Occupied, UnknownCells::Free] {
        let mut cover = vec![0u32; w * h];
        let rects = m.blocked_rects(unknown);
        for [x0, x1, y0, y1] in &rects {
            for y in *y0..*y1 {
                for x in *x0..*x1 {
                    cover[y * w + x] += 1;
                }
            }
        }
        for y in 0..h {
            for x in 0..w {
                let want = u32::from(m.blocked(x, y, unknown));
                assert_eq!(cover[y * w + x], want, "cell {x}, {y} ({unknown:?})");
            }
        }
        let blocked = cover.iter().filter(|&&c| c > 0).count();
        assert!(rects.len() < blocked, "cells are merged");
    }
}

/// A ray from a free cell's centre towards an occupied cell stops exactly
/// on the occupied cell's edge, and distances are exact to the cell.
#[test]
fn the_grid_world_is_sensed_exactly_to_the_cell() {
    let d = tempfile::tempdir().unwrap();
    // 10 × 1: free except pixel 7.
    let mut px = vec![255u32; 10];
    px[7] = 0;
    write(d.path(), "m.pgm", &p5(10, 1, 255, &px));
    let m = load(d.path(), &yaml("m.pgm", 0.1, [0.3, -0.05, 0.0], ""));
    let w = World::new(m.extent(), &m.obstacles(UnknownCells::Occupied));
    let o = m.cell_center(2, 0);
    let hit = w.ray_cast(o, Vec2::X, 5.0).expect("hits the occupied cell");
    // Cell 7 begins at 0.3 + 0.7 = 1.0; the ray starts at 0.55.
    assert!((hit - 0.45).abs() < 1e-12, "{hit}");
    assert!(
        (w.distance(o) - 0.05).abs() < 1e-12,
        "the map's edge is 5 cm away"
    );
}

#[test]
fn map_yaml_problems_name_the_place_and_the_fix() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "m.pgm", &p5(2, 1, 255, &[0, 255]));
    let cases: &[(&str, &str, &str)] = &[
        (
            "image: m.pgm\nresolution: 0\norigin: [0, 0, 0]\n",
            "line 2, key `resolution`",
            "out of range",
        ),
        (
            "image: m.pgm\nresolution: -0.05\norigin: [0, 0, 0]\n",
            "resolution",
            "out of range",
        ),
        ("image: m.pgm\nresolution: 0.05\n", "", "has no `origin`"),
        (
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0]\n",
            "key `origin`",
            "three numbers",
        ),
        (
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 1.5\n",
            "line 4",
            "outside [0, 1]",
        ),
        (
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nfree_thresh: -0.1\n",
            "free_thresh",
            "outside [0, 1]",
        ),
        (
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nfree_thresh: 0.7\n",
            "free_thresh",
            "not below",
        ),
        (
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: fuzzy\n",
            "mode",
            "unknown `mode`",
        ),
        (
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 2\n",
            "negate",
            "0 or 1",
        ),
        (
            "image: m.pgm\nresolution: fine\norigin: [0, 0, 0]\n",
            "resolution",
            "finite number",
        ),
        (
            "resolution: 0.05\norigin: [0, 0, 0]\n",
            "",
            "has no `image`",
        ),
        (
            "image: [m.pgm\nresolution: 0.05\n",
            "line",
            "not valid YAML",
        ),
        ("- just\n- a list\n", "", "not a YAML mapping"),
        // Issue 29: the right cause and place.
        (
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0, .nan]\n",
            "key `origin`",
            "finite numbers",
        ),
        (
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0, .inf]\n",
            "key `origin`",
            "finite numbers",
        ),
        (
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n\n\n\nresolution: 0.1\n",
            "line 8, key `resolution`",
            "written twice (first on line 2)",
        ),
        (
            "name = \"pillar\"\n[world]\nmap = \"m.yaml\"\n",
            "line 1",
            "looks like a TOML file",
        ),
    ];
    for (text, place, needle) in cases {
        let y = write(d.path(), "bad.yaml", text.as_bytes());
        let e = read_meta(&y).expect_err(text);
        assert!(e.place.contains(place), "{text}: place {:?}", e.place);
        assert!(e.message.contains(needle), "{text}: {}", e.message);
        assert!(!e.hint.is_empty(), "{text}");
        assert_eq!(e.file, y);
    }
}

/// A byte-order mark is skipped (it was read as a second document), and a
/// deeply nested extra key is refused at once, before parsing (it took
/// quadratic time: 100k levels ran 27 s).
#[test]
fn a_bom_is_skipped_and_deep_nesting_is_refused_before_parsing() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "m.pgm", &p5(2, 1, 255, &[0, 255]));
    let good = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n";
    let y = write(d.path(), "bom.yaml", format!("\u{feff}{good}").as_bytes());
    assert_eq!(read_meta(&y).unwrap().resolution, 0.05);
    for (name, extra) in [
        ("brackets", format!("extra: {}", "[".repeat(200_000))),
        (
            "indentation",
            (0..100)
                .map(|i| format!("{}k{i}:\n", " ".repeat(i)))
                .collect::<String>(),
        ),
    ] {
        let y = write(d.path(), "deep.yaml", format!("{good}{extra}").as_bytes());
        let t0 = std::time::Instant::now();
        let e = read_meta(&y).expect_err(name);
        assert!(e.message.contains("levels deep"), "{name}: {}", e.message);
        let line = if name == "brackets" {
            "line 4"
        } else {
            "line 36"
        };
        assert!(e.place.contains(line), "{name}: {}", e.place);
        assert!(
            t0.elapsed().as_secs_f64() < 1.0,
            "{name}: {:?}",
            t0.elapsed()
        );
    }
}

#[test]
fn bad_images_are_refused_with_a_reason() {
    let cases: &[(&[u8], &str)] = &[
        (b"P5\n2 2\n255\n\x00\x00\x00", "truncated"),
        (b"P5\n2 1\n255\n\x00\x00\x00\x00", "follow the 2 × 1 pixels"),
        (b"P2\n2 1\n255\n0 x1\n", "bad token `x1`"),
        (b"P2\n2 1\n255\n0\n", "truncated"),
        (b"P2\n2 1\n255\n0 256\n", "above the maxval"),
        (b"P5\n100000 100000\n255\n", "over the limit"),
        (b"P5\n2 1\n70000\n", "maxval 70000 is out of range"),
        (b"P5\n2", "header ends before the height"),
    ];
    for (bytes, needle) in cases {
        let (place, msg, hint) = parse_pgm(bytes).expect_err(needle);
        assert!(msg.contains(needle), "{needle}: {msg} ({place})");
        assert!(!hint.is_empty());
    }
    let d = tempfile::tempdir().unwrap();
    for (name, bytes, needle) in [
        ("x.pgm", &b"GIF89a"[..], "neither a PGM"),
        (
            "y.png",
            &b"\x89PNG\r\n\x1a\n\x00\x00"[..],
            "not a readable PNG",
        ),
    ] {
        write(d.path(), name, bytes);
        let e = OccupancyMap::load(&write(
            d.path(),
            "m.yaml",
            yaml(name, 0.05, [0.0; 3], "").as_bytes(),
        ))
        .expect_err(name);
        assert!(e.message.contains(needle), "{name}: {e}");
        assert!(e.file.ends_with(name), "names the image: {e}");
    }
    std::fs::create_dir(d.path().join("dir.pgm")).unwrap();
    for (image, needle) in [
        ("missing.pgm", "no such map image"),
        ("dir.pgm", "is a folder"),
    ] {
        let y = write(
            d.path(),
            "m.yaml",
            yaml(image, 0.05, [0.0; 3], "").as_bytes(),
        );
        let e = OccupancyMap::load(&y).expect_err(image);
        assert!(e.message.contains(needle), "{image}: {e}");
        assert!(e.file.ends_with(image), "{e}");
    }
}

/// A scenario file names its map relative to itself, adds an obstacle on
/// top, and keeps both when written out and read back.
#[test]
fn a_scenario_on_a_map_with_extra_obstacles() {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir(d.path().join("maps")).unwrap();
    let px: Vec<u32> = (0..40 * 20)
        .map(|i| if i % 40 == 0 { 0 } else { 255 })
        .collect();
    write(&d.path().join("maps"), "m.pgm", &p5(40, 20, 255, &px));
    write(
        &d.path().join("maps"),
        "m.yaml",
        yaml("m.pgm", 0.25, [0.0; 3], "").as_bytes(),
    );
    let toml = "[world]\nmap = \"maps/m.yaml\"\n\n[[world.obstacles]]\nkind = \"circle\"\ncenter = [5.0, 4.0]\nradius = 0.3\n\n[start]\nposition = [2.0, 2.5]\n\n[goal]\nposition = [8.0, 2.5]\n";
    let f = write(d.path(), "s.toml", toml.as_bytes());
    let (sc, _) = scenario::load(f.to_str().unwrap()).unwrap_or_else(|e| panic!("{e}"));
    assert!(scenario::check(&sc).is_empty());
    let w = scenario::build_world(&sc);
    assert!(w.inside_obstacle(v2(0.1, 3.0)), "the map's black column");
    assert!(w.inside_obstacle(v2(5.0, 4.0)), "the extra circle");
    assert!(!w.inside_obstacle(v2(5.0, 2.0)));
    assert_eq!(w.bounds().max, v2(10.0, 5.0));
    // Written out (the map path made absolute) and read back from elsewhere.
    let again = scenario::parse(&sc.to_toml(), "again").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(again.world.map, sc.world.map);
    assert!(Path::new(again.world.map.as_ref().unwrap()).is_absolute());
    assert_eq!(
        scenario::build_world(&again).polygons().len(),
        w.polygons().len()
    );

    // A start in the black column, a goal outside, min/max next to a map.
    let bad = toml
        .replace("[2.0, 2.5]", "[0.1, 2.5]")
        .replace("[8.0, 2.5]", "[12.0, 2.5]")
        .replace("[world]\n", "[world]\nmin = [0.0, 0.0]\n");
    let f = write(d.path(), "bad.toml", bad.as_bytes());
    let e = scenario::load(f.to_str().unwrap())
        .expect_err("refused")
        .to_string();
    assert!(e.contains("`world.min`: a world with a `map`"), "{e}");
    assert!(
        e.contains("the start [0.1, 2.5] lies in an occupied cell of the map (cell 0, 10"),
        "{e}"
    );
    assert!(e.contains("the goal lies outside the map"), "{e}");
    assert!(e.contains("bad.toml:2:"), "names the line: {e}");
    // A start in a free cell whose formation reaches into the wall.
    let near = toml.replace("[2.0, 2.5]", "[0.6, 2.5]");
    let f = write(d.path(), "near.toml", near.as_bytes());
    let e = scenario::load(f.to_str().unwrap())
        .expect_err("refused")
        .to_string();
    assert!(e.contains("would start inside an obstacle"), "{e}");
}

/// `Overrides` with a start and a goal replace a single group's, heading
/// towards the goal unless given; a map scenario from a start and a goal alone.
#[test]
fn start_and_goal_overrides_and_a_scenario_from_a_map_alone() {
    let (sc, _) = scenario::load("corridor").unwrap();
    let o = Overrides {
        start: Some(([0.0, 0.5], None)),
        goal: Some(([3.0, 0.5], Some(45.0))),
        ..Overrides::default()
    };
    o.check(&sc).unwrap();
    let sc = sc.with(&o);
    assert_eq!(sc.start.as_ref().unwrap().position, [0.0, 0.5]);
    assert_eq!(sc.start.as_ref().unwrap().heading_deg, 0.0);
    assert_eq!(sc.goal.as_ref().unwrap().heading_deg, 45.0);
    let (groups, _) = scenario::load("../../scenarios/crossing.toml")
        .or_else(|_| scenario::load("scenarios/crossing.toml"))
        .unwrap();
    assert!(o.check(&groups).unwrap_err().contains("[[groups]]"));

    let map = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/maps/s-bend.yaml"
    );
    let mut sc = scenario::Scenario::on_map(map, ([0.8, 1.05], None), ([10.5, 7.85], None));
    scenario::attach_map(&mut sc, None).unwrap();
    assert!(
        scenario::check(&sc).is_empty(),
        "{:?}",
        scenario::check(&sc)
    );
    assert_eq!(sc.name, "s-bend");
}

/// A wall across the whole map: start and goal are not connected, and the
/// problem says where the way is blocked.
#[test]
fn start_and_goal_not_connected_is_refused_naming_the_block() {
    let d = tempfile::tempdir().unwrap();
    let px: Vec<u32> = (0..60 * 30)
        .map(|i| if i % 60 == 30 { 0 } else { 255 })
        .collect();
    write(d.path(), "m.pgm", &p5(60, 30, 255, &px));
    let y = write(
        d.path(),
        "m.yaml",
        yaml("m.pgm", 0.2, [0.0; 3], "").as_bytes(),
    );
    let mut sc =
        scenario::Scenario::on_map(y.to_str().unwrap(), ([3.0, 3.0], None), ([9.0, 3.0], None));
    scenario::attach_map(&mut sc, None).unwrap();
    assert!(
        scenario::validate(&sc).is_empty(),
        "{:?}",
        scenario::validate(&sc)
    );
    let p = scenario::check(&sc);
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(p[0].path, "goal.position");
    assert!(p[0].message.contains("no route"), "{}", p[0].message);
    // Blocked at the wall (x in [6.0, 6.2]), on the start's side.
    assert!(
        p[0].message.contains("the way is blocked near [5."),
        "{}",
        p[0].message
    );
}

/// On the shipped S-bend (two 180° turns), MDRRF-LS with computed
/// guidance brings at least 14 of 15 agents to their goals with no
/// agent–obstacle collision, on several seeds.
#[test]
fn mdrrf_ls_follows_the_route_through_the_s_bend() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/maps/s-bend.toml"
    );
    let (base, _) = scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
    for seed in 1..=3 {
        let sc = base.clone().with(&Overrides {
            seed: Some(seed),
            ..Overrides::default()
        });
        assert!(scenario::check(&sc).is_empty());
        let rec = flockform::experiment::run_one(&sc).expect("valid");
        let m = &rec.metrics;
        assert!(
            m.arrived_at_end >= 14,
            "seed {seed}: {} of 15 arrived",
            m.arrived_at_end
        );
        assert_eq!(m.agent_obstacle_collisions, 0, "seed {seed}");
    }
}

/// A palette PNG of `w` × `h` 8-bit indices `px` (rows top first) with a
/// palette of `colours` RGB triples.
fn indexed_png(w: u32, h: u32, colours: &[[u8; 3]], px: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut e = png::Encoder::new(&mut out, w, h);
        e.set_color(png::ColorType::Indexed);
        e.set_depth(png::BitDepth::Eight);
        e.set_palette(colours.concat());
        let mut wr = e.write_header().unwrap();
        wr.write_image_data(px).unwrap();
    }
    out
}

/// A palette index beyond the palette (which a decoder reads as black: an
/// occupied cell nobody drew) is refused, naming the image, the pixel
/// and the index, instead of surfacing later as "start in an occupied
/// cell".
#[test]
fn a_palette_index_beyond_the_palette_is_refused_naming_the_pixel() {
    let d = tempfile::tempdir().unwrap();
    let img = write(
        d.path(),
        "p.png",
        &indexed_png(3, 2, &[[0, 0, 0], [255, 255, 255]], &[1, 1, 1, 1, 7, 1]),
    );
    let y = write(
        d.path(),
        "map.yaml",
        yaml("p.png", 0.05, [0.0; 3], "").as_bytes(),
    );
    let e = OccupancyMap::load(&y).expect_err("index 7 of a 2-colour palette");
    let text = format!("{e}\n{}", e.hint);
    assert_eq!(e.file, img, "{text}");
    assert!(
        e.place.contains("x 1, y 1") && text.contains("index 7") && text.contains("2 colours"),
        "{text}"
    );
    assert!(!text.contains("occupied"), "{text}");
    // Every index inside the palette reads as before.
    write(
        d.path(),
        "p.png",
        &indexed_png(3, 2, &[[0, 0, 0], [255, 255, 255]], &[1, 1, 1, 1, 0, 1]),
    );
    let m = load(d.path(), &yaml("p.png", 0.05, [0.0; 3], ""));
    assert_eq!((m.cell(1, 0), m.cell(0, 0)), (Cell::Occupied, Cell::Free));
}

/// An image over the cell limit is told to crop or downsample (saving it
/// in another format cannot lower its cell count), for PNG and PGM alike.
#[test]
fn an_image_over_the_cell_limit_is_told_to_crop_or_downsample() {
    let d = tempfile::tempdir().unwrap();
    let (w, h) = (6000u32, 5000u32);
    let mut out = Vec::new();
    {
        let mut e = png::Encoder::new(&mut out, w, h);
        e.set_color(png::ColorType::Grayscale);
        e.set_depth(png::BitDepth::One);
        let mut wr = e.write_header().unwrap();
        wr.write_image_data(&vec![0xff; (w as usize).div_ceil(8) * h as usize])
            .unwrap();
    }
    write(d.path(), "big.png", &out);
    write(
        d.path(),
        "big.pgm",
        format!("P5\n{w} {h}\n255\n").as_bytes(),
    );
    for image in ["big.png", "big.pgm"] {
        let y = write(
            d.path(),
            "map.yaml",
            yaml(image, 0.05, [0.0; 3], "").as_bytes(),
        );
        let e = OccupancyMap::load(&y).expect_err("30,000,000 cells");
        let text = format!("{e}\n{}", e.hint);
        assert!(text.contains("over the limit of 25000000"), "{text}");
        assert!(
            e.hint.contains("crop")
                && e.hint.contains("downsample")
                && !e.hint.contains("greyscale"),
            "{text}"
        );
    }
}
