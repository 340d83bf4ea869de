//! A self-contained HTML replay of a run: one file with inline CSS and JS
//! and the world geometry plus a sample of the run's frames embedded as
//! JSON. Opens from `file://`, makes no network requests.
//!
//! The page carries recorded frames at most every
//! [`HtmlOptions::interval_s`] of simulated time (a recording's frames are
//! 1 s apart by default, so the page then holds each of them), thinned
//! further so that frames × agents stays within
//! [`HtmlOptions::max_agent_samples`]; it interpolates between them while it
//! plays. Numbers are rounded to 1 mm and 1 mrad, and boundary outlines
//! thinned to within 1 mm: finer than a pixel at any window size. The
//! canvas draws bodies, trails and headings in a few batched paths and the
//! static world once, so 1,000 agents replay smoothly.
//!
//! The page zooms (wheel, pinch, `+`/`−`), pans (drag), fits the world
//! (double-click, `0`), follows a group (the list, a click on one of its
//! robots, `f`), draws a scale bar that follows the zoom in a strip under
//! the scene, shows `t = … / total s`, and lists its keys under the canvas.
//! Groups have the pictures' colours (Okabe–Ito) and names, in the legend,
//! the follow list and the tooltip.
//!
//! For tests the page exposes `window.flockform = { setTime(t),
//! frameIndex(), drawnAgents(), view(), zoomAt(f, x, y), panBy(dx, dy),
//! follow(g), fit(), ready }`; opened as `replay.html?t=2.5&test=1` it
//! shows time `t` and writes `{ready, frame, t, agents, view, time_label,
//! extra, errors}` as JSON into `<pre id="test-output">`; `?hover=3` shows
//! agent 3's tooltip (its box in `extra.tip`), `?zoom=4&follow=1` opens
//! zoomed in on group 1, `?selftest=3` drives the
//! page with real wheel, drag, double-click, click-on-agent-3, list and
//! key events and records the view after each (`extra.selftest`).
//! `?bench=100` times 100 frames of playback spread over the run (each
//! interpolated, drawn and rasterised, by part) and writes their median,
//! 95th percentile and parts, ms, into `<pre id="test-output">`;
//! `scripts/replay-bench` reads them back from headless Chromium.

use super::snapshot::frame_at;
use crate::math::{Real, Vec2};
use crate::output::recording::{OUTLINE_TOLERANCE_M, push_frame, push_route};
use crate::output::{Precision, push_fixed};
use crate::sim::record::{Frame, Recording};
use crate::world::World;
use serde_json::Value;

/// Options of [`replay_html`].
#[derive(Clone, Debug, PartialEq)]
pub struct HtmlOptions {
    /// Page title.
    pub title: String,
    /// Trail length, s.
    pub trail_seconds: Real,
    /// Shortest simulated time between the page's frames, s (the
    /// recording's frames nearest below are used, so frames recorded 1 s
    /// apart give one a second; the page interpolates between them).
    /// Default 0.5.
    pub interval_s: Real,
    /// Most frames the page holds. Default 2,400.
    pub max_frames: usize,
    /// Most frames × agents the page holds: a longer or larger run gets a
    /// longer interval. Default 300,000. An agent-frame takes about 40
    /// bytes, plus its share of its formation's outline, nodes, sensors
    /// and reference points (the 15-agent tunnel: about 130 bytes in all;
    /// the 1,005-agent swarm's 102 frames: 13.8 MB).
    pub max_agent_samples: usize,
    /// Group names by index, for the legend, the follow list and the
    /// tooltip (a group without one is `group K`).
    pub names: Vec<String>,
}

impl Default for HtmlOptions {
    fn default() -> Self {
        Self {
            title: "flockform replay".into(),
            trail_seconds: 4.0,
            interval_s: 0.5,
            max_frames: 2400,
            max_agent_samples: 300_000,
            names: Vec::new(),
        }
    }
}

