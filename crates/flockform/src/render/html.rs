//! A self-contained HTML replay of a run: one file with inline CSS and JS
//! and the recording plus world geometry embedded as JSON. Opens from
//! `file://`, makes no network requests.
//!
//! For tests the page exposes `window.flockform = { setTime(t),
//! frameIndex(), drawnAgents(), ready }`; opened as `replay.html?t=2.5&test=1`
//! it shows frame `t` and writes `{ready, frame, t, agents, errors}` as JSON
//! into `<pre id="test-output">`; `?hover=3` shows agent 3's tooltip.

use crate::math::{Real, Vec2};
use crate::sim::record::{BoundaryKind, Recording};
use crate::world::World;
use serde_json::{Value, json};

/// Options of [`replay_html`].
#[derive(Clone, Debug, PartialEq)]
pub struct HtmlOptions {
    /// Page title.
    pub title: String,
    /// Trail length, s.
    pub trail_seconds: Real,
}

impl Default for HtmlOptions {
    fn default() -> Self {
        Self {
            title: "flockform replay".into(),
            trail_seconds: 4.0,
        }
    }
}

fn r4(x: Real) -> Value {
    if x.is_finite() {
        json!((x * 1e4).round() / 1e4)
    } else {
        Value::Null
    }
}

fn flat(pts: &[Vec2]) -> Value {
    Value::Array(pts.iter().flat_map(|p| [r4(p.x), r4(p.y)]).collect())
}

fn kind(k: BoundaryKind) -> &'static str {
    match k {
        BoundaryKind::None => "none",
        BoundaryKind::Ellipse => "ellipse",
        BoundaryKind::Spline => "spline",
        BoundaryKind::LsFit => "ls-fit",
    }
}

/// The embedded data: world geometry and the recording, compact.
pub fn replay_data(world: &World, rec: &Recording, opts: &HtmlOptions) -> Value {
    let b = world.bounds();
    let frames: Vec<Value> = rec
        .frames
        .iter()
        .map(|f| {
            let a: Vec<Value> = f
                .agents
                .iter()
                .flat_map(|s| {
                    let flags = s.arrived as u8 | (s.outside as u8) << 1;
                    [
                        r4(s.x),
                        r4(s.y),
                        r4(s.theta),
                        r4(s.v),
                        r4(s.omega),
                        json!(flags),
                    ]
                })
                .collect();
            let g: Vec<Value> = f
                .groups
                .iter()
                .map(|g| {
                    json!({
                        "c": flat(&[g.center]), "h": r4(g.heading), "n": flat(&g.nodes),
                        "se": flat(&g.sensor_ends),
                        "sb": g.sensor_blocked.iter().map(|&x| x as u8).collect::<Vec<_>>(),
                        "k": kind(g.boundary_kind), "b": flat(&g.boundary), "r": flat(&g.refs),
                        "ar": r4(g.area_ratio),
                    })
                })
                .collect();
            json!({ "t": r4(f.t), "s": f.step, "a": a, "g": g })
        })
        .collect();
    json!({
        "title": opts.title,
        "trail": opts.trail_seconds,
        "world": {
            "bounds": [r4(b.min.x), r4(b.min.y), r4(b.max.x), r4(b.max.y)],
            "polygons": world.polygons().iter().map(|p| flat(&p.pts)).collect::<Vec<_>>(),
            "circles": world.circles().iter().map(|c| json!([r4(c.c.x), r4(c.c.y), r4(c.r)])).collect::<Vec<_>>(),
        },
        "dt": rec.dt, "every": rec.every,
        "body": [rec.body.0, rec.body.1],
        "goals": rec.goals.iter().map(|(c, r)| json!([r4(c.x), r4(c.y), r4(*r)])).collect::<Vec<_>>(),
        "frames": frames,
        "routes": rec.routes.iter().map(|r| json!({ "t": r4(r.t), "g": r.group, "p": flat(&r.points) })).collect::<Vec<_>>(),
    })
}

