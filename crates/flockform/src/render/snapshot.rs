//! Frames of a run as figures: one snapshot, or a labelled time-lapse sheet.

use super::scene::{Anchor, Item, Px, Rgba, Scene, Stroke, Style, View, palette};
use crate::math::{Aabb, Real, Vec2, unit};
use crate::sim::record::{BoundaryKind, Frame, Recording};
use crate::world::World;

/// Which layers a frame figure draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layers {
    /// Obstacles and the world frame.
    pub obstacles: bool,
    /// Goal circles.
    pub goals: bool,
    /// Fading trails.
    pub trails: bool,
    /// Formation boundaries.
    pub boundary: bool,
    /// Guidance routes.
    pub route: bool,
    /// Control nodes.
    pub nodes: bool,
    /// Sensor rays.
    pub sensors: bool,
    /// Reference points.
    pub refs: bool,
    /// Robot bodies with heading ticks.
    pub agents: bool,
    /// An arrow on each formation's centre along its heading.
    pub arrows: bool,
    /// The time label.
    pub label: bool,
}

impl Default for Layers {
    fn default() -> Self {
        Self {
            obstacles: true,
            goals: true,
            trails: true,
            boundary: true,
            route: true,
            nodes: true,
            sensors: true,
            refs: true,
            agents: true,
            arrows: true,
            label: true,
        }
    }
}

/// How one frame is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameStyle {
    /// Layers to draw.
    pub layers: Layers,
    /// Trail length, s of simulated time.
    pub trail_seconds: Real,
    /// World region to show (`None`: the world bounds).
    pub region: Option<Aabb>,
    /// Margin around the region, px.
    pub margin: f32,
    /// Group names by index, for the legend (a group without one is
    /// `group K`).
    pub names: Vec<String>,
}

impl Default for FrameStyle {
    fn default() -> Self {
        Self {
            layers: Layers::default(),
            trail_seconds: 4.0,
            region: None,
            margin: 12.0,
            names: Vec::new(),
        }
    }
}

/// Options of [`snapshot`].
#[derive(Clone, Debug, PartialEq)]
pub struct SnapshotOptions {
    /// Image width, px.
    pub width: u32,
    /// Image height, px (`None`: from the region's aspect ratio).
    pub height: Option<u32>,
    /// Drawing style.
    pub style: FrameStyle,
}

impl Default for SnapshotOptions {
    fn default() -> Self {
        Self {
            width: 1200,
            height: None,
            style: FrameStyle::default(),
        }
    }
}

/// Options of [`sheet`].
#[derive(Clone, Debug, PartialEq)]
pub struct SheetOptions {
    /// Panel times, s (`None`: six evenly spaced over the run).
    pub times: Option<Vec<Real>>,
    /// Number of panel columns.
    pub cols: usize,
    /// Width of one panel, px.
    pub panel_width: u32,
    /// Drawing style of each panel (the label layer draws the panel caption).
    pub style: FrameStyle,
    /// Title drawn above the panels (scenario, method, seed); `None` for none.
    pub title: Option<String>,
}

impl Default for SheetOptions {
    fn default() -> Self {
        Self {
            times: None,
            cols: 3,
            panel_width: 480,
            style: FrameStyle::default(),
            title: None,
        }
    }
}

/// The region a figure shows.
pub fn region_of(world: &World, style: &FrameStyle) -> Aabb {
    style.region.unwrap_or_else(|| world.bounds())
}

/// Tallest image, in widths: a region taller than this is drawn narrower,
/// centred (a 16 m × 200 km world asked for a 56 GB pixmap).
pub const MAX_ASPECT: f32 = 4.0;

/// Height of an image `width` px wide showing `region` with `margin`: the
/// region's aspect, between 8 px and [`MAX_ASPECT`] × `width`.
pub fn fitted_height(region: Aabb, width: u32, margin: f32) -> u32 {
    let s = region.max - region.min;
    let inner = (width as f32 - 2.0 * margin).max(1.0);
    ((inner * (s.y / s.x.max(1e-9)) as f32) + 2.0 * margin)
        .round()
        .clamp(8.0, (MAX_ASPECT * width as f32).max(8.0)) as u32
}