/// Precision of the page's numbers: 1 mm, 1 mrad, 1 mm/s.
const PAGE: Precision = Precision {
    position: 3,
    angle: 3,
    speed: 3,
    turn_rate: 3,
    time: 4,
    ratio: 3,
};

/// Times of the page's frames for a run of `agents` agents whose frames
/// span `(first, last)`, s.
pub fn replay_times((t0, t1): (Real, Real), agents: usize, opts: &HtmlOptions) -> Vec<Real> {
    let dur = (t1 - t0).max(0.0);
    let by_samples = opts.max_agent_samples.max(1) / agents.max(1);
    let max = opts.max_frames.min(by_samples).max(2);
    let dt = opts.interval_s.max(dur / (max - 1) as Real).max(1e-9);
    let n = ((dur / dt + 1e-6).floor() as usize + 1).min(max);
    let mut ts: Vec<Real> = (0..n).map(|k| t0 + k as Real * dt).collect();
    if ts.last().is_some_and(|&t| t < t1 - 1e-9) {
        if ts.len() >= max {
            ts.pop();
        }
        ts.push(t1);
    }
    ts
}

/// The replay page built frame by frame: [`add`](Self::add) the frames
/// chosen at [`replay_times`], then [`finish`](Self::finish).
pub struct ReplayBuilder {
    frames: String,
    count: usize,
    last_step: Option<u64>,
}

impl Default for ReplayBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl ReplayBuilder {
    /// An empty page.
    pub fn new() -> Self {
        Self {
            frames: String::new(),
            count: 0,
            last_step: None,
        }
    }

    /// Adds `f` (once: the same step again is skipped).
    pub fn add(&mut self, f: &Frame) {
        if self.last_step == Some(f.step) {
            return;
        }
        if self.count > 0 {
            self.frames.push(',');
        }
        push_frame(&mut self.frames, f, &PAGE, Some(OUTLINE_TOLERANCE_M));
        self.count += 1;
        self.last_step = Some(f.step);
    }

    /// Frames added.
    pub fn frames(&self) -> usize {
        self.count
    }

    /// The embedded JSON: world geometry, `header`'s constant data and
    /// routes, and the frames added.
    pub fn data(&self, world: &World, header: &Recording, opts: &HtmlOptions) -> String {
        let mut d = self.data_head(world, header, opts);
        d.push_str(&self.frames);
        d.push_str("]}");
        d
    }

