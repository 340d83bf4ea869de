//! Time-series line plots and bar charts, drawn with the scene back ends.

use super::scene::{Anchor, Item, Px, Rgba, Scene, Stroke, Style, palette};
use crate::math::{Pose, Real, Vec2};
use crate::sim::record::{Frame, Recording};

/// One line of a plot.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Series {
    /// Legend name.
    pub name: String,
    /// (x, y) points in x order.
    pub points: Vec<(Real, Real)>,
    /// An interval band around the line: (x, low, high) in x order
    /// (empty: none), drawn in the line's colour, translucent.
    pub band: Vec<(Real, Real, Real)>,
}

/// A line plot description.
#[derive(Clone, Debug, PartialEq)]
pub struct LinePlot {
    /// Title above the plot.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Lines.
    pub series: Vec<Series>,
    /// Fixed y range (`None`: from the data, including 0 when close).
    pub y_range: Option<(Real, Real)>,
    /// x ticks at these positions with these labels (`None`: numeric
    /// ticks), e.g. for categories at 0, 1, 2.
    pub x_ticks: Option<Vec<(Real, String)>>,
    /// Size, px.
    pub size: (u32, u32),
}

/// Per-frame metrics of a run.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RunMetrics {
    /// Frame times, s.
    pub t: Vec<Real>,
    /// Agents not outside their boundary.
    pub inside: Vec<Real>,
    /// Travel-phase order parameter |mean unit heading| (moving agents not
    /// on their goal circle).
    pub order: Vec<Real>,
    /// Mean forward speed, m/s.
    pub mean_speed: Vec<Real>,
    /// Formation area ratio per group: `area[g][frame]`.
    pub area: Vec<Vec<Real>>,
}

impl RunMetrics {
    /// Appends frame `f`'s measures.
    pub fn push(&mut self, f: &Frame) {
        if self.area.len() < f.groups.len() {
            let n = self.t.len();
            self.area.resize(f.groups.len(), vec![Real::NAN; n]);
        }
        self.t.push(f.t);
        self.inside
            .push(f.agents.iter().filter(|a| !a.outside).count() as Real);
        let n = f.agents.len().max(1) as Real;
        // One formula for the order parameter: the metrics module's travel
        // phase (moving agents not on their goal circle; NaN, drawn as a
        // gap, while nobody travels).
        let poses: Vec<Pose> = f
            .agents
            .iter()
            .map(|a| Pose::new(Vec2::new(a.x, a.y), a.theta))
            .collect();
        let speeds: Vec<Real> = f.agents.iter().map(|a| a.v).collect();
        let on_goal: Vec<bool> = f.agents.iter().map(|a| a.arrived).collect();
        let moving = crate::metrics::MetricsParams::default().moving_speed_mps;
        self.order.push(
            crate::metrics::travel_order_parameter(&poses, &speeds, &on_goal, moving)
                .unwrap_or(Real::NAN),
        );
        self.mean_speed
            .push(f.agents.iter().map(|a| a.v).sum::<Real>() / n);
        for (g, a) in self.area.iter_mut().enumerate() {
            a.push(f.groups.get(g).map_or(Real::NAN, |s| s.area_ratio));
        }
    }

    /// Number of frames held.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no frame is held.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Keeps every other frame (the first, third, …): how a streamed run
    /// keeps its plots within a fixed number of points.
    pub fn halve(&mut self) {
        fn every_other(v: &mut Vec<Real>) {
            let mut i = 0;
            v.retain(|_| {
                i += 1;
                i % 2 == 1
            });
        }
        every_other(&mut self.t);
        every_other(&mut self.inside);
        every_other(&mut self.order);
        every_other(&mut self.mean_speed);
        self.area.iter_mut().for_each(every_other);
    }
}

/// Computes [`RunMetrics`] from a recording.
pub fn run_metrics(rec: &Recording) -> RunMetrics {
    let mut m = RunMetrics::default();
    for f in &rec.frames {
        m.push(f);
    }
    m
}

/// The standard plots of a run: (file stem, figure).
pub fn run_plots(rec: &Recording) -> Vec<(&'static str, Scene)> {
    let agents = rec.frames.iter().map(|f| f.agents.len()).max().unwrap_or(0);
    plots_of(&run_metrics(rec), agents)
}