/// Index of the frame shown at time `t`: the last frame with `frame.t ≤ t`
/// (the first frame before the run starts).
pub fn frame_at(rec: &Recording, t: Real) -> usize {
    let n = rec.frames.partition_point(|f| f.t <= t + 1e-9);
    n.saturating_sub(1).min(rec.frames.len().saturating_sub(1))
}

/// Six (or `n`) evenly spaced times from the first to the last frame.
pub fn even_times(rec: &Recording, n: usize) -> Vec<Real> {
    let (t0, t1) = match (rec.frames.first(), rec.frames.last()) {
        (Some(a), Some(b)) => (a.t, b.t),
        _ => return vec![0.0; n],
    };
    if n <= 1 {
        return vec![t1];
    }
    (0..n)
        .map(|k| t0 + (t1 - t0) * k as Real / (n - 1) as Real)
        .collect()
}

/// Caption "(a) t = 12.3 s" of panel `k`.
pub fn panel_caption(k: usize, t: Real) -> String {
    let letter = (b'a' + (k % 26) as u8) as char;
    format!("({letter}) t = {t:.1} s")
}

/// Marker and line size factor for a figure `width` px wide.
fn ui_scale(width: f32) -> f32 {
    (width / 900.0).clamp(0.45, 2.5)
}

/// Static items of a frame figure: world frame, obstacles, goals.
pub fn static_items(
    world: &World,
    rec: &Recording,
    view: &View,
    layers: &Layers,
    ui: f32,
) -> Vec<Item> {
    let mut out = Vec::new();
    if layers.obstacles {
        let mut obs = Vec::new();
        let edge = Stroke::solid(palette::OBSTACLE_EDGE, 0.8 * ui);
        // A map's cells are outlined in their own colour: the seams
        // between merged cells vanish and the grid shows as it is.
        let cell_edge = Stroke::solid(palette::OBSTACLE, 0.8 * ui);
        for (i, p) in world.polygons().iter().enumerate() {
            let pts: Vec<Px> = p.pts.iter().map(|&q| view.px(q)).collect();
            let e = if i < world.grid_polygons() {
                &cell_edge
            } else {
                &edge
            };
            obs.push(Item::polygon(
                pts,
                Style::both(palette::OBSTACLE, e.clone()),
            ));
        }
        for c in world.circles() {
            obs.push(Item::circle(
                view.px(c.c),
                view.len(c.r),
                Style::fill(palette::OBSTACLE),
            ));
        }
        let b = world.bounds();
        let (x0, y0) = view.px(Vec2::new(b.min.x, b.max.y));
        let (x1, y1) = view.px(Vec2::new(b.max.x, b.min.y));
        // Obstacles reaching past the boundary are cut at it.
        let clip = Some([x0, y0, x1 - x0, y1 - y0]);
        out.push(Item::Group {
            id: "obstacles".into(),
            class: "layer obstacles".into(),
            clip,
            items: obs,
        });
        let frame = Item::Rect {
            r: [x0, y0, x1 - x0, y1 - y0],
            style: Style::stroke(Stroke::solid(palette::FRAME, 1.5 * ui)),
        };
        out.push(layer("world-bounds", vec![frame]));
    }
    if layers.goals && !rec.goals.is_empty() {
        let mut seen: Vec<(Vec2, Real)> = Vec::new();
        let mut goals = Vec::new();
        for &(c, r) in &rec.goals {
            if seen
                .iter()
                .any(|&(d, s)| (d - c).length() < 1e-6 && (s - r).abs() < 1e-6)
            {
                continue;
            }
            seen.push((c, r));
            let st = Style::both(
                palette::GOAL.fade(0.12),
                Stroke::dashed(palette::GOAL, 1.2 * ui, &[5.0 * ui, 3.0 * ui]),
            );
            goals.push(Item::circle(view.px(c), view.len(r), st));
        }
        out.push(layer("goals", goals));
    }
    out
}

/// A layer group: id and class `layer <name>`.
fn layer(name: &str, items: Vec<Item>) -> Item {
    Item::group(name, &format!("layer {name}"), items)
}

/// Drops group ids (sheets repeat layers per panel; classes stay).
fn strip_ids(items: &mut [Item]) {
    for it in items {
        if let Item::Group { id, items, .. } = it {
            id.clear();
            strip_ids(items);
        }
    }
}