    /// The embedded JSON up to the frames (which follow, then `]}`).
    fn data_head(&self, world: &World, header: &Recording, opts: &HtmlOptions) -> String {
        let p = PAGE.position;
        let mut d = String::with_capacity(self.frames.len() + 4096);
        let num = |d: &mut String, x: Real| push_fixed(d, x, p, "null");
        let pts = |d: &mut String, v: &[Vec2]| {
            d.push('[');
            for (i, q) in v.iter().enumerate() {
                if i > 0 {
                    d.push(',');
                }
                num(d, q.x);
                d.push(',');
                num(d, q.y);
            }
            d.push(']');
        };
        d.push_str("{\"title\":");
        d.push_str(&Value::from(opts.title.as_str()).to_string());
        d.push_str(",\"trail\":");
        push_fixed(&mut d, opts.trail_seconds, 3, "0");
        let b = world.bounds();
        d.push_str(",\"world\":{\"bounds\":");
        pts(&mut d, &[b.min, b.max]);
        d.push_str(",\"polygons\":[");
        for (i, poly) in world.polygons().iter().enumerate() {
            if i > 0 {
                d.push(',');
            }
            pts(&mut d, &poly.pts);
        }
        d.push_str("],\"grid\":");
        d.push_str(&world.grid_polygons().to_string());
        d.push_str(",\"circles\":[");
        for (i, c) in world.circles().iter().enumerate() {
            if i > 0 {
                d.push(',');
            }
            d.push('[');
            num(&mut d, c.c.x);
            d.push(',');
            num(&mut d, c.c.y);
            d.push(',');
            num(&mut d, c.r);
            d.push(']');
        }
        d.push_str("]},\"dt\":");
        push_fixed(&mut d, header.dt, 6, "null");
        d.push_str(&format!(",\"every\":{}", header.every));
        d.push_str(",\"body\":[");
        push_fixed(&mut d, header.body.0, 4, "null");
        d.push(',');
        push_fixed(&mut d, header.body.1, 4, "null");
        d.push_str("],\"palette\":[");
        for k in 0..crate::output::palette::GROUPS.len() {
            if k > 0 {
                d.push(',');
            }
            d.push_str(&format!("\"{}\"", crate::output::palette::group_hex(k)));
        }
        d.push_str("],\"groups\":[");
        for (i, g) in header.group_infos().iter().enumerate() {
            if i > 0 {
                d.push(',');
            }
            let name = super::snapshot::group_name(&opts.names, i);
            d.push_str(&format!(
                "{{\"name\":{},\"a\":[{},{}],\"body\":[",
                Value::from(name.as_str()),
                g.agents.start,
                g.agents.end
            ));
            push_fixed(&mut d, g.body.0, 4, "null");
            d.push(',');
            push_fixed(&mut d, g.body.1, 4, "null");
            d.push_str("]}");
        }
        // Goals: one circle per distinct (centre, radius), then each agent's.
        let mut circles: Vec<(Vec2, Real)> = Vec::new();
        let mut of_agent = Vec::with_capacity(header.goals.len());
        for &(c, r) in &header.goals {
            let k = match circles.iter().rposition(|&(d, s)| d == c && s == r) {
                Some(k) => k,
                None => {
                    circles.push((c, r));
                    circles.len() - 1
                }
            };
            of_agent.push(k);
        }
        d.push_str("],\"goals\":[");
        for (i, (c, r)) in circles.iter().enumerate() {
            if i > 0 {
                d.push(',');
            }
            d.push('[');
            num(&mut d, c.x);
            d.push(',');
            num(&mut d, c.y);
            d.push(',');
            num(&mut d, *r);
            d.push(']');
        }
        d.push_str("],\"goal_of\":[");
        for (i, k) in of_agent.iter().enumerate() {
            if i > 0 {
                d.push(',');
            }
            d.push_str(&k.to_string());
        }
        d.push_str("],\"routes\":[");
        for (i, r) in header.routes.iter().enumerate() {
            if i > 0 {
                d.push(',');
            }
            push_route(&mut d, r, &PAGE);
        }
        d.push_str("],\"frames\":[");
        d
    }

    /// Writes the page to `out`, the frames straight from where they were
    /// gathered (no copy of them is made).
    pub fn write_page<W: std::io::Write>(
        &self,
        world: &World,
        header: &Recording,
        opts: &HtmlOptions,
        mut out: W,
    ) -> std::io::Result<()> {
        // `</` cannot appear inside a script element; `<\/` is the same
        // JSON. Frames hold numbers and boundary kinds only.
        let head = self.data_head(world, header, opts).replace("</", "<\\/");
        debug_assert!(!self.frames.contains('<'));
        out.write_all(HEAD.replace("{{TITLE}}", &esc_html(&opts.title)).as_bytes())?;
        out.write_all(b"<script id=\"flockform-data\" type=\"application/json\">")?;
        out.write_all(head.as_bytes())?;
        out.write_all(self.frames.as_bytes())?;
        out.write_all(b"]}</script>\n<script>\n")?;
        out.write_all(SCRIPT.as_bytes())?;
        out.write_all(b"</script>\n</body>\n</html>\n")?;
        out.flush()
    }

    /// The page as one string.
    pub fn finish(&self, world: &World, header: &Recording, opts: &HtmlOptions) -> String {
        let mut v = Vec::with_capacity(self.frames.len() + 40_000);
        // Writing to memory cannot fail; the page is UTF-8 throughout.
        let _ = self.write_page(world, header, opts, &mut v);
        String::from_utf8(v).unwrap_or_default()
    }
}

