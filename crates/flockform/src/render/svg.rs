//! SVG back end of [`Scene`].

use super::scene::{Anchor, Item, Rgba, Scene, Stroke, Style};
use std::fmt::Write;

/// Number formatting: two decimals, trailing zeros trimmed.
fn n(v: f32) -> String {
    let s = format!("{:.2}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn paint_attrs(out: &mut String, name: &str, c: Rgba) {
    let _ = write!(out, " {name}=\"{}\"", c.hex());
    if c.a != 255 {
        let _ = write!(out, " {name}-opacity=\"{}\"", n(c.alpha()));
    }
}

fn stroke_attrs(out: &mut String, s: &Stroke) {
    paint_attrs(out, "stroke", s.color);
    let _ = write!(out, " stroke-width=\"{}\"", n(s.width));
    if s.round {
        out.push_str(" stroke-linecap=\"round\" stroke-linejoin=\"round\"");
    }
    if let Some(d) = &s.dash {
        let v: Vec<String> = d.iter().map(|&x| n(x.max(0.01))).collect();
        let _ = write!(out, " stroke-dasharray=\"{}\"", v.join(" "));
    }
}

fn style_attrs(out: &mut String, st: &Style) {
    match st.fill {
        Some(c) => paint_attrs(out, "fill", c),
        None => out.push_str(" fill=\"none\""),
    }
    if let Some(s) = &st.stroke {
        stroke_attrs(out, s);
    }
}

/// Runs of at least this many consecutive shapes (paths and ellipses) of
/// one style are written as one `<path>` with a subpath each, in place of
/// an element each; a group of at least this many shapes and nothing else
/// (a layer: trails, sensors, bodies, headings, goal circles) is written
/// style by style, in the order each style first appears, each style's
/// shapes batched when there are this many. Small scenes keep one element
/// per shape in their order. What changes in the picture: where shapes of
/// one batch overlap, a translucent batch is painted once, not once per
/// shape, and within a large layer one style's shapes all lie above the
/// styles that came first (the PNG keeps the original order).
pub const BATCH_MIN: usize = 64;

/// A group's shapes split by style, styles in order of first appearance,
/// shapes in their order within each; `None` beyond [`BATCH_MIN`] styles
/// (then nothing is reordered).
fn by_style(items: &[Item]) -> Option<Vec<Vec<&Item>>> {
    let mut styles: Vec<&Style> = Vec::new();
    let mut runs: Vec<Vec<&Item>> = Vec::new();
    for it in items {
        let st = batch_style(it)?;
        match styles.iter().position(|s| *s == st) {
            Some(k) => runs[k].push(it),
            None if styles.len() < BATCH_MIN => {
                styles.push(st);
                runs.push(vec![it]);
            }
            None => return None,
        }
    }
    Some(runs)
}

/// The style of a shape that can join a batch.
fn batch_style(it: &Item) -> Option<&Style> {
    match it {
        Item::Path { style, .. } | Item::Ellipse { style, .. } => Some(style),
        _ => None,
    }
}

/// How many items from the first share its batchable style (0 if none).
fn same_style_run(items: &[Item]) -> usize {
    let Some(first) = items.first().and_then(batch_style) else {
        return 0;
    };
    items
        .iter()
        .take_while(|it| batch_style(it) == Some(first))
        .count()
}

/// One `<path>` for a run of same-style shapes: `M … L …` per path (`Z`
/// when closed), two half-arcs per ellipse.
fn batch(out: &mut String, items: &[&Item], depth: usize) {
    let Some(style) = items.first().and_then(|it| batch_style(it)) else {
        return;
    };
    out.push_str(&"  ".repeat(depth));
    out.push_str("<path d=\"");
    for &it in items {
        match it {
            Item::Path { pts, closed, .. } => {
                for (k, p) in pts.iter().enumerate() {
                    let _ = write!(
                        out,
                        "{}{},{}",
                        ["L", "M"][(k == 0) as usize],
                        n(p.0),
                        n(p.1)
                    );
                }
                if *closed && !pts.is_empty() {
                    out.push('Z');
                }
            }
            Item::Ellipse {
                c, rx, ry, rot_deg, ..
            } => {
                let (s, co) = rot_deg.to_radians().sin_cos();
                let (dx, dy) = (rx * co, rx * s);
                let (x0, y0, x1, y1) = (c.0 + dx, c.1 + dy, c.0 - dx, c.1 - dy);
                let arc = format!("A{},{} {} 1,0 ", n(*rx), n(*ry), n(*rot_deg));
                let _ = write!(
                    out,
                    "M{},{}{arc}{},{}{arc}{},{}Z",
                    n(x0),
                    n(y0),
                    n(x1),
                    n(y1),
                    n(x0),
                    n(y0)
                );
            }
            _ => {}
        }
    }
    out.push('"');
    style_attrs(out, style);
    out.push_str("/>\n");
}

fn item(out: &mut String, it: &Item, depth: usize, clip_id: &mut usize) {
    let pad = "  ".repeat(depth);
    match it {
        Item::Group {
            id,
            class,
            clip,
            items,
        } => {
            out.push_str(&pad);
            out.push_str("<g");
            if !id.is_empty() {
                let _ = write!(out, " id=\"{}\"", esc(id));
            }
            if !class.is_empty() {
                let _ = write!(out, " class=\"{}\"", esc(class));
            }
            if let Some([x, y, w, h]) = clip {
                *clip_id += 1;
                let cid = format!("clip{clip_id}");
                let _ = writeln!(
                    out,
                    " clip-path=\"url(#{cid})\"><clipPath id=\"{cid}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>",
                    n(*x),
                    n(*y),
                    n(*w),
                    n(*h)
                );
            } else {
                out.push_str(">\n");
            }
            let layer = (items.len() >= BATCH_MIN)
                .then(|| by_style(items))
                .flatten();
            if let Some(runs) = layer {
                // A large layer of shapes only: style by style.
                for run in runs {
                    if run.len() >= BATCH_MIN {
                        batch(out, &run, depth + 1);
                    } else {
                        for it in run {
                            item(out, it, depth + 1, clip_id);
                        }
                    }
                }
            } else {
                let mut i = 0;
                while i < items.len() {
                    let run = same_style_run(&items[i..]);
                    if run >= BATCH_MIN {
                        let run: Vec<&Item> = items[i..i + run].iter().collect();
                        batch(out, &run, depth + 1);
                        i += run.len();
                    } else {
                        item(out, &items[i], depth + 1, clip_id);
                        i += 1;
                    }
                }
            }
            out.push_str(&pad);
            out.push_str("</g>\n");
        }
        Item::Path { pts, closed, style } => {
            if pts.is_empty() {
                return;
            }
            out.push_str(&pad);
            let tag = if *closed { "polygon" } else { "polyline" };
            let _ = write!(out, "<{tag} points=\"");
            for (i, p) in pts.iter().enumerate() {
                if i > 0 {
                    out.push(' ');
                }
                let _ = write!(out, "{},{}", n(p.0), n(p.1));
            }
            out.push('"');
            style_attrs(out, style);
            out.push_str("/>\n");
        }
        Item::Ellipse {
            c,
            rx,
            ry,
            rot_deg,
            style,
        } => {
            out.push_str(&pad);
            if rx == ry {
                let _ = write!(
                    out,
                    "<circle cx=\"{}\" cy=\"{}\" r=\"{}\"",
                    n(c.0),
                    n(c.1),
                    n(*rx)
                );
            } else {
                let _ = write!(
                    out,
                    "<ellipse cx=\"{}\" cy=\"{}\" rx=\"{}\" ry=\"{}\" transform=\"rotate({} {} {})\"",
                    n(c.0),
                    n(c.1),
                    n(*rx),
                    n(*ry),
                    n(*rot_deg),
                    n(c.0),
                    n(c.1)
                );
            }
            style_attrs(out, style);
            out.push_str("/>\n");
        }
        Item::Rect { r, style } => {
            out.push_str(&pad);
            let _ = write!(
                out,
                "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"",
                n(r[0]),
                n(r[1]),
                n(r[2]),
                n(r[3])
            );
            style_attrs(out, style);
            out.push_str("/>\n");
        }
        Item::Text {
            pos,
            size,
            anchor,
            color,
            rot_deg,
            text,
        } => {
            out.push_str(&pad);
            let a = match anchor {
                Anchor::Start => "start",
                Anchor::Middle => "middle",
                Anchor::End => "end",
            };
            let _ = write!(
                out,
                "<text x=\"{}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"{}\" text-anchor=\"{a}\"",
                n(pos.0),
                n(pos.1),
                n(*size)
            );
            paint_attrs(out, "fill", *color);
            if *rot_deg != 0.0 {
                let _ = write!(
                    out,
                    " transform=\"rotate({} {} {})\"",
                    n(*rot_deg),
                    n(pos.0),
                    n(pos.1)
                );
            }
            let _ = writeln!(out, ">{}</text>", esc(text));
        }
    }
}

impl Scene {
    /// The scene as a standalone SVG document.
    pub fn to_svg(&self) -> String {
        let mut out = String::with_capacity(4096);
        let _ = writeln!(
            out,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">",
            w = self.width,
            h = self.height
        );
        if let Some(bg) = self.background {
            let _ = write!(
                out,
                "  <rect id=\"background\" width=\"{}\" height=\"{}\"",
                self.width, self.height
            );
            paint_attrs(&mut out, "fill", bg);
            out.push_str("/>\n");
        }
        let mut clip_id = 0;
        for it in &self.items {
            item(&mut out, it, 1, &mut clip_id);
        }
        out.push_str("</svg>\n");
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::scene::Rgba;

    fn ink() -> Stroke {
        Stroke::solid(Rgba::rgb(10, 20, 50), 1.0)
    }

    /// The subpaths of a `<path d="…">`: their start points (after `M`).
    fn starts(d: &str) -> Vec<(f32, f32)> {
        d.split('M')
            .skip(1)
            .map(|sp| {
                let head: String = sp
                    .chars()
                    .take_while(|c| c.is_ascii_digit() || *c == '.' || *c == ',' || *c == '-')
                    .collect();
                let (x, y) = head.split_once(',').unwrap();
                (x.parse().unwrap(), y.parse().unwrap())
            })
            .collect()
    }

    fn scene_of(k: usize) -> Scene {
        let mut items = Vec::new();
        for i in 0..k {
            let x = i as f32;
            items.push(Item::line((x, 1.0), (x, 2.5), ink()));
        }
        for i in 0..k {
            let x = i as f32;
            items.push(Item::circle(
                (x, 10.0),
                0.5,
                Style::fill(Rgba::rgb(200, 0, 0)),
            ));
        }
        let mut s = Scene::new(100, 100);
        s.push(Item::group("g", "agents", items));
        s
    }

    #[test]
    fn long_runs_of_one_style_become_one_path_with_every_shape() {
        let svg = scene_of(BATCH_MIN).to_svg();
        assert_eq!(svg.matches("<path").count(), 2, "{svg}");
        assert_eq!(svg.matches("<polyline").count(), 0);
        assert_eq!(svg.matches("<circle").count(), 0);
        let ds: Vec<&str> = svg
            .split(" d=\"")
            .skip(1)
            .map(|p| p.split('"').next().unwrap())
            .collect();
        // Lines: one subpath each, from (i, 1) to (i, 2.5).
        let lines = starts(ds[0]);
        assert_eq!(lines.len(), BATCH_MIN);
        for (i, p) in lines.iter().enumerate() {
            assert_eq!(*p, (i as f32, 1.0));
        }
        assert_eq!(ds[0].matches("L").count(), BATCH_MIN);
        assert!(ds[0].contains("M3,1L3,2.5"), "{}", ds[0]);
        // Circles: two half-arcs from the rightmost point, closed.
        let circles = starts(ds[1]);
        assert_eq!(circles.len(), BATCH_MIN);
        assert_eq!(circles[2], (2.5, 10.0));
        assert!(ds[1].contains("M2.5,10A0.5,0.5 0 1,0 1.5,10A0.5,0.5 0 1,0 2.5,10Z"));
        assert!(svg.contains("fill=\"#c80000\""));
    }

    #[test]
    fn short_runs_keep_an_element_per_shape() {
        let svg = scene_of(BATCH_MIN - 1).to_svg();
        assert_eq!(svg.matches("<path").count(), 0);
        assert_eq!(svg.matches("<polyline").count(), BATCH_MIN - 1);
        assert_eq!(svg.matches("<circle").count(), BATCH_MIN - 1);
    }

    #[test]
    fn a_rotated_ellipse_starts_on_its_major_axis() {
        let e = Item::Ellipse {
            c: (10.0, 20.0),
            rx: 2.0,
            ry: 1.0,
            rot_deg: 90.0,
            style: Style::fill(Rgba::rgb(0, 0, 0)),
        };
        let mut s = Scene::new(50, 50);
        s.push(Item::group("g", "", vec![e; BATCH_MIN]));
        let svg = s.to_svg();
        assert!(
            svg.contains("M10,22A2,1 90 1,0 10,18A2,1 90 1,0 10,22Z"),
            "{svg}"
        );
    }

    #[test]
    fn a_large_layer_of_interleaved_styles_is_written_style_by_style() {
        // Sensor-like layer: a ray then a dot, 40 times (80 shapes).
        let mut items = Vec::new();
        for i in 0..40 {
            let x = i as f32;
            items.push(Item::line((x, 0.0), (x, 5.0), ink()));
            items.push(Item::circle(
                (x, 5.0),
                1.0,
                Style::fill(Rgba::rgb(0, 90, 0)),
            ));
        }
        let mut s = Scene::new(100, 100);
        s.push(Item::group("g", "sensors", items.clone()));
        let svg = s.to_svg();
        // 40 of each style: under BATCH_MIN each, so elements, but grouped:
        // every line before every circle.
        assert_eq!(svg.matches("<polyline").count(), 40);
        assert_eq!(svg.matches("<circle").count(), 40);
        assert!(svg.rfind("<polyline").unwrap() < svg.find("<circle").unwrap());
        // Twice as many: one path per style, lines first.
        items.extend(items.clone());
        let mut s = Scene::new(100, 100);
        s.push(Item::group("g", "sensors", items));
        let svg = s.to_svg();
        assert_eq!(svg.matches("<path").count(), 2, "{svg}");
        let (a, b) = (svg.find("M0,0L0,5").unwrap(), svg.find("M1,5A1,1").unwrap());
        assert!(a < b);
        // A group that also holds text keeps its order.
        let mut items: Vec<Item> = (0..80)
            .map(|i| Item::line((i as f32, 0.0), (i as f32, 1.0), ink()))
            .collect();
        items.insert(
            40,
            Item::text((0.0, 0.0), 10.0, Anchor::Start, Rgba::rgb(0, 0, 0), "x"),
        );
        let mut s = Scene::new(100, 100);
        s.push(Item::group("g", "", items));
        let svg = s.to_svg();
        assert_eq!(svg.matches("<polyline").count(), 80);
    }
}