fn cross(p: Px, s: f32, st: &Stroke) -> [Item; 2] {
    [
        Item::line((p.0 - s, p.1 - s), (p.0 + s, p.1 + s), st.clone()),
        Item::line((p.0 - s, p.1 + s), (p.0 + s, p.1 - s), st.clone()),
    ]
}

/// Fill of an agent body of group `g`: the group's colour, faded once the
/// agent has arrived (an agent outside its boundary gets a red ring).
pub fn agent_color(g: usize, arrived: bool) -> Rgba {
    let c = palette::group(g);
    if arrived {
        c.fade(palette::ARRIVED_ALPHA)
    } else {
        c
    }
}

/// Name of group `g`: `names[g]`, or `group g` when none is given.
pub fn group_name(names: &[String], g: usize) -> String {
    match names.get(g) {
        Some(n) if !n.is_empty() => n.clone(),
        _ => format!("group {g}"),
    }
}

/// The group of every one of `n` agents of `rec` (0 for an agent no group lists).
pub fn agent_groups(rec: &Recording, n: usize) -> Vec<usize> {
    let mut of = vec![0; n];
    for (g, info) in rec.groups.iter().enumerate() {
        for id in info.agents.clone() {
            if let Some(slot) = of.get_mut(id) {
                *slot = g;
            }
        }
    }
    of
}

/// Dynamic items of frame `fi`: trails, boundaries, sensors, nodes,
/// reference points, agents (in that painter's order).
pub fn dynamic_items(
    rec: &Recording,
    fi: usize,
    view: &View,
    style: &FrameStyle,
    ui: f32,
) -> Vec<Item> {
    let layers = &style.layers;
    let mut out = Vec::new();
    let Some(frame) = rec.frames.get(fi) else {
        return out;
    };
    let of = agent_groups(rec, frame.agents.len());
    if layers.trails && style.trail_seconds > 0.0 {
        out.push(layer(
            "trails",
            trail_items(rec, fi, view, style.trail_seconds, ui, &of),
        ));
    }
    if layers.route {
        let mut items = Vec::new();
        let st = Stroke::dashed(palette::ROUTE, 1.6 * ui, &[7.0 * ui, 4.0 * ui]);
        for gi in 0..frame.groups.len() {
            let Some(r) = rec.route_at(gi, frame.t) else {
                continue;
            };
            let pts: Vec<Px> = r.points.iter().map(|&p| view.px(p)).collect();
            for &p in &pts[1..pts.len().saturating_sub(1)] {
                items.push(Item::circle(p, 2.0 * ui, Style::fill(palette::ROUTE)));
            }
            items.push(Item::polyline(pts, st.clone()));
        }
        out.push(layer("route", items));
    }
    if layers.boundary {
        let mut items = Vec::new();
        for (gi, g) in frame.groups.iter().enumerate() {
            if g.boundary.len() < 2 {
                continue;
            }
            let col = palette::group(gi);
            let (class, stroke) = match g.boundary_kind {
                BoundaryKind::None => continue,
                BoundaryKind::Spline => ("spline", Stroke::dotted(col, 2.6 * ui, 5.0 * ui)),
                BoundaryKind::LsFit => ("ls-fit", Stroke::solid(col, 1.8 * ui)),
                BoundaryKind::Ellipse => (
                    "ellipse",
                    Stroke::dashed(col, 1.0 * ui, &[6.0 * ui, 4.0 * ui]),
                ),
            };
            let pts = g.boundary.iter().map(|&p| view.px(p)).collect();
            items.push(Item::group(
                "",
                class,
                vec![Item::polygon(pts, Style::stroke(stroke))],
            ));
        }
        out.push(layer("boundary", items));
    }
    if layers.sensors {
        let mut items = Vec::new();
        for g in &frame.groups {
            let c = view.px(g.center);
            for (i, &e) in g.sensor_ends.iter().enumerate() {
                let blocked = g.sensor_blocked.get(i).copied().unwrap_or(false);
                let col = if blocked {
                    palette::SENSOR_BLOCKED
                } else {
                    palette::SENSOR
                };
                let w = if blocked { 1.4 } else { 0.9 } * ui;
                items.push(Item::line(c, view.px(e), Stroke::solid(col, w)));
                items.push(Item::circle(view.px(e), 2.2 * ui, Style::fill(col)));
            }
        }
        out.push(layer("sensors", items));
    }
    if layers.nodes {
        let mut items = Vec::new();
        let s = 3.2 * ui;
        for g in &frame.groups {
            for &n in &g.nodes {
                let p = view.px(n);
                items.push(Item::Rect {
                    r: [p.0 - s, p.1 - s, 2.0 * s, 2.0 * s],
                    style: Style::fill(palette::NODE),
                });
            }
        }
        out.push(layer("nodes", items));
    }
    if layers.refs {
        let mut items = Vec::new();
        let st = Stroke::solid(palette::REF, 1.2 * ui);
        for g in &frame.groups {
            for &r in &g.refs {
                items.extend(cross(view.px(r), 2.8 * ui, &st));
            }
        }
        out.push(layer("refs", items));
    }
    if layers.agents {
        out.extend(agent_items(rec, frame, view, ui, &of));
    }
    if layers.arrows {
        let items = frame
            .groups
            .iter()
            .enumerate()
            .map(|(gi, g)| heading_arrow(view.px(g.center), g.heading, gi, ui))
            .collect();
        out.push(layer("arrows", items));
    }
    out
}