/// The embedded data of [`replay_html`] as JSON (for tests).
pub fn replay_data(world: &World, rec: &Recording, opts: &HtmlOptions) -> Value {
    serde_json::from_str(&builder_of(rec, opts).data(world, rec, opts)).unwrap_or(Value::Null)
}

fn builder_of(rec: &Recording, opts: &HtmlOptions) -> ReplayBuilder {
    let mut b = ReplayBuilder::new();
    if let (Some(a), Some(z)) = (rec.frames.first(), rec.frames.last()) {
        for t in replay_times((a.t, z.t), rec.agents(), opts) {
            b.add(&rec.frames[frame_at(rec, t)]);
        }
    }
    b
}

fn esc_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The replay page of a recording in memory, as one HTML string.
pub fn replay_html(world: &World, rec: &Recording, opts: &HtmlOptions) -> String {
    builder_of(rec, opts).finish(world, rec, opts)
}

const HEAD: &str = r##"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{{TITLE}}</title>
<style>
  html, body { margin: 0; background: #f4f4f4; color: #222; font: 14px sans-serif; }
  #bar { display: flex; flex-wrap: wrap; align-items: center; gap: 10px; padding: 8px 12px; background: #fff; border-bottom: 1px solid #ccc; }
  #bar button { min-width: 70px; }
  #scrub { flex: 1 1 260px; }
  #time { font-variant-numeric: tabular-nums; min-width: 150px; }
  #wrap { position: relative; padding: 10px 12px; }
  canvas { background: #fff; box-shadow: 0 1px 3px rgba(0,0,0,.25); display: block; }
  #tip { position: absolute; pointer-events: none; background: rgba(255,255,255,.95); border: 1px solid #888; padding: 4px 7px; font: 12px monospace; white-space: pre; display: none; }
  #legend { padding: 0 12px 10px; font-size: 12px; color: #555; }
  #legend .sw { display: inline-block; width: 10px; height: 10px; border: 1px solid #123; border-radius: 50%; margin: 0 4px 0 10px; vertical-align: middle; }
  #legend .sw.ring { background: #fff; border: 2px solid #dc1e1e; }
  canvas { touch-action: none; cursor: grab; }
  #test-output { display: none; }
</style>
<script>
  window.__flockformErrors = [];
  window.onerror = function (msg, src, line, col) { window.__flockformErrors.push(String(msg) + " (line " + line + ":" + col + ")"); };
  (function () {
    var orig = console.error;
    console.error = function () {
      window.__flockformErrors.push("console.error: " + Array.prototype.join.call(arguments, " "));
      if (orig) { orig.apply(console, arguments); }
    };
  })();
</script>
</head>
<body>
<div id="bar">
  <button id="play" type="button">Play</button>
  <input id="scrub" type="range" min="0" max="0" value="0" step="1" aria-label="time">
  <span id="time">t = 0.0 s</span>
  <label>speed <select id="speed">
    <option value="0.25">0.25×</option><option value="0.5">0.5×</option><option value="1" selected>1×</option>
    <option value="2">2×</option><option value="4">4×</option><option value="8">8×</option><option value="16">16×</option>
  </select></label>
  <label><input type="checkbox" id="layer-trails" checked> trails</label>
  <label><input type="checkbox" id="layer-route" checked> route</label>
  <label><input type="checkbox" id="layer-boundary" checked> boundary</label>
  <label><input type="checkbox" id="layer-sensors" checked> sensors</label>
  <label><input type="checkbox" id="layer-refs" checked> reference points</label>
  <label><input type="checkbox" id="layer-nodes" checked> control nodes</label>
  <label>follow <select id="follow"><option value="-1">none</option></select></label>
</div>
<div id="wrap"><canvas id="view" width="800" height="400"></canvas><div id="tip"></div></div>
<div id="legend"></div>
<pre id="test-output"></pre>
"##;

/// The viewer, kept in its own file so JavaScript tools can read it.
const SCRIPT: &str = include_str!("replay.js");
