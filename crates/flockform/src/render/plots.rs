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
    plots_of(&run_metrics(rec), agents, &[])
}

/// The standard plots of the measures `m` of a run of `agents` agents,
/// the area ratio per group named by `names` (`group K` without one).
pub fn plots_of(m: &RunMetrics, agents: usize, names: &[String]) -> Vec<(&'static str, Scene)> {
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
            name: super::snapshot::group_name(names, g),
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

/// Most lines a plot draws one by one; more become a summary band.
pub const MAX_LINES: usize = 8;

/// The median and range over `series` at every x any of them has:
/// (x, median, min, max), in x order.
pub fn summary_band(series: &[Series]) -> Vec<(Real, Real, Real, Real)> {
    let mut at: Vec<(Real, Real)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    at.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut out = Vec::new();
    let mut i = 0;
    while i < at.len() {
        let j = i + at[i..].iter().take_while(|p| p.0 == at[i].0).count();
        let ys: Vec<Real> = at[i..j].iter().map(|p| p.1).collect();
        let n = ys.len();
        let median = if n % 2 == 1 {
            ys[n / 2]
        } else {
            0.5 * (ys[n / 2 - 1] + ys[n / 2])
        };
        out.push((at[i].0, median, ys[0], ys[n - 1]));
        i = j;
    }
    out
}

/// Width of the legend column right of the data, px (0 for one line).
fn legend_width(p: &LinePlot) -> f32 {
    if p.series.len() <= 1 {
        return 0.0;
    }
    let names: Vec<String> = if p.series.len() > MAX_LINES {
        band_names(p.series.len()).to_vec()
    } else {
        p.series.iter().map(|s| s.name.clone()).collect()
    };
    let w = names
        .iter()
        .map(|n| super::font::text_width(n, 12.0))
        .fold(0.0, f32::max);
    (w + 44.0).min(0.4 * p.size.0 as f32)
}

fn band_names(n: usize) -> [String; 2] {
    [format!("median of {n} groups"), "range (min to max)".into()]
}

/// Draws a line plot: one line per series, or for more than
/// [`MAX_LINES`] a summary band (the median line over the min–max range);
/// the legend, when there is more than one series, right of the data.
pub fn line_plot(p: &LinePlot) -> Scene {
    let mut scene = Scene::new(p.size.0, p.size.1);
    let [px, py, pw, ph] = axes_frame(&mut scene, &p.title, &p.x_label, &p.y_label);
    let lw = legend_width(p);
    let pw = pw - lw;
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
    let banded = p.series.len() > MAX_LINES;
    if banded {
        let band = summary_band(&p.series);
        let col = palette::SERIES[0];
        let mut poly: Vec<Px> = band
            .iter()
            .map(|b| (mx(b.0), my(b.3.clamp(y0, y1))))
            .collect();
        poly.extend(band.iter().rev().map(|b| (mx(b.0), my(b.2.clamp(y0, y1)))));
        lines.push(Item::group(
            "",
            "range",
            vec![Item::polygon(poly, Style::fill(col.fade(0.25)))],
        ));
        let median = band
            .iter()
            .map(|b| (mx(b.0), my(b.1.clamp(y0, y1))))
            .collect();
        lines.push(Item::group(
            "",
            "series median",
            vec![Item::polyline(median, Stroke::solid(col, 1.8))],
        ));
    } else {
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
                    Style::fill(col.fade(0.22)),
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
    if banded {
        let [median, range] = band_names(p.series.len());
        let (x, y) = (px + pw + 14.0, py + 18.0);
        let col = palette::SERIES[0];
        scene.push(Item::group(
            "legend",
            "legend",
            vec![
                Item::line((x, y), (x + 22.0, y), Stroke::solid(col, 2.5)),
                Item::text(
                    (x + 28.0, y + 4.0),
                    12.0,
                    Anchor::Start,
                    palette::INK,
                    median,
                ),
                Item::Rect {
                    r: [x, y + 12.0, 22.0, 12.0],
                    style: Style::fill(col.fade(0.25)),
                },
                Item::text(
                    (x + 28.0, y + 22.0),
                    12.0,
                    Anchor::Start,
                    palette::INK,
                    range,
                ),
            ],
        ));
    } else if p.series.len() > 1 {
        scene.push(legend(
            p.series.iter().map(|s| s.name.as_str()),
            px + pw + 14.0,
            py + 8.0,
            lw - 14.0,
        ));
    }
    scene
}

/// A legend column at (x, y), `w` px wide: a line of each series' colour
/// and its name, names cut with "…" to fit.
fn legend<'a>(names: impl Iterator<Item = &'a str>, x: f32, y: f32, w: f32) -> Item {
    let mut items = Vec::new();
    for (i, n) in names.enumerate() {
        let col = palette::SERIES[i % palette::SERIES.len()];
        let yy = y + 10.0 + i as f32 * 18.0;
        items.push(Item::line((x, yy), (x + 22.0, yy), Stroke::solid(col, 2.5)));
        let mut text: String = n.to_string();
        while text.chars().count() > 1 && super::font::text_width(&text, 12.0) > w - 28.0 {
            text.pop();
            text.pop();
            text.push('\u{2026}');
        }
        items.push(Item::text(
            (x + 28.0, yy + 4.0),
            12.0,
            Anchor::Start,
            palette::INK,
            text,
        ));
    }
    Item::group("legend", "legend", items)
}

/// One bar of a [`BarChart`].
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Bar {
    /// The bar's height (`None`: undefined, drawn as "n/a", no bar).
    pub value: Option<Real>,
    /// Lower end of its error bar (`None` with `hi`: no error bar).
    pub lo: Option<Real>,
    /// Upper end of its error bar.
    pub hi: Option<Real>,
    /// Runs behind the value, written under the bar when the bars' n differ.
    pub n: usize,
}

/// A bar chart described for a paper: axis labels (the y label with its
/// unit), and a note saying what the bars and error bars are.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct BarChart {
    /// Title above the chart.
    pub title: String,
    /// Label of the value axis, with its unit ("time to goal (s)").
    pub y_label: String,
    /// Label of the category axis ("method").
    pub x_label: String,
    /// What the bars and error bars are ("bars: mean; error bars: 95 % CI;
    /// n = 20"), under the title.
    pub note: String,
    /// Category names, one per bar.
    pub categories: Vec<String>,
    /// The bars.
    pub bars: Vec<Bar>,
}