/// An arrow from a formation's centre `c` along `heading`, in its group's
/// colour with a dark outline: where the formation is going.
fn heading_arrow(c: Px, heading: Real, g: usize, ui: f32) -> Item {
    let (len, half, head) = (22.0 * ui, 2.2 * ui, 8.0 * ui);
    let (dx, dy) = (heading.cos() as f32, -(heading.sin() as f32));
    let (nx, ny) = (-dy, dx);
    let at = |along: f32, across: f32| {
        (
            c.0 + dx * along + nx * across,
            c.1 + dy * along + ny * across,
        )
    };
    let pts = vec![
        at(0.0, half),
        at(len - head, half),
        at(len - head, 2.6 * half),
        at(len, 0.0),
        at(len - head, -2.6 * half),
        at(len - head, -half),
        at(0.0, -half),
    ];
    Item::polygon(
        pts,
        Style::both(palette::group(g), Stroke::solid(palette::INK, 0.9 * ui)),
    )
}

/// Body ellipses (group `agents`, one ellipse per agent) and heading ticks
/// (group `headings`).
fn agent_items(rec: &Recording, frame: &Frame, view: &View, ui: f32, of: &[usize]) -> Vec<Item> {
    // Each group's robots at their own size, kept visible at small scales.
    let min = 2.2 * ui;
    let radii = |(a, b): (Real, Real)| {
        let (mut rx, mut ry) = (view.len(a).max(min), view.len(b).max(min * 0.65));
        if a == b {
            ry = rx;
        } else if ry >= rx {
            rx = ry * 1.01;
        }
        (rx, ry)
    };
    let default = radii(rec.body);
    let sizes: Vec<_> = rec
        .groups
        .iter()
        .map(|g| (g.agents.clone(), radii(g.body)))
        .collect();
    let mut bodies = Vec::with_capacity(frame.agents.len());
    let mut ticks = Vec::with_capacity(frame.agents.len());
    let edge = Stroke::solid(palette::AGENT_EDGE, 0.9 * ui);
    let ring = Stroke::solid(palette::AGENT_OUTSIDE, 2.2 * ui);
    for (id, s) in frame.agents.iter().enumerate() {
        let (rx, ry) = sizes
            .iter()
            .find(|(r, _)| r.contains(&id))
            .map_or(default, |g| g.1);
        let c = view.px(Vec2::new(s.x, s.y));
        let g = of.get(id).copied().unwrap_or(0);
        let fill = agent_color(g, s.arrived);
        let outline = if s.outside { &ring } else { &edge };
        bodies.push(Item::Ellipse {
            c,
            rx,
            ry,
            rot_deg: -(s.theta.to_degrees() as f32),
            style: Style::both(fill, outline.clone()),
        });
        let h = unit(s.theta);
        let l = rx * 1.7;
        ticks.push(Item::line(
            c,
            (c.0 + h.x as f32 * l, c.1 - h.y as f32 * l),
            Stroke::solid(palette::AGENT_EDGE, 1.3 * ui),
        ));
    }
    vec![layer("agents", bodies), layer("headings", ticks)]
}