/// The standard plots of the measures `m` of a run of `agents` agents.
pub fn plots_of(m: &RunMetrics, agents: usize) -> Vec<(&'static str, Scene)> {
    let zip = |y: &[Real]| {
        m.t.iter()
            .copied()
            .zip(y.iter().copied())
            .filter(|p| p.1.is_finite())
            .collect::<Vec<_>>()
    };
    let one = |name: &str, y: &[Real]| {
        vec![Series {
            name: name.into(),
            points: zip(y),
            ..Series::default()
        }]
    };
    let n = agents as Real;
    let size = (640, 400);
    let mk = |title: &str, y_label: &str, series, y_range| LinePlot {
        title: title.into(),
        x_label: "time (s)".into(),
        y_label: y_label.into(),
        series,
        y_range,
        x_ticks: None,
        size,
    };
    let area: Vec<Series> = m
        .area
        .iter()
        .enumerate()
        .map(|(g, a)| Series {
            name: format!("group {g}"),
            points: zip(a),
            ..Series::default()
        })
        .collect();
    vec![
        (
            "plot_inside",
            line_plot(&mk(
                "Agents inside the boundary",
                "agents",
                one("inside", &m.inside),
                Some((0.0, n.max(1.0) * 1.06)),
            )),
        ),
        (
            "plot_order",
            line_plot(&mk(
                "Order parameter (travelling agents)",
                "|mean heading|",
                one("order", &m.order),
                Some((0.0, 1.05)),
            )),
        ),
        (
            "plot_speed",
            line_plot(&mk(
                "Mean speed",
                "speed (m/s)",
                one("mean speed", &m.mean_speed),
                None,
            )),
        ),
        (
            "plot_area",
            line_plot(&mk("Formation area ratio", "area / nominal", area, None)),
        ),
    ]
}

/// "Nice" tick positions covering [lo, hi] with about `n` steps.
pub fn nice_ticks(lo: Real, hi: Real, n: usize) -> Vec<Real> {
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    };
    let raw = (hi - lo) / n.max(1) as Real;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let step = mag
        * if f < 1.5 {
            1.0
        } else if f < 3.0 {
            2.0
        } else if f < 7.0 {
            5.0
        } else {
            10.0
        };
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as Real * step).collect()
}