/// A bar chart of one value per category, with optional symmetric ± error
/// bars (see [`bar_chart_of`] for labelled axes, intervals and undefined values).
pub fn bar_chart<S: AsRef<str>>(
    title: &str,
    categories: &[S],
    values: &[Real],
    errors: Option<&[Real]>,
) -> Scene {
    let n = categories.len().min(values.len());
    let err = |i: usize| errors.and_then(|e| e.get(i)).copied().unwrap_or(0.0).abs();
    bar_chart_of(&BarChart {
        title: title.into(),
        categories: categories[..n]
            .iter()
            .map(|c| c.as_ref().to_string())
            .collect(),
        bars: (0..n)
            .map(|i| Bar {
                value: Some(values[i]),
                lo: (err(i) > 0.0).then(|| values[i] - err(i)),
                hi: (err(i) > 0.0).then(|| values[i] + err(i)),
                n: 0,
            })
            .collect(),
        ..BarChart::default()
    })
}

/// Draws `c`: a bar per category from zero to its value, an error bar from
/// `lo` to `hi`, "n/a" where the value is undefined; the y axis labelled
/// `c.y_label`, the categories `c.x_label`, `c.note` under the title.
pub fn bar_chart_of(c: &BarChart) -> Scene {
    let n = c.categories.len().min(c.bars.len());
    // Wide enough for a bar per category and for the title and the note.
    let text = super::font::text_width(&c.title, 17.0).max(super::font::text_width(&c.note, 12.0));
    let width = (160 + 90 * n as u32)
        .max(460)
        .max((text + 40.0).ceil() as u32);
    let mut scene = Scene::new(width, 420);
    let [px, py, pw, ph] = axes_frame(&mut scene, &c.title, &c.x_label, &c.y_label);
    let (py, ph) = (py + 14.0, ph - 14.0);
    if !c.note.is_empty() {
        scene.push(Item::group(
            "note",
            "note",
            vec![Item::text(
                (scene.width as f32 * 0.5, 46.0),
                12.0,
                Anchor::Middle,
                palette::INK,
                c.note.clone(),
            )],
        ));
    }
    let ends = |b: &Bar| {
        [b.value, b.lo, b.hi]
            .into_iter()
            .flatten()
            .filter(|v| v.is_finite())
    };
    let top = c.bars[..n].iter().flat_map(ends).fold(0.0, Real::max);
    let bot = c.bars[..n].iter().flat_map(ends).fold(0.0, Real::min);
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
    let ns: Vec<usize> = c.bars[..n].iter().map(|b| b.n).collect();
    let same_n = ns.windows(2).all(|w| w[0] == w[1]);
    let mut bars = Vec::new();
    let mut errs = Vec::new();
    let mut missing = Vec::new();
    for (i, b) in c.bars[..n].iter().enumerate() {
        let col: Rgba = palette::SERIES[i % palette::SERIES.len()];
        let cx = px + slot * (i as f32 + 0.5);
        let bw = slot * 0.6;
        let mut label = c.categories[i].clone();
        if !same_n {
            label = format!("{label} (n = {})", b.n);
        }
        axes.push(Item::text(
            (cx, py + ph + 19.0),
            12.0,
            Anchor::Middle,
            palette::INK,
            label,
        ));
        let Some(v) = b.value.filter(|v| v.is_finite()) else {
            missing.push(Item::text(
                (cx, my(0.0) - 8.0),
                13.0,
                Anchor::Middle,
                palette::INK,
                "n/a",
            ));
            continue;
        };
        let (ya, yb) = (my(v.max(0.0)), my(v.min(0.0)));
        bars.push(Item::Rect {
            r: [cx - bw * 0.5, ya, bw, (yb - ya).max(0.5)],
            style: Style::both(col, Stroke::solid(palette::INK, 0.8)),
        });
        if let (Some(lo), Some(hi)) = (b.lo, b.hi)
            && lo.is_finite()
            && hi.is_finite()
            && hi > lo
        {
            let (e0, e1) = (my(lo), my(hi));
            let st = Stroke::solid(palette::INK, 1.3);
            errs.push(Item::line((cx, e0), (cx, e1), st.clone()));
            errs.push(Item::line((cx - 6.0, e0), (cx + 6.0, e0), st.clone()));
            errs.push(Item::line((cx - 6.0, e1), (cx + 6.0, e1), st));
        }
    }
    scene.push(Item::group("bars", "bars", bars));
    scene.push(Item::group("errors", "errors", errs));
    scene.push(Item::group("missing", "missing", missing));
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