/// Fading trails: each agent's path over the last `secs`, split into bands
/// of rising opacity.
fn trail_items(
    rec: &Recording,
    fi: usize,
    view: &View,
    secs: Real,
    ui: f32,
    of: &[usize],
) -> Vec<Item> {
    const BANDS: usize = 6;
    let now = rec.frames[fi].t;
    let start = rec.frames[..=fi].partition_point(|f| f.t < now - secs);
    let span = &rec.frames[start..=fi];
    let mut out = Vec::new();
    if span.len() < 2 {
        return out;
    }
    let n_agents = rec.frames[fi].agents.len();
    for id in 0..n_agents {
        let pts: Vec<(Real, Px)> = span
            .iter()
            .filter_map(|f| {
                f.agents
                    .get(id)
                    .map(|s| (f.t, view.px(Vec2::new(s.x, s.y))))
            })
            .collect();
        if pts.len() < 2 {
            continue;
        }
        for band in 0..BANDS {
            let lo = now - secs * (BANDS - band) as Real / BANDS as Real;
            let hi = now - secs * (BANDS - band - 1) as Real / BANDS as Real;
            // Include the point before the band so consecutive bands join.
            let first = pts.partition_point(|p| p.0 < lo).saturating_sub(1);
            let last = pts.partition_point(|p| p.0 <= hi + 1e-9);
            if last <= first + 1 {
                continue;
            }
            let alpha = 0.12 + 0.75 * (band + 1) as f32 / BANDS as f32;
            let poly: Vec<Px> = pts[first..last].iter().map(|p| p.1).collect();
            out.push(Item::polyline(
                poly,
                Stroke::solid(
                    palette::group(of.get(id).copied().unwrap_or(0)).fade(alpha),
                    1.4 * ui,
                ),
            ));
        }
    }
    out
}

/// Items of one frame figure fitted into `rect`, with an optional caption.
pub fn frame_figure(
    world: &World,
    rec: &Recording,
    fi: usize,
    view: &View,
    style: &FrameStyle,
    ui: f32,
) -> Vec<Item> {
    let mut items = static_items(world, rec, view, &style.layers, ui);
    items.extend(dynamic_items(rec, fi, view, style, ui));
    items
}

/// Height of the sheet's title band, px (0 without a title).
fn title_band(opts: &SheetOptions, panel_width: u32) -> u32 {
    if opts.title.is_some() {
        (30.0 * ui_scale(panel_width as f32 * 1.6)).round() as u32
    } else {
        0
    }
}

/// Height of the band under a figure that holds its scale bar and
/// legend (never over the scene), px, for the figure scale `ui`.
pub fn footer_height(ui: f32) -> f32 {
    (26.0 * ui).round()
}

/// Length of the scale bar of `view`, m: the largest of 0.1 m … 50 m
/// that fits a quarter of the scene's width (0.1 m when none does).
pub fn scale_length(view: &View) -> Real {
    let w = view.rect()[2];
    [0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0]
        .into_iter()
        .rev()
        .find(|&m| view.len(m) <= 0.25 * w)
        .unwrap_or(0.1)
}

/// The footer in the band `band` = (x, y, w, h) under a figure: a scale
/// bar of `view` at the left ("1 m"), the group legend at the right
/// (colour and name of each of `groups` groups; with more than eight,
/// their count, since colours repeat), and what faded bodies and red
/// rings mean when `states` is set.
pub fn footer(
    view: &View,
    band: [f32; 4],
    names: &[String],
    groups: usize,
    states: bool,
    ui: f32,
) -> Item {
    let [x, y, w, h] = band;
    let ink = palette::INK;
    let metres = scale_length(view);
    let len = view.len(metres);
    let (x0, y0) = (x + 12.0 * ui, y + h * 0.5);
    let tick = 4.0 * ui;
    let size = 13.0 * ui;
    let mut items = vec![
        Item::line((x0, y0), (x0 + len, y0), Stroke::solid(ink, 2.0 * ui)),
        Item::line(
            (x0, y0 - tick),
            (x0, y0 + tick),
            Stroke::solid(ink, 1.5 * ui),
        ),
        Item::line(
            (x0 + len, y0 - tick),
            (x0 + len, y0 + tick),
            Stroke::solid(ink, 1.5 * ui),
        ),
        Item::text(
            (x0 + len + 5.0 * ui, y0 + 4.0 * ui),
            size,
            Anchor::Start,
            ink,
            format!("{metres} m"),
        ),
    ];
    let scale = Item::group("scale", "scale", std::mem::take(&mut items));
    // The legend, right-aligned: entries from the right edge leftwards.
    let text_w = |t: &str| super::font::text_width(t, size);
    let mut right = x + w - 10.0 * ui;
    let left_limit = x0 + len + 5.0 * ui + text_w(&format!("{metres} m")) + 16.0 * ui;
    let mut entries: Vec<(Option<usize>, String)> = Vec::new();
    if groups > 8 {
        entries.push((None, format!("{groups} formations (8 colours, repeating)")));
    } else if groups > 1 {
        entries.extend((0..groups).map(|g| (Some(g), group_name(names, g))));
    }
    if states {
        entries.push((None, "faded: arrived, red ring: outside boundary".into()));
    }
    for (g, text) in entries.into_iter().rev() {
        let tw = text_w(&text);
        let sw = if g.is_some() { 14.0 * ui } else { 0.0 };
        let start = right - tw - sw;
        if start < left_limit {
            break;
        }
        if let Some(g) = g {
            items.push(Item::circle(
                (start + 5.0 * ui, y0),
                5.0 * ui,
                Style::both(palette::group(g), Stroke::solid(ink, 0.8 * ui)),
            ));
        }
        items.push(Item::text(
            (start + sw, y0 + 4.0 * ui),
            size,
            Anchor::Start,
            ink,
            text,
        ));
        right = start - 16.0 * ui;
    }
    Item::group(
        "footer",
        "footer",
        vec![scale, Item::group("legend", "legend", items)],
    )
}