fn esc_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The replay page as one HTML string.
pub fn replay_html(world: &World, rec: &Recording, opts: &HtmlOptions) -> String {
    // `</` cannot appear inside a script element; `<\/` is the same JSON.
    let data = replay_data(world, rec, opts)
        .to_string()
        .replace("</", "<\\/");
    let mut page = String::with_capacity(data.len() + 16_384);
    page.push_str(HEAD.replace("{{TITLE}}", &esc_html(&opts.title)).as_str());
    page.push_str("<script id=\"flockform-data\" type=\"application/json\">");
    page.push_str(&data);
    page.push_str("</script>\n<script>\n");
    page.push_str(SCRIPT);
    page.push_str("</script>\n</body>\n</html>\n");
    page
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
  #legend span { display: inline-block; width: 10px; height: 10px; border: 1px solid #123; margin: 0 4px 0 10px; vertical-align: middle; }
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
</div>
<div id="wrap"><canvas id="view" width="800" height="400"></canvas><div id="tip"></div></div>
<div id="legend">bodies:<span style="background:#286edc"></span>moving<span style="background:#f08c14"></span>outside boundary<span style="background:#1ea046"></span>arrived
  &nbsp; hover a robot for its state; space = play/pause</div>
<pre id="test-output"></pre>
"##;

const SCRIPT: &str = r##"(function () {
  "use strict";
  var out = document.getElementById("test-output");
  var params = new URLSearchParams(window.location.search);
  var testMode = params.get("test") === "1";
  var api = { ready: false, setTime: function () {}, frameIndex: function () { return -1; }, drawnAgents: function () { return []; } };
  window.flockform = api;
  function report() {
    if (!testMode) return;
    out.textContent = JSON.stringify({
      ready: api.ready, frame: api.frameIndex(), t: api.time ? api.time() : null,
      agents: api.drawnAgents(), errors: window.__flockformErrors
    });
  }
  try {
    var D = JSON.parse(document.getElementById("flockform-data").textContent);
    var F = D.frames, B = D.world.bounds, MARGIN = 12;
    var cv = document.getElementById("view"), ctx = cv.getContext("2d");
    var slider = document.getElementById("scrub"), timeEl = document.getElementById("time");
    var playBtn = document.getElementById("play"), speedSel = document.getElementById("speed");
    var tip = document.getElementById("tip");
    var layers = { trails: true, route: true, boundary: true, sensors: true, refs: true, nodes: true };
    var st = { t: F.length ? F[0].t : 0, fi: 0, playing: false, speed: 1, last: null, drawn: [] };
    var view = { s: 1, ox: 0, oy: 0, w: 800, h: 400 };
    var C = { obstacle: "#969696", obstacleEdge: "#5a5a5a", frame: "#3c3c3c", goal: "#28963c", boundary: "#1e3cc8",
      node: "#141414", sensor: "#6eaa6e", blocked: "#dc1e1e", ref: "#aa3caa", agent: "#286edc", outside: "#f08c14",
      arrived: "#1ea046", edge: "#0a1432", trail: "40,110,220", route: "#e67800" };

    function layout() {
      var bw = Math.max(B[2] - B[0], 1e-9), bh = Math.max(B[3] - B[1], 1e-9);
      var w = Math.max(320, Math.min(window.innerWidth - 24, 1800));
      var hMax = Math.max(240, window.innerHeight - 110);
      var s = Math.min((w - 2 * MARGIN) / bw, (hMax - 2 * MARGIN) / bh);
      var h = Math.ceil(bh * s + 2 * MARGIN);
      w = Math.ceil(bw * s + 2 * MARGIN);
      view = { s: s, w: w, h: h, ox: (w - bw * s) / 2, oy: (h - bh * s) / 2 };
      var dpr = window.devicePixelRatio || 1;
      cv.width = Math.round(w * dpr); cv.height = Math.round(h * dpr);
      cv.style.width = w + "px"; cv.style.height = h + "px";
      ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    }
    function px(x, y) { return [view.ox + (x - B[0]) * view.s, view.oy + (B[3] - y) * view.s]; }
    function world(X, Y) { return [B[0] + (X - view.ox) / view.s, B[3] - (Y - view.oy) / view.s]; }
    function frameAt(t) {
      var lo = 0, hi = F.length;
      while (lo < hi) { var m = (lo + hi) >> 1; if (F[m].t <= t + 1e-9) lo = m + 1; else hi = m; }
      return Math.max(0, Math.min(F.length - 1, lo - 1));
    }
    function poly(flat, close) {
      ctx.beginPath();
      for (var i = 0; i + 1 < flat.length; i += 2) {
        var p = px(flat[i], flat[i + 1]);
        if (i === 0) ctx.moveTo(p[0], p[1]); else ctx.lineTo(p[0], p[1]);
      }
      if (close) ctx.closePath();
    }
    function ui() { return Math.max(0.45, Math.min(2.5, view.w / 900)); }

    function drawStatic(u) {
      var i, c, p;
      var a = px(B[0], B[3]), bw = (B[2] - B[0]) * view.s, bh = (B[3] - B[1]) * view.s;
      ctx.save(); ctx.beginPath(); ctx.rect(a[0], a[1], bw, bh); ctx.clip();
      ctx.fillStyle = C.obstacle; ctx.strokeStyle = C.obstacleEdge; ctx.lineWidth = 0.8 * u;
      for (i = 0; i < D.world.polygons.length; i++) { poly(D.world.polygons[i], true); ctx.fill("evenodd"); ctx.stroke(); }
      for (i = 0; i < D.world.circles.length; i++) {
        c = D.world.circles[i]; p = px(c[0], c[1]);
        ctx.beginPath(); ctx.arc(p[0], p[1], c[2] * view.s, 0, 2 * Math.PI); ctx.fill();
      }
      ctx.restore();
      ctx.strokeStyle = C.frame; ctx.lineWidth = 1.5 * u;
      ctx.strokeRect(a[0], a[1], bw, bh);
      ctx.setLineDash([5 * u, 3 * u]); ctx.strokeStyle = C.goal; ctx.lineWidth = 1.2 * u; ctx.fillStyle = "rgba(40,150,60,0.12)";
      var seen = {};
      for (i = 0; i < D.goals.length; i++) {
        c = D.goals[i]; var key = c.join(",");
        if (seen[key]) continue; seen[key] = 1;
        p = px(c[0], c[1]);
        ctx.beginPath(); ctx.arc(p[0], p[1], c[2] * view.s, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
      }
      ctx.setLineDash([]);
    }

    function drawTrails(fi, u) {
      var now = F[fi].t, secs = D.trail, BANDS = 6, start = fi;
      while (start > 0 && F[start - 1].t >= now - secs) start--;
      if (fi - start < 1) return;
      var n = F[fi].a.length / 6;
      ctx.lineWidth = 1.4 * u; ctx.lineCap = "round"; ctx.lineJoin = "round";
      for (var id = 0; id < n; id++) {
        for (var k = start; k < fi; k++) {
          var A = F[k].a, Bn = F[k + 1].a;
          if (Bn.length <= id * 6) continue;
          var band = Math.min(BANDS - 1, Math.floor((1 - (now - F[k + 1].t) / secs) * BANDS));
          var alpha = 0.12 + 0.75 * (band + 1) / BANDS;
          var p = px(A[id * 6], A[id * 6 + 1]), q = px(Bn[id * 6], Bn[id * 6 + 1]);
          ctx.strokeStyle = "rgba(" + C.trail + "," + alpha.toFixed(3) + ")";
          ctx.beginPath(); ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]); ctx.stroke();
        }
      }
    }

    function routeAt(gi, t) {
      var R = D.routes || [], best = null;
      for (var k = 0; k < R.length; k++) if (R[k].g === gi && R[k].t <= t + 1e-9) best = R[k];
      return best;
    }

    function drawGroups(f, u) {
      var gi, g, i, p;
      for (gi = 0; gi < f.g.length; gi++) {
        g = f.g[gi];
        var rt = layers.route ? routeAt(gi, f.t) : null;
        if (rt && rt.p.length >= 4) {
          ctx.strokeStyle = ctx.fillStyle = C.route; ctx.lineWidth = 1.6 * u; ctx.setLineDash([7 * u, 4 * u]);
          poly(rt.p, false); ctx.stroke(); ctx.setLineDash([]);
          for (i = 2; i + 3 < rt.p.length; i += 2) {
            p = px(rt.p[i], rt.p[i + 1]); ctx.beginPath(); ctx.arc(p[0], p[1], 2.0 * u, 0, 2 * Math.PI); ctx.fill();
          }
        }
        if (layers.boundary && g.b.length >= 4 && g.k !== "none") {
          ctx.strokeStyle = C.boundary; ctx.lineCap = "round";
          if (g.k === "spline") { ctx.setLineDash([0.01, 5 * u]); ctx.lineWidth = 2.6 * u; }
          else if (g.k === "ellipse") { ctx.setLineDash([6 * u, 4 * u]); ctx.lineWidth = 1.0 * u; ctx.lineCap = "butt"; }
          else { ctx.setLineDash([]); ctx.lineWidth = 1.8 * u; }
          poly(g.b, true); ctx.stroke(); ctx.setLineDash([]);
        }
        if (layers.sensors) {
          var c = px(g.c[0], g.c[1]);
          for (i = 0; i + 1 < g.se.length; i += 2) {
            var blocked = g.sb[i / 2] === 1;
            p = px(g.se[i], g.se[i + 1]);
            ctx.strokeStyle = ctx.fillStyle = blocked ? C.blocked : C.sensor;
            ctx.lineWidth = (blocked ? 1.4 : 0.9) * u;
            ctx.beginPath(); ctx.moveTo(c[0], c[1]); ctx.lineTo(p[0], p[1]); ctx.stroke();
            ctx.beginPath(); ctx.arc(p[0], p[1], 2.2 * u, 0, 2 * Math.PI); ctx.fill();
          }
        }
        if (layers.nodes) {
          ctx.fillStyle = C.node; var s = 3.2 * u;
          for (i = 0; i + 1 < g.n.length; i += 2) { p = px(g.n[i], g.n[i + 1]); ctx.fillRect(p[0] - s, p[1] - s, 2 * s, 2 * s); }
        }
        if (layers.refs) {
          ctx.strokeStyle = C.ref; ctx.lineWidth = 1.2 * u; var r = 2.8 * u;
          for (i = 0; i + 1 < g.r.length; i += 2) {
            p = px(g.r[i], g.r[i + 1]);
            ctx.beginPath(); ctx.moveTo(p[0] - r, p[1] - r); ctx.lineTo(p[0] + r, p[1] + r);
            ctx.moveTo(p[0] - r, p[1] + r); ctx.lineTo(p[0] + r, p[1] - r); ctx.stroke();
          }
        }
      }
    }

    function bodySize(u) {
      var min = 2.2 * u, rx = Math.max(D.body[0] * view.s, min), ry = Math.max(D.body[1] * view.s, min * 0.65);
      if (D.body[0] === D.body[1]) ry = rx; else if (ry >= rx) rx = ry * 1.01;
      return [rx, ry];
    }

    function drawAgents(f, u) {
      var a = f.a, n = a.length / 6, sz = bodySize(u), drawn = [];
      for (var id = 0; id < n; id++) {
        var x = a[id * 6], y = a[id * 6 + 1], th = a[id * 6 + 2], fl = a[id * 6 + 5];
        var p = px(x, y);
        ctx.fillStyle = (fl & 2) ? C.outside : (fl & 1) ? C.arrived : C.agent;
        ctx.strokeStyle = C.edge; ctx.lineWidth = 0.9 * u;
        ctx.beginPath(); ctx.ellipse(p[0], p[1], sz[0], sz[1], -th, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
        ctx.lineWidth = 1.3 * u; ctx.beginPath(); ctx.moveTo(p[0], p[1]);
        ctx.lineTo(p[0] + Math.cos(th) * sz[0] * 1.7, p[1] - Math.sin(th) * sz[0] * 1.7); ctx.stroke();
        var w = world(p[0], p[1]);
        drawn.push({ id: id, x: w[0], y: w[1], sx: p[0], sy: p[1] });
      }
      st.drawn = drawn;
    }

    function draw() {
      var u = ui();
      ctx.fillStyle = "#ffffff"; ctx.fillRect(0, 0, view.w, view.h);
      drawStatic(u);
      if (!F.length) { st.drawn = []; return; }
      var f = F[st.fi];
      if (layers.trails && D.trail > 0) drawTrails(st.fi, u);
      drawGroups(f, u);
      drawAgents(f, u);
      timeEl.textContent = "t = " + f.t.toFixed(2) + " s  (step " + f.s + ", frame " + (st.fi + 1) + "/" + F.length + ")";
    }

    function setTime(t) {
      if (!F.length) { draw(); return; }
      t = Math.max(F[0].t, Math.min(F[F.length - 1].t, Number(t) || 0));
      st.t = t; st.fi = frameAt(t); slider.value = String(st.fi);
      draw();
    }
    function setPlaying(on) {
      st.playing = on && F.length > 1; st.last = null;
      playBtn.textContent = st.playing ? "Pause" : "Play";
      if (st.playing) { if (st.t >= F[F.length - 1].t) setTime(F[0].t); requestAnimationFrame(tick); }
    }
    function tick(ts) {
      if (!st.playing) return;
      if (st.last !== null) {
        var t = st.t + (ts - st.last) / 1000 * st.speed;
        if (t >= F[F.length - 1].t) { setTime(F[F.length - 1].t); setPlaying(false); return; }
        setTime(t);
      }
      st.last = ts;
      requestAnimationFrame(tick);
    }

    slider.max = String(Math.max(0, F.length - 1));
    slider.addEventListener("input", function () { setTime(F[Number(slider.value)].t); });
    playBtn.addEventListener("click", function () { setPlaying(!st.playing); });
    speedSel.addEventListener("change", function () { st.speed = Number(speedSel.value) || 1; });
    ["trails", "route", "boundary", "sensors", "refs", "nodes"].forEach(function (k) {
      var el = document.getElementById("layer-" + k);
      el.addEventListener("change", function () { layers[k] = el.checked; draw(); });
    });
    document.addEventListener("keydown", function (e) {
      if (e.code === "Space" && e.target.tagName !== "SELECT") { e.preventDefault(); setPlaying(!st.playing); }
    });
    cv.addEventListener("mousemove", function (e) {
      var r = cv.getBoundingClientRect(), mx = e.clientX - r.left, my = e.clientY - r.top;
      var best = null, bd = Math.max(9, bodySize(ui())[0] + 4);
      st.drawn.forEach(function (d) { var dd = Math.hypot(d.sx - mx, d.sy - my); if (dd < bd) { bd = dd; best = d; } });
      if (!best) { tip.style.display = "none"; return; }
      showTip(best, mx, my);
    });
    function showTip(best, mx, my) {
      var a = F[st.fi].a, o = best.id * 6;
      tip.textContent = "agent " + best.id + "\nx = " + a[o].toFixed(3) + " m\ny = " + a[o + 1].toFixed(3) + " m" +
        "\nheading = " + (a[o + 2] * 180 / Math.PI).toFixed(1) + "\u00b0\nv = " + a[o + 3].toFixed(3) + " m/s" +
        "\n\u03c9 = " + a[o + 4].toFixed(3) + " rad/s\narrived: " + ((a[o + 5] & 1) ? "yes" : "no") +
        "\noutside: " + ((a[o + 5] & 2) ? "yes" : "no");
      tip.style.display = "block";
      tip.style.left = (mx + 24) + "px"; tip.style.top = (my + 14) + "px";
    }
    cv.addEventListener("mouseleave", function () { tip.style.display = "none"; });
    window.addEventListener("resize", function () { layout(); draw(); });

    api.setTime = setTime;
    api.frameIndex = function () { return st.fi; };
    api.time = function () { return st.t; };
    api.drawnAgents = function () { return st.drawn.map(function (d) { return { id: d.id, x: d.x, y: d.y }; }); };
    api.play = function () { setPlaying(true); };
    api.pause = function () { setPlaying(false); };

    document.title = D.title;
    layout();
    setTime(params.has("t") ? parseFloat(params.get("t")) : (F.length ? F[0].t : 0));
    if (params.has("hover")) {
      var h = st.drawn[Number(params.get("hover"))];
      if (h) showTip(h, h.sx, h.sy);
    }
    api.ready = true;
  } catch (e) {
    window.__flockformErrors.push(String(e && e.stack || e));
  }
  report();
  window.addEventListener("load", report);
})();
"##;
