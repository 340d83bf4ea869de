//! A picture of an occupancy-grid map for choosing points on it
//! (`flockform map`): occupied, unknown and free cells, the largest free
//! region tinted, a metre grid labelled in the map's frame (m), and
//! optional marked points (a suggested start and goal).

use super::plots::nice_ticks;
use super::scene::{Anchor, Item, Px, Rgba, Scene, Stroke, Style, View, palette};
use crate::math::{Aabb, Real, Vec2, v2};
use crate::world::census::MapCensus;
use crate::world::map::{Cell, OccupancyMap};

/// Colour of occupied cells.
const OCCUPIED: Rgba = Rgba::rgb(40, 40, 40);
/// Colour of unknown cells.
const UNKNOWN: Rgba = Rgba::rgb(175, 175, 175);
/// Tint of the largest free region's cells.
const LARGEST: Rgba = Rgba::rgb(214, 236, 214);
/// Colour of the grid lines every metre.
const GRID_MINOR: Rgba = Rgba::rgb(120, 160, 220);

/// A marked point on the map picture.
#[derive(Clone, Debug, PartialEq)]
pub struct MapMark {
    /// Where, m (world frame).
    pub at: Vec2,
    /// Its label (a letter or a short word).
    pub label: String,
}

/// The picture of `map` (its `census` for the largest free region) with
/// `marks`, about `width` px wide; `title` is written above the map.
pub fn map_picture(
    map: &OccupancyMap,
    census: &MapCensus,
    marks: &[MapMark],
    title: &str,
    width: u32,
) -> Scene {
    let ext = map.extent();
    let (left, top, right, foot) = (56.0f32, 34.0f32, 16.0f32, 44.0f32);
    let plot_w = (width as f32 - left - right).max(50.0);
    let size = ext.max - ext.min;
    let plot_h = (plot_w as Real * size.y / size.x.max(1e-9)).clamp(50.0, 4.0 * plot_w as Real);
    let height = (top + plot_h as f32 + foot).round() as u32;
    let view = View::fit(ext, [left, top, plot_w, plot_h as f32], 0.0);
    let mut scene = Scene::new(width, height);
    // Cells grown by 0.4 px on every side, so that anti-aliasing leaves
    // no seam between rectangles that share a side.
    let r = map.meta.resolution;
    let pad = 0.4 / (view.scale * r);
    let cell = |[x0, x1, y0, y1]: [usize; 4]| -> Vec<Px> {
        let (x0, x1) = (x0 as Real - pad, x1 as Real + pad);
        let (y0, y1) = (y0 as Real - pad, y1 as Real + pad);
        [v2(x0, y0), v2(x1, y0), v2(x1, y1), v2(x0, y1)]
            .map(|q| view.px(map.to_world(q * r)))
            .to_vec()
    };
    let layer = |id: &str, rects: Vec<[usize; 4]>, c: Rgba| {
        let items = rects
            .into_iter()
            .map(|r| Item::polygon(cell(r), Style::fill(c)))
            .collect();
        Item::group(id, "cells", items)
    };
    let w = map.width;
    scene.push(layer(
        "largest-free",
        map.rects_where(|x, y| census.labels[y * w + x] == 0),
        LARGEST,
    ));
    scene.push(layer(
        "unknown",
        map.rects_where(|x, y| map.cell(x, y) == Cell::Unknown),
        UNKNOWN,
    ));
    scene.push(layer(
        "occupied",
        map.rects_where(|x, y| map.cell(x, y) == Cell::Occupied),
        OCCUPIED,
    ));
    scene.push(grid(&view, ext));
    scene.push(Item::polygon(
        map.corners().map(|c| view.px(c)).to_vec(),
        Style::stroke(Stroke::solid(palette::FRAME, 1.0)),
    ));
    for m in marks {
        let p = view.px(m.at);
        scene.push(Item::circle(
            p,
            6.0,
            Style::both(palette::ROUTE, Stroke::solid(palette::INK, 1.2)),
        ));
        scene.push(Item::text(
            (p.0 + 8.0, p.1 - 6.0),
            14.0,
            Anchor::Start,
            palette::INK,
            m.label.clone(),
        ));
    }
    scene.push(Item::text(
        (left, 22.0),
        15.0,
        Anchor::Start,
        palette::INK,
        title,
    ));
    let legend = [
        (OCCUPIED, "occupied"),
        (UNKNOWN, "unknown"),
        (palette::BACKGROUND, "free"),
        (LARGEST, "largest free region"),
        (GRID_MINOR, "grid: 1 m (labels in m)"),
    ];
    let mut x = left;
    let y = height as f32 - 14.0;
    for (c, text) in legend {
        scene.push(Item::Rect {
            r: [x, y - 10.0, 12.0, 12.0],
            style: Style::both(c, Stroke::solid(palette::INK, 0.8)),
        });
        scene.push(Item::text(
            (x + 17.0, y),
            12.0,
            Anchor::Start,
            palette::INK,
            text,
        ));
        x += 17.0 + super::font::text_width(text, 12.0) + 18.0;
    }
    scene
}