/// The view a snapshot of `width` × `height` uses.
pub fn snapshot_view(world: &World, opts: &SnapshotOptions) -> (View, u32, u32) {
    let region = region_of(world, &opts.style);
    let foot = snapshot_footer(opts);
    let h = opts.height.unwrap_or_else(|| {
        fitted_height(region, opts.width, opts.style.margin) + label_band(opts) + foot as u32
    });
    let top = label_band(opts) as f32;
    let view = View::fit(
        region,
        [
            0.0,
            top,
            opts.width as f32,
            (h as f32 - top - foot).max(1.0),
        ],
        opts.style.margin,
    );
    (view, opts.width, h)
}

/// Height of a snapshot's footer (scale bar, legend), px: none without
/// the obstacle layer.
fn snapshot_footer(opts: &SnapshotOptions) -> f32 {
    if opts.style.layers.obstacles {
        footer_height(ui_scale(opts.width as f32))
    } else {
        0.0
    }
}

fn label_band(opts: &SnapshotOptions) -> u32 {
    if opts.style.layers.label {
        (26.0 * ui_scale(opts.width as f32)).round() as u32
    } else {
        0
    }
}

/// One frame (index `fi`, clamped) as a figure.
pub fn snapshot(world: &World, rec: &Recording, fi: usize, opts: &SnapshotOptions) -> Scene {
    let (view, w, h) = snapshot_view(world, opts);
    let ui = ui_scale(w as f32);
    let mut scene = Scene::new(w, h);
    if rec.frames.is_empty() {
        scene.items = static_items(world, rec, &view, &opts.style.layers, ui);
        return scene;
    }
    let fi = fi.min(rec.frames.len() - 1);
    let top = label_band(opts) as f32;
    let foot = snapshot_footer(opts);
    let items = frame_figure(world, rec, fi, &view, &opts.style, ui);
    scene.push(Item::Group {
        id: "figure".into(),
        class: "figure".into(),
        clip: Some([0.0, top, w as f32, h as f32 - top - foot]),
        items,
    });
    if foot > 0.0 {
        let band = [0.0, h as f32 - foot, w as f32, foot];
        let groups = rec.group_infos().len().max(rec.frames[fi].groups.len());
        scene.push(footer(&view, band, &opts.style.names, groups, true, ui));
    }
    if opts.style.layers.label {
        let size = 16.0 * ui;
        let f = &rec.frames[fi];
        let end = rec.frames.last().map_or(f.t, |l| l.t);
        let txt = format!(
            "t = {:.1} / {:.1} s   step {}   agents {}",
            f.t,
            end,
            f.step,
            f.agents.len()
        );
        scene.push(layer(
            "label",
            vec![Item::text(
                (opts.style.margin, 19.0 * ui),
                size,
                Anchor::Start,
                palette::INK,
                txt,
            )],
        ));
    }
    scene
}