fn tick_label(v: Real, step: Real) -> String {
    let d = if step >= 1.0 {
        0
    } else {
        (-step.log10().floor()) as usize
    };
    let s = format!("{:.*}", d, v);
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// Plot frame: returns the scene with title and axes and a mapping closure's
/// parameters (plot rect x, y, w, h).
fn axes_frame(scene: &mut Scene, title: &str, x_label: &str, y_label: &str) -> [f32; 4] {
    let (w, h) = (scene.width as f32, scene.height as f32);
    let (l, r, t, b) = (72.0, 20.0, 40.0, 52.0);
    scene.push(Item::group(
        "title",
        "title",
        vec![Item::text(
            (w * 0.5, 26.0),
            17.0,
            Anchor::Middle,
            palette::INK,
            title,
        )],
    ));
    scene.push(Item::group(
        "labels",
        "labels",
        vec![
            Item::text(
                (l + (w - l - r) * 0.5, h - 12.0),
                13.0,
                Anchor::Middle,
                palette::INK,
                x_label,
            ),
            Item::Text {
                pos: (20.0, t + (h - t - b) * 0.5),
                size: 13.0,
                anchor: Anchor::Middle,
                color: palette::INK,
                rot_deg: -90.0,
                text: y_label.into(),
            },
        ],
    ));
    [l, t, w - l - r, h - t - b]
}

/// Draws a line plot.
pub fn line_plot(p: &LinePlot) -> Scene {
    let mut scene = Scene::new(p.size.0, p.size.1);
    let [px, py, pw, ph] = axes_frame(&mut scene, &p.title, &p.x_label, &p.y_label);
    let all = || {
        p.series.iter().flat_map(|s| {
            s.points
                .iter()
                .copied()
                .chain(s.band.iter().flat_map(|&(x, lo, hi)| [(x, lo), (x, hi)]))
        })
    };
    let (mut x0, mut x1) = all().fold((Real::INFINITY, Real::NEG_INFINITY), |a, q| {
        (a.0.min(q.0), a.1.max(q.0))
    });
    if !x0.is_finite() {
        (x0, x1) = (0.0, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let (y0, y1) = p.y_range.unwrap_or_else(|| {
        let (mut a, mut b) = all().fold((Real::INFINITY, Real::NEG_INFINITY), |a, q| {
            (a.0.min(q.1), a.1.max(q.1))
        });
        if !a.is_finite() {
            (a, b) = (0.0, 1.0);
        }
        if a > 0.0 && a < 0.5 * b {
            a = 0.0;
        }
        let pad = ((b - a) * 0.08).max(1e-3 * b.abs().max(1.0));
        (a - if a == 0.0 { 0.0 } else { pad }, b + pad)
    });
    let mx = |x: Real| px + ((x - x0) / (x1 - x0)) as f32 * pw;
    let my = |y: Real| py + ph - ((y - y0) / (y1 - y0).max(1e-12)) as f32 * ph;
    let mut grid = Vec::new();
    let mut ticks = Vec::new();
    let ink = Stroke::solid(palette::INK, 1.0);
    let xt: Vec<(Real, String)> = p.x_ticks.clone().unwrap_or_else(|| {
        let xt = nice_ticks(x0, x1, 6);
        let xs = if xt.len() > 1 { xt[1] - xt[0] } else { 1.0 };
        xt.into_iter().map(|x| (x, tick_label(x, xs))).collect()
    });
    for (x, label) in xt {
        let xx = mx(x);
        grid.push(Item::line(
            (xx, py),
            (xx, py + ph),
            Stroke::solid(palette::GRID, 1.0),
        ));
        ticks.push(Item::line((xx, py + ph), (xx, py + ph + 5.0), ink.clone()));
        ticks.push(Item::text(
            (xx, py + ph + 19.0),
            12.0,
            Anchor::Middle,
            palette::INK,
            label,
        ));
    }
    y_ticks((y0, y1), (px, pw), &my, &mut grid, &mut ticks);
    scene.push(Item::group("grid", "grid", grid));
    let mut lines = Vec::new();
    for (i, s) in p.series.iter().enumerate() {
        let col = palette::SERIES[i % palette::SERIES.len()];
        if !s.band.is_empty() {
            let upper = s
                .band
                .iter()
                .map(|&(x, _, hi)| (mx(x), my(hi.clamp(y0, y1))));
            let lower = s
                .band
                .iter()
                .rev()
                .map(|&(x, lo, _)| (mx(x), my(lo.clamp(y0, y1))));
            lines.push(Item::polygon(
                upper.chain(lower).collect(),
                Style::fill(Rgba { a: 56, ..col }),
            ));
        }
        let pts: Vec<Px> = s
            .points
            .iter()
            .map(|&(x, y)| (mx(x), my(y.clamp(y0, y1))))
            .collect();
        lines.push(Item::group(
            "",
            "series",
            vec![Item::polyline(pts, Stroke::solid(col, 1.8))],
        ));
    }
    scene.push(Item::group("series", "series-set", lines));
    let axes = vec![Item::polyline(
        vec![(px, py), (px, py + ph), (px + pw, py + ph)],
        Stroke {
            round: false,
            ..ink
        },
    )];
    scene.push(Item::group(
        "axes",
        "axes",
        axes.into_iter().chain(ticks).collect(),
    ));
    if p.series.len() > 1 {
        scene.push(legend(
            p.series.iter().map(|s| s.name.as_str()),
            px + pw - 130.0,
            py + 8.0,
        ));
    }
    scene
}

fn legend<'a>(names: impl Iterator<Item = &'a str>, x: f32, y: f32) -> Item {
    let mut items = Vec::new();
    for (i, n) in names.enumerate() {
        let col = palette::SERIES[i % palette::SERIES.len()];
        let yy = y + 10.0 + i as f32 * 18.0;
        items.push(Item::line((x, yy), (x + 22.0, yy), Stroke::solid(col, 2.5)));
        items.push(Item::text(
            (x + 28.0, yy + 4.0),
            12.0,
            Anchor::Start,
            palette::INK,
            n,
        ));
    }
    Item::group("legend", "legend", items)
}

/// A bar chart of one value per category, with optional ± error bars.
pub fn bar_chart<S: AsRef<str>>(
    title: &str,
    categories: &[S],
    values: &[Real],
    errors: Option<&[Real]>,
) -> Scene {
    let n = categories.len().min(values.len());
    let mut scene = Scene::new((160 + 90 * n as u32).max(420), 400);
    let [px, py, pw, ph] = axes_frame(&mut scene, title, "", "");
    let err = |i: usize| errors.and_then(|e| e.get(i)).copied().unwrap_or(0.0).abs();
    let top = (0..n).map(|i| values[i] + err(i)).fold(0.0, Real::max);
    let bot = (0..n).map(|i| values[i] - err(i)).fold(0.0, Real::min);
    let top = if top <= bot {
        bot + 1.0
    } else {
        top + (top - bot) * 0.08
    };
    let my = |y: Real| py + ph - ((y - bot) / (top - bot)) as f32 * ph;
    let ink = Stroke::solid(palette::INK, 1.0);
    let mut grid = Vec::new();
    let mut axes = vec![Item::polyline(
        vec![(px, py), (px, py + ph), (px + pw, py + ph)],
        Stroke {
            round: false,
            ..ink.clone()
        },
    )];
    y_ticks((bot, top), (px, pw), &my, &mut grid, &mut axes);
    scene.push(Item::group("grid", "grid", grid));
    let slot = pw / n.max(1) as f32;
    let mut bars = Vec::new();
    let mut errs = Vec::new();
    for i in 0..n {
        let col: Rgba = palette::SERIES[i % palette::SERIES.len()];
        let cx = px + slot * (i as f32 + 0.5);
        let bw = slot * 0.6;
        let (ya, yb) = (my(values[i].max(0.0)), my(values[i].min(0.0)));
        bars.push(Item::Rect {
            r: [cx - bw * 0.5, ya, bw, (yb - ya).max(0.5)],
            style: Style::both(col, Stroke::solid(palette::INK, 0.8)),
        });
        axes.push(Item::text(
            (cx, py + ph + 19.0),
            12.0,
            Anchor::Middle,
            palette::INK,
            categories[i].as_ref(),
        ));
        let e = err(i);
        if e > 0.0 {
            let (e0, e1) = (my(values[i] - e), my(values[i] + e));
            let st = Stroke::solid(palette::INK, 1.3);
            errs.push(Item::line((cx, e0), (cx, e1), st.clone()));
            errs.push(Item::line((cx - 6.0, e0), (cx + 6.0, e0), st.clone()));
            errs.push(Item::line((cx - 6.0, e1), (cx + 6.0, e1), st));
        }
    }
    scene.push(Item::group("bars", "bars", bars));
    scene.push(Item::group("errors", "errors", errs));
    scene.push(Item::group("axes", "axes", axes));
    scene
}

/// Horizontal grid lines, tick marks and labels for a y axis spanning
/// `range`, at the plot's left edge `px` with width `pw` (pixels).
fn y_ticks(
    range: (Real, Real),
    (px, pw): (f32, f32),
    my: &dyn Fn(Real) -> f32,
    grid: &mut Vec<Item>,
    ticks: &mut Vec<Item>,
) {
    let ink = Stroke::solid(palette::INK, 1.0);
    let yt = nice_ticks(range.0, range.1, 5);
    let ys = if yt.len() > 1 { yt[1] - yt[0] } else { 1.0 };
    for &y in &yt {
        let yy = my(y);
        grid.push(Item::line(
            (px, yy),
            (px + pw, yy),
            Stroke::solid(palette::GRID, 1.0),
        ));
        ticks.push(Item::line((px - 5.0, yy), (px, yy), ink.clone()));
        ticks.push(Item::text(
            (px - 8.0, yy + 4.0),
            12.0,
            Anchor::End,
            palette::INK,
            tick_label(y, ys),
        ));
    }
}