/// Grid lines every metre (every `step / 5` when labels are more than
/// 5 m apart on a large map) and labels at `nice_ticks` along the left
/// and bottom edges.
fn grid(view: &View, ext: Aabb) -> Item {
    let mut items = Vec::new();
    let xt = nice_ticks(ext.min.x, ext.max.x, 10);
    let yt = nice_ticks(ext.min.y, ext.max.y, 10);
    let step = |t: &[Real]| if t.len() > 1 { t[1] - t[0] } else { 1.0 };
    let major = step(&xt).max(step(&yt));
    let minor = if major > 5.0 { major / 5.0 } else { 1.0 };
    let lines = |lo: Real, hi: Real| {
        let first = (lo / minor).ceil() as i64;
        let last = (hi / minor).floor() as i64;
        (first..=last).map(move |k| k as Real * minor)
    };
    let thin = Stroke::solid(GRID_MINOR.fade(0.45), 0.6);
    for x in lines(ext.min.x, ext.max.x) {
        items.push(Item::line(
            view.px(v2(x, ext.min.y)),
            view.px(v2(x, ext.max.y)),
            thin.clone(),
        ));
    }
    for y in lines(ext.min.y, ext.max.y) {
        items.push(Item::line(
            view.px(v2(ext.min.x, y)),
            view.px(v2(ext.max.x, y)),
            thin.clone(),
        ));
    }
    let label = |v: Real, s: Real| match s >= 1.0 {
        true => format!("{v:.0}"),
        false => format!("{v:.1}"),
    };
    let (xs, ys) = (step(&xt), step(&yt));
    for &x in &xt {
        let p = view.px(v2(x, ext.min.y));
        items.push(Item::line(
            p,
            (p.0, p.1 + 4.0),
            Stroke::solid(palette::INK, 1.0),
        ));
        items.push(Item::text(
            (p.0, p.1 + 17.0),
            12.0,
            Anchor::Middle,
            palette::INK,
            label(x, xs),
        ));
    }
    for &y in &yt {
        let p = view.px(v2(ext.min.x, y));
        items.push(Item::line(
            p,
            (p.0 - 4.0, p.1),
            Stroke::solid(palette::INK, 1.0),
        ));
        items.push(Item::text(
            (p.0 - 7.0, p.1 + 4.0),
            12.0,
            Anchor::End,
            palette::INK,
            label(y, ys),
        ));
    }
    Item::group("grid", "grid", items)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::map::{Image, MapMeta, MapMode, UnknownCells};
    use std::path::{Path, PathBuf};

    #[test]
    fn map_picture_draws_cells_grid_and_marks() {
        // 40 × 30 cells of 0.1 m: a wall across the middle, unknown corner.
        let (w, h) = (40usize, 30usize);
        let grey = (0..w * h)
            .map(|i| {
                let (x, row) = (i % w, i / w);
                if x == 20 && row > 5 {
                    0
                } else if x < 3 && row < 3 {
                    128
                } else {
                    255
                }
            })
            .collect();
        let img = Image {
            width: w,
            height: h,
            maxval: 255,
            grey,
            alpha: None,
        };
        let meta = MapMeta {
            image: PathBuf::from("t.pgm"),
            resolution: 0.1,
            origin: [-1.0, -1.0, 0.0],
            negate: false,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode: MapMode::Trinary,
        };
        let map = OccupancyMap::from_image(Path::new("t.yaml"), meta, &img).unwrap();
        let census = map.census(UnknownCells::Occupied);
        let marks = [MapMark {
            at: v2(0.5, 0.5),
            label: "A".into(),
        }];
        let scene = map_picture(&map, &census, &marks, "t", 600);
        let svg = scene.to_svg();
        assert!(svg.contains("id=\"occupied\"") && svg.contains("id=\"unknown\""));
        assert!(svg.contains("id=\"grid\""));
        // Grid labels every 0.5 m from −1 to 3 (x) and −1 to 2 (y).
        for l in [">-1.0<", ">-0.5<", ">0.0<", ">2.0<", ">3.0<"] {
            assert!(svg.contains(l), "label {l} missing");
        }
        assert!(svg.contains(">A<"));
        // The wall's pixels are dark, a free cell of the largest region tinted.
        let pm = scene.to_pixmap();
        let view = View::fit(map.extent(), [56.0, 34.0, 528.0, 396.0], 0.0);
        let (wx, wy) = view.px(v2(1.05, 0.5));
        let px = super::super::pixel_rgba(&pm, wx as u32, wy as u32).unwrap();
        assert!(px.r < 80, "wall pixel {px:?}");
        let (fx, fy) = view.px(v2(-0.33, 1.57));
        let px = super::super::pixel_rgba(&pm, fx as u32, fy as u32).unwrap();
        assert!(px.g > px.r && px.r > 150, "free pixel {px:?}");
    }
}