/// Layout of a sheet: (panel width, panel height incl. caption, caption height, rows).
fn sheet_layout(world: &World, opts: &SheetOptions, n: usize) -> (u32, u32, u32, usize) {
    let ui = ui_scale(opts.panel_width as f32 * 1.6);
    let cap = if opts.style.layers.label {
        (24.0 * ui).round() as u32
    } else {
        0
    };
    let region = region_of(world, &opts.style);
    let ph = fitted_height(region, opts.panel_width, opts.style.margin) + cap;
    let cols = opts.cols.max(1);
    (opts.panel_width, ph, cap, n.div_ceil(cols))
}

/// Per-panel views of a sheet (for tests): one `View` per panel time.
pub fn sheet_views(
    world: &World,
    rec: &Recording,
    opts: &SheetOptions,
) -> Vec<(View, usize, Real)> {
    let times = opts.times.clone().unwrap_or_else(|| even_times(rec, 6));
    let (pw, ph, cap, _) = sheet_layout(world, opts, times.len());
    let cols = opts.cols.max(1);
    let region = region_of(world, &opts.style);
    times
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            let (c, r) = ((k % cols) as f32, (k / cols) as f32);
            let band = title_band(opts, pw) as f32;
            let rect = [
                c * pw as f32,
                r * ph as f32 + band,
                pw as f32,
                (ph - cap) as f32,
            ];
            (
                View::fit(region, rect, opts.style.margin),
                frame_at(rec, t),
                t,
            )
        })
        .collect()
}

/// A time-lapse sheet: panels at the chosen times in a grid, captioned
/// "(a) t = … s", "(b) …".
pub fn sheet(world: &World, rec: &Recording, opts: &SheetOptions) -> Scene {
    let views = sheet_views(world, rec, opts);
    let (pw, ph, cap, rows) = sheet_layout(world, opts, views.len());
    let cols = opts.cols.max(1).min(views.len().max(1));
    let ui = ui_scale(pw as f32 * 1.6);
    let band = title_band(opts, pw);
    let foot = if opts.style.layers.obstacles {
        footer_height(ui)
    } else {
        0.0
    };
    let mut scene = Scene::new(pw * cols as u32, ph * rows as u32 + band + foot as u32);
    if let Some(title) = &opts.title {
        let pos = (pw as f32 * cols as f32 * 0.5, band as f32 * 0.72);
        scene.push(Item::group(
            "title",
            "title",
            vec![Item::text(
                pos,
                17.0 * ui,
                Anchor::Middle,
                palette::INK,
                title.clone(),
            )],
        ));
    }
    let mut style = opts.style.clone();
    style.layers.label = false;
    for (k, (view, fi, t)) in views.iter().enumerate() {
        let (c, r) = ((k % cols) as f32, (k / cols) as f32);
        let (x, y) = (c * pw as f32, r * ph as f32 + band as f32);
        let mut items = if rec.frames.is_empty() {
            static_items(world, rec, view, &style.layers, ui)
        } else {
            frame_figure(world, rec, *fi, view, &style, ui)
        };
        strip_ids(&mut items);
        let mut items = vec![Item::Group {
            id: String::new(),
            class: "figure".into(),
            clip: Some([x, y, pw as f32, (ph - cap) as f32]),
            items,
        }];
        if opts.style.layers.label {
            let txt = panel_caption(k, *t);
            let pos = (x + pw as f32 * 0.5, y + ph as f32 - cap as f32 * 0.3);
            items.push(Item::group(
                "",
                "caption",
                vec![Item::text(
                    pos,
                    15.0 * ui,
                    Anchor::Middle,
                    palette::INK,
                    txt,
                )],
            ));
        }
        let letter = (b'a' + (k % 26) as u8) as char;
        scene.push(Item::Group {
            id: format!("panel-{letter}"),
            class: "panel".into(),
            clip: None,
            items,
        });
    }
    if let (true, Some((view, fi, _))) = (foot > 0.0, views.first()) {
        let w = scene.width as f32;
        let y = scene.height as f32 - foot;
        let groups = rec
            .group_infos()
            .len()
            .max(rec.frames.get(*fi).map_or(0, |f| f.groups.len()));
        scene.push(footer(
            view,
            [0.0, y, w, foot],
            &opts.style.names,
            groups,
            true,
            ui,
        ));
    }
    scene
}
