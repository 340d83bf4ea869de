// The replay page's viewer (embedded by html.rs). Reads the JSON in
// #flockform-data: world geometry, goals, groups (agent ranges and body
// sizes), routes and frames ({t, s, a: [x,y,θ,v,ω,flags]*, g: [...]}).
// Between two frames it interpolates; bodies, trails and headings are drawn
// in a few batched paths, the static world once per view (layout, zoom,
// pan, follow). The camera: a zoom factor over the fitted view and the
// world point at the scene's centre; the scale bar sits in a strip under
// the scene, never over it.
(function () {
  "use strict";
  var out = document.getElementById("test-output");
  var params = new URLSearchParams(window.location.search);
  var testMode = params.get("test") === "1";
  var api = { ready: false, setTime: function () {}, frameIndex: function () { return -1; }, drawnAgents: function () { return []; } };
  var extra = {};
  window.flockform = api;
  function report() {
    if (!testMode) {
      // `?bench=n` alone: only the timings (and any errors).
      if (extra.bench !== undefined) out.textContent = JSON.stringify({ ready: api.ready, bench: extra.bench, errors: window.__flockformErrors });
      return;
    }
    out.textContent = JSON.stringify({
      ready: api.ready, frame: api.frameIndex(), t: api.time ? api.time() : null,
      agents: api.drawnAgents(), view: api.view ? api.view() : null,
      time_label: document.getElementById("time").textContent, extra: extra, errors: window.__flockformErrors
    });
  }
  try {
    var D = JSON.parse(document.getElementById("flockform-data").textContent);
    var F = D.frames, B = D.world.bounds, MARGIN = 12, TAU = 2 * Math.PI, FOOT = 28;
    var T_END = F.length ? F[F.length - 1].t : 0;
    var N = F.length ? F[0].a.length / 6 : 0;
    var cv = document.getElementById("view"), ctx = cv.getContext("2d");
    var bg = document.createElement("canvas"), bgx = bg.getContext("2d");
    var slider = document.getElementById("scrub"), timeEl = document.getElementById("time");
    var playBtn = document.getElementById("play"), speedSel = document.getElementById("speed");
    var tip = document.getElementById("tip");
    var followSel = document.getElementById("follow");
    var layers = { trails: true, route: true, boundary: true, sensors: true, refs: true, nodes: true };
    var st = { t: F.length ? F[0].t : 0, fi: 0, playing: false, speed: 1, last: null, follow: -1 };
    // The fitted view (s0: pixels per metre at zoom 1) and the camera.
    var view = { s: 1, s0: 1, w: 800, h: 400, sh: 372, cx: 0, cy: 0, zoom: 1 };
    var C = { obstacle: "#969696", obstacleEdge: "#5a5a5a", frame: "#3c3c3c", goal: "#28963c",
      node: "#141414", sensor: "#6eaa6e", blocked: "#dc1e1e", ref: "#aa3caa", outside: "#dc1e1e",
      edge: "#0a1432", route: "#e67800", ink: "#141414" };
    // Group colours: the Okabe-Ito palette (colour-blind safe), as in the pictures.
    var GC = ["#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#000000", "#aa9600"];
    var GRGB = ["0,114,178", "213,94,0", "0,158,115", "204,121,167", "230,159,0", "86,180,233", "0,0,0", "170,150,0"];
    // Each agent's group, for its body size.
    var groups = D.groups && D.groups.length ? D.groups : [{ a: [0, N], body: D.body }];
    function groupName(gi) { return (groups[gi] && groups[gi].name) || ("group " + gi); }
    var groupOf = new Int32Array(N);
    groups.forEach(function (g, gi) { for (var i = g.a[0]; i < g.a[1] && i < N; i++) groupOf[i] = gi; });
    // The state drawn: interpolated agents and groups at time cur.t.
    var cur = { t: 0, fi: 0, a: new Float64Array(N * 6), g: [] };
    var screen = new Float64Array(N * 2);

    function layout() {
      var bw = Math.max(B[2] - B[0], 1e-9), bh = Math.max(B[3] - B[1], 1e-9);
      var w = Math.max(320, Math.min(window.innerWidth - 24, 1800));
      var hMax = Math.max(240, window.innerHeight - 150 - FOOT);
      var s = Math.min((w - 2 * MARGIN) / bw, (hMax - 2 * MARGIN) / bh);
      var sh = Math.ceil(bh * s + 2 * MARGIN);
      w = Math.ceil(bw * s + 2 * MARGIN);
      view.s0 = s; view.w = w; view.sh = sh; view.h = sh + FOOT;
      view.s = s * view.zoom;
      var dpr = window.devicePixelRatio || 1;
      cv.width = bg.width = Math.round(w * dpr); cv.height = bg.height = Math.round(view.h * dpr);
      cv.style.width = w + "px"; cv.style.height = view.h + "px";
      ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
      bgx.setTransform(dpr, 0, 0, dpr, 0, 0);
      view.key = null;
    }
    // The whole world in view, centred, no group followed.
    function fit() {
      view.zoom = 1; view.s = view.s0; view.cx = (B[0] + B[2]) / 2; view.cy = (B[1] + B[3]) / 2;
      setFollow(-1);
    }
    function px(x, y) { return [view.w / 2 + (x - view.cx) * view.s, view.sh / 2 - (y - view.cy) * view.s]; }
    function world(mx, my) { return [view.cx + (mx - view.w / 2) / view.s, view.cy - (my - view.sh / 2) / view.s]; }
    // Zoom by `f` about the screen point (mx, my), which stays on the same world point.
    function zoomAt(f, mx, my) {
      var before = world(mx, my);
      view.zoom = Math.max(0.25, Math.min(500, view.zoom * f)); view.s = view.s0 * view.zoom;
      var after = world(mx, my);
      if (st.follow < 0) { view.cx += before[0] - after[0]; view.cy += before[1] - after[1]; }
      draw();
    }
    function panBy(dx, dy) {
      setFollow(-1);
      view.cx -= dx / view.s; view.cy += dy / view.s; draw();
    }
    function setFollow(g) {
      st.follow = g >= 0 && g < groups.length ? g : -1;
      if (followSel) followSel.value = String(st.follow);
    }
    // The followed group's centre: its formation centre, else its agents' mean.
    function followCentre() {
      var g = st.follow, c = cur.g[g];
      if (c && c.c) return c.c;
      var gr = groups[g], sx = 0, sy = 0, n = 0;
      for (var id = gr.a[0]; id < gr.a[1] && id < N; id++) { sx += cur.a[id * 6]; sy += cur.a[id * 6 + 1]; n++; }
      return n ? [sx / n, sy / n] : [view.cx, view.cy];
    }
    function frameAt(t) {
      var lo = 0, hi = F.length;
      while (lo < hi) { var m = (lo + hi) >> 1; if (F[m].t <= t + 1e-9) lo = m + 1; else hi = m; }
      return Math.max(0, Math.min(F.length - 1, lo - 1));
    }
    function poly(c, flat, close, dx, dy) {
      dx = dx || 0; dy = dy || 0;
      c.beginPath();
      for (var i = 0; i + 1 < flat.length; i += 2) {
        var p = px(flat[i] + dx, flat[i + 1] + dy);
        if (i === 0) c.moveTo(p[0], p[1]); else c.lineTo(p[0], p[1]);
      }
      if (close) c.closePath();
    }
    function ui() { return Math.max(0.45, Math.min(2.5, view.w / 900)); }

    // The scale bar in the strip under the scene: the largest of 1, 2, 5 × 10^k m
    // within a quarter of the width, at the current zoom.
    function drawScale(u) {
      var target = view.w / 4 / view.s, m = Math.pow(10, Math.floor(Math.log10(target)));
      var len = [5, 2, 1].map(function (k) { return k * m; }).filter(function (v) { return v <= target; })[0] || m;
      var L = len * view.s, x0 = 12, y0 = view.sh + FOOT / 2;
      ctx.fillStyle = "#ffffff"; ctx.fillRect(0, view.sh, view.w, FOOT);
      ctx.strokeStyle = "#cccccc"; ctx.lineWidth = 1; ctx.beginPath(); ctx.moveTo(0, view.sh + 0.5); ctx.lineTo(view.w, view.sh + 0.5); ctx.stroke();
      ctx.strokeStyle = ctx.fillStyle = C.ink; ctx.lineWidth = 2;
      ctx.beginPath(); ctx.moveTo(x0, y0); ctx.lineTo(x0 + L, y0);
      ctx.moveTo(x0, y0 - 4); ctx.lineTo(x0, y0 + 4); ctx.moveTo(x0 + L, y0 - 4); ctx.lineTo(x0 + L, y0 + 4); ctx.stroke();
      var label = len >= 1 ? len + " m" : (len >= 0.01 ? Math.round(len * 100) + " cm" : Math.round(len * 1000) + " mm");
      ctx.font = "12px sans-serif"; ctx.textBaseline = "middle"; ctx.fillText(label, x0 + L + 6, y0);
      var z = "zoom " + (view.zoom >= 10 ? view.zoom.toFixed(0) : view.zoom.toFixed(2)) + "\u00d7" +
        (st.follow >= 0 ? "  following " + groupName(st.follow) : "");
      ctx.textAlign = "right"; ctx.fillText(z, view.w - 10, y0); ctx.textAlign = "left";
      extra.scale = label;
    }

    // Obstacles, world frame and goals: drawn once per layout.
    function drawStatic(c, u) {
      var i, q, p;
      c.fillStyle = "#ffffff"; c.fillRect(0, 0, view.w, view.h);
      c.save(); c.beginPath(); c.rect(0, 0, view.w, view.sh); c.clip();
      var a = px(B[0], B[3]), bw = (B[2] - B[0]) * view.s, bh = (B[3] - B[1]) * view.s;
      c.save(); c.beginPath(); c.rect(a[0], a[1], bw, bh); c.clip();
      c.fillStyle = C.obstacle; c.strokeStyle = C.obstacleEdge; c.lineWidth = 0.8 * u;
      for (i = 0; i < D.world.polygons.length; i++) {
        // A map's cells (the first `grid`) are outlined in their own colour, hiding the seams.
        c.strokeStyle = i < (D.world.grid || 0) ? C.obstacle : C.obstacleEdge;
        poly(c, D.world.polygons[i], true); c.fill("evenodd"); c.stroke();
      }
      c.beginPath();
      for (i = 0; i < D.world.circles.length; i++) {
        q = D.world.circles[i]; p = px(q[0], q[1]);
        c.moveTo(p[0] + q[2] * view.s, p[1]); c.arc(p[0], p[1], q[2] * view.s, 0, TAU);
      }
      c.fill();
      c.restore();
      c.strokeStyle = C.frame; c.lineWidth = 1.5 * u;
      c.strokeRect(a[0], a[1], bw, bh);
      c.setLineDash([5 * u, 3 * u]); c.strokeStyle = C.goal; c.lineWidth = 1.2 * u; c.fillStyle = "rgba(40,150,60,0.12)";
      c.beginPath();
      for (i = 0; i < D.goals.length; i++) {
        q = D.goals[i]; p = px(q[0], q[1]);
        c.moveTo(p[0] + q[2] * view.s, p[1]); c.arc(p[0], p[1], q[2] * view.s, 0, TAU);
      }
      c.fill(); c.stroke();
      c.setLineDash([]);
      c.restore();
    }

    function lerpAngle(a, b, u) { var d = b - a; d -= TAU * Math.round(d / TAU); return a + d * u; }
    function mixPts(a, b, u, da, db) {
      // Same point count: point by point. Otherwise the nearer frame's
      // points, carried along with the group's interpolated centre.
      if (a.length === b.length) {
        var o = new Array(a.length);
        for (var i = 0; i < a.length; i++) o[i] = a[i] + (b[i] - a[i]) * u;
        return o;
      }
      var src = u < 0.5 ? a : b, d = u < 0.5 ? da : db, m = new Array(src.length);
      for (var j = 0; j + 1 < src.length; j += 2) { m[j] = src[j] + d[0]; m[j + 1] = src[j + 1] + d[1]; }
      return m;
    }
    // The state at time t: frame fi and the next, mixed by the time between.
    function stateAt(t) {
      var fi = frameAt(t), f = F[fi], nx = F[fi + 1] || f, o = cur.a, A = f.a, Z = nx.a;
      var u = nx === f || t <= f.t ? 0 : Math.min(1, (t - f.t) / Math.max(nx.t - f.t, 1e-9));
      for (var k = 0; k + 5 < A.length; k += 6) {
        o[k] = A[k] + (Z[k] - A[k]) * u;
        o[k + 1] = A[k + 1] + (Z[k + 1] - A[k + 1]) * u;
        o[k + 2] = lerpAngle(A[k + 2], Z[k + 2], u);
        o[k + 3] = A[k + 3] + (Z[k + 3] - A[k + 3]) * u;
        o[k + 4] = A[k + 4] + (Z[k + 4] - A[k + 4]) * u;
        o[k + 5] = u < 0.5 ? A[k + 5] : Z[k + 5];
      }
      cur.g = f.g.map(function (g, gi) {
        var h = nx.g[gi];
        if (!h || u === 0) return g;
        var c = [g.c[0] + (h.c[0] - g.c[0]) * u, g.c[1] + (h.c[1] - g.c[1]) * u];
        var da = [c[0] - g.c[0], c[1] - g.c[1]], db = [c[0] - h.c[0], c[1] - h.c[1]];
        return { c: c, h: lerpAngle(g.h, h.h, u), n: mixPts(g.n, h.n, u, da, db), se: mixPts(g.se, h.se, u, da, db),
          sb: u < 0.5 ? g.sb : h.sb, k: g.k, b: mixPts(g.b, h.b, u, da, db), r: mixPts(g.r, h.r, u, da, db),
          ar: g.ar + (h.ar - g.ar) * u };
      });
      cur.t = t; cur.fi = fi;
    }

    // Trails: each frame's positions back to `trail` seconds, then the
    // current ones; one path per opacity band for all agents.
    function drawTrails(u) {
      var now = cur.t, secs = D.trail, BANDS = 6, fi = cur.fi, start = fi;
      while (start > 0 && F[start - 1].t >= now - secs) start--;
      var pts = [];
      for (var k = start; k <= fi; k++) if (F[k].t < now - 1e-9) pts.push(F[k]);
      pts.push({ t: now, a: cur.a });
      if (pts.length < 2) return;
      ctx.lineWidth = 1.4 * u; ctx.lineCap = "round"; ctx.lineJoin = "round";
      var colours = Math.min(GC.length, groups.length);
      for (var band = 0; band < BANDS; band++) {
        var paths = [], any = false;
        for (var k = 0; k < colours; k++) paths.push(new Path2D());
        for (var j = 0; j + 1 < pts.length; j++) {
          var b = Math.min(BANDS - 1, Math.max(0, Math.floor((1 - (now - pts[j + 1].t) / secs) * BANDS)));
          if (b !== band) continue;
          var A = pts[j].a, Z = pts[j + 1].a;
          for (var id = 0; id < N; id++) {
            var p = px(A[id * 6], A[id * 6 + 1]), q = px(Z[id * 6], Z[id * 6 + 1]), path = paths[groupOf[id] % GC.length];
            path.moveTo(p[0], p[1]); path.lineTo(q[0], q[1]);
          }
          any = true;
        }
        if (!any) continue;
        var alpha = (0.12 + 0.75 * (band + 1) / BANDS).toFixed(3);
        for (k = 0; k < colours; k++) { ctx.strokeStyle = "rgba(" + GRGB[k] + "," + alpha + ")"; ctx.stroke(paths[k]); }
      }
    }

    function routeAt(gi, t) {
      var R = D.routes || [], best = null;
      for (var k = 0; k < R.length; k++) if (R[k].g === gi && R[k].t <= t + 1e-9) best = R[k];
      return best;
    }

    function drawGroups(u) {
      var gi, g, i, p;
      for (gi = 0; gi < cur.g.length; gi++) {
        g = cur.g[gi];
        var rt = layers.route ? routeAt(gi, cur.t) : null;
        if (rt && rt.p.length >= 4) {
          ctx.strokeStyle = ctx.fillStyle = C.route; ctx.lineWidth = 1.6 * u; ctx.setLineDash([7 * u, 4 * u]);
          poly(ctx, rt.p, false); ctx.stroke(); ctx.setLineDash([]);
          ctx.beginPath();
          for (i = 2; i + 3 < rt.p.length; i += 2) {
            p = px(rt.p[i], rt.p[i + 1]); ctx.moveTo(p[0] + 2 * u, p[1]); ctx.arc(p[0], p[1], 2.0 * u, 0, TAU);
          }
          ctx.fill();
        }
        if (layers.boundary && g.b.length >= 4 && g.k !== "none") {
          ctx.strokeStyle = GC[gi % GC.length]; ctx.lineCap = "round";
          if (g.k === "spline") { ctx.setLineDash([0.01, 5 * u]); ctx.lineWidth = 2.6 * u; }
          else if (g.k === "ellipse") { ctx.setLineDash([6 * u, 4 * u]); ctx.lineWidth = 1.0 * u; ctx.lineCap = "butt"; }
          else { ctx.setLineDash([]); ctx.lineWidth = 1.8 * u; }
          poly(ctx, g.b, true); ctx.stroke(); ctx.setLineDash([]);
        }
        if (layers.sensors && g.se.length) {
          var c = px(g.c[0], g.c[1]);
          for (var blocked = 0; blocked < 2; blocked++) {
            var col = blocked ? C.blocked : C.sensor;
            ctx.strokeStyle = ctx.fillStyle = col; ctx.lineWidth = (blocked ? 1.4 : 0.9) * u;
            var rays = new Path2D(), dots = new Path2D();
            for (i = 0; i + 1 < g.se.length; i += 2) {
              if ((g.sb[i / 2] === 1) !== (blocked === 1)) continue;
              p = px(g.se[i], g.se[i + 1]);
              rays.moveTo(c[0], c[1]); rays.lineTo(p[0], p[1]);
              dots.moveTo(p[0] + 2.2 * u, p[1]); dots.arc(p[0], p[1], 2.2 * u, 0, TAU);
            }
            ctx.stroke(rays); ctx.fill(dots);
          }
        }
        if (layers.nodes) {
          ctx.fillStyle = C.node; var s = 3.2 * u;
          ctx.beginPath();
          for (i = 0; i + 1 < g.n.length; i += 2) { p = px(g.n[i], g.n[i + 1]); ctx.rect(p[0] - s, p[1] - s, 2 * s, 2 * s); }
          ctx.fill();
        }
        if (layers.refs && g.r.length && st.crowded) {
          ctx.fillStyle = C.ref; ctx.beginPath();
          for (i = 0; i + 1 < g.r.length; i += 2) { p = px(g.r[i], g.r[i + 1]); ctx.rect(p[0] - 0.5, p[1] - 0.5, 1, 1); }
          ctx.fill();
        } else if (layers.refs && g.r.length) {
          ctx.strokeStyle = C.ref; ctx.lineWidth = 1.2 * u; var r = 2.8 * u;
          ctx.beginPath();
          for (i = 0; i + 1 < g.r.length; i += 2) {
            p = px(g.r[i], g.r[i + 1]);
            ctx.moveTo(p[0] - r, p[1] - r); ctx.lineTo(p[0] + r, p[1] + r);
            ctx.moveTo(p[0] - r, p[1] + r); ctx.lineTo(p[0] + r, p[1] - r);
          }
          ctx.stroke();
        }
      }
    }

    function bodySize(u, body) {
      var min = 2.2 * u, rx = Math.max(body[0] * view.s, min), ry = Math.max(body[1] * view.s, min * 0.65);
      if (body[0] === body[1]) ry = rx; else if (ry >= rx) rx = ry * 1.01;
      return [rx, ry];
    }

    // Level of detail: when robots are packed closer on screen than the
    // smallest drawn body, bodies are drawn as dots without outline or
    // heading tick (and reference points as dots), so a large swarm stays
    // legible and quick to draw.
    function crowded(u) {
      if (N < 200) return false;
      var a = cur.a, x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
      for (var k = 0; k + 1 < a.length; k += 6) {
        x0 = Math.min(x0, a[k]); x1 = Math.max(x1, a[k]); y0 = Math.min(y0, a[k + 1]); y1 = Math.max(y1, a[k + 1]);
      }
      // Screen area per robot of the box they fill, against an 8 px pitch.
      var area = Math.max(x1 - x0, 0) * Math.max(y1 - y0, 0) * view.s * view.s;
      return area / N < Math.pow(8 * u, 2);
    }

    // Bodies in one path per colour, outlines and heading ticks in one each.
    // Bodies: one path per group colour for moving agents and one for
    // arrived ones (drawn faded), each filled and outlined; red rings
    // round those outside their boundary; heading ticks in one path.
    function drawAgents(u) {
      var a = cur.a, sizes = groups.map(function (g) { return bodySize(u, g.body || D.body); });
      var K = GC.length, moving = [], arrived = [], ring = new Path2D(), ticks = new Path2D();
      for (var k = 0; k < K; k++) { moving.push(new Path2D()); arrived.push(new Path2D()); }
      var dots = st.crowded, rings = 0;
      for (var id = 0; id < N; id++) {
        var o = id * 6, th = a[o + 2], fl = a[o + 5], gi = groupOf[id], sz = sizes[gi];
        var p = px(a[o], a[o + 1]);
        screen[2 * id] = p[0]; screen[2 * id + 1] = p[1];
        if (p[0] < -20 || p[1] < -20 || p[0] > view.w + 20 || p[1] > view.sh + 20) continue;
        var path = (fl & 1) ? arrived[gi % K] : moving[gi % K];
        if (dots) {
          var r = Math.max(0.75, Math.min(sz[0], sz[1]) * 0.5);
          path.rect(p[0] - r, p[1] - r, 2 * r, 2 * r);
          if (fl & 2) { ring.rect(p[0] - r - 1, p[1] - r - 1, 2 * r + 2, 2 * r + 2); rings++; }
          continue;
        }
        path.moveTo(p[0] + Math.cos(-th) * sz[0], p[1] + Math.sin(-th) * sz[0]);
        path.ellipse(p[0], p[1], sz[0], sz[1], -th, 0, TAU);
        if (fl & 2) {
          ring.moveTo(p[0] + Math.cos(-th) * sz[0], p[1] + Math.sin(-th) * sz[0]);
          ring.ellipse(p[0], p[1], sz[0], sz[1], -th, 0, TAU); rings++;
        }
        ticks.moveTo(p[0], p[1]);
        ticks.lineTo(p[0] + Math.cos(th) * sz[0] * 1.7, p[1] - Math.sin(th) * sz[0] * 1.7);
      }
      for (k = 0; k < K; k++) {
        ctx.fillStyle = GC[k]; ctx.fill(moving[k]);
        ctx.globalAlpha = 0.4; ctx.fill(arrived[k]); ctx.globalAlpha = 1;
      }
      if (!dots) {
        ctx.strokeStyle = C.edge; ctx.lineWidth = 0.9 * u;
        for (k = 0; k < K; k++) { ctx.stroke(moving[k]); ctx.stroke(arrived[k]); }
        ctx.lineWidth = 1.3 * u; ctx.stroke(ticks);
      }
      if (rings) { ctx.strokeStyle = C.outside; ctx.lineWidth = 2.2 * u; ctx.stroke(ring); }
    }

    // An arrow on each formation's centre along its heading.
    // (One path per colour and one outline path for all: a swarm's 67 arrows in 9 calls.)
    function drawArrows(u) {
      var len = 22 * u, half = 2.2 * u, head = 8 * u, K = GC.length, fills = [], outline = new Path2D(), k;
      var pts = [[0, half], [len - head, half], [len - head, 2.6 * half], [len, 0], [len - head, -2.6 * half], [len - head, -half], [0, -half]];
      for (k = 0; k < K; k++) fills.push(new Path2D());
      for (var gi = 0; gi < cur.g.length; gi++) {
        var g = cur.g[gi];
        if (!g || !g.c) continue;
        var c = px(g.c[0], g.c[1]), dx = Math.cos(g.h), dy = -Math.sin(g.h), nx = -dy, ny = dx;
        if (c[0] < -len || c[1] < -len || c[0] > view.w + len || c[1] > view.sh + len) continue;
        var one = new Path2D();
        for (var i = 0; i < pts.length; i++) {
          var x = c[0] + dx * pts[i][0] + nx * pts[i][1], y = c[1] + dy * pts[i][0] + ny * pts[i][1];
          if (i === 0) one.moveTo(x, y); else one.lineTo(x, y);
        }
        one.closePath(); fills[gi % K].addPath(one); outline.addPath(one);
      }
      for (k = 0; k < K; k++) { ctx.fillStyle = GC[k]; ctx.fill(fills[k]); }
      ctx.strokeStyle = C.ink; ctx.lineWidth = 0.9 * u; ctx.stroke(outline);
    }

    // Benchmark timings (`?bench=`): null unless api.bench is running.
    var prof = null;
    // Adds the time since the last mark to part `name`, the part's
    // rasterisation included (forced by reading one pixel back: a canvas
    // may defer its drawing until then).
    function mark(name) {
      if (!prof) return;
      ctx.getImageData(0, 0, 1, 1);
      var t = performance.now();
      prof.parts[name] = (prof.parts[name] || 0) + t - prof.t; prof.t = t;
    }

    function draw() {
      var u = ui();
      if (st.follow >= 0 && F.length) { var c = followCentre(); view.cx = c[0]; view.cy = c[1]; }
      var key = [view.w, view.sh, view.s, view.cx, view.cy].join(",");
      var dpr = window.devicePixelRatio || 1;
      if (key !== view.key) {
        bgx.setTransform(dpr, 0, 0, dpr, 0, 0); drawStatic(bgx, u); view.key = key;
        if (prof) bgx.getImageData(0, 0, 1, 1);
        mark("world");
      }
      ctx.setTransform(1, 0, 0, 1, 0, 0);
      ctx.drawImage(bg, 0, 0);
      ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
      drawScale(u);
      timeEl.textContent = "t = " + cur.t.toFixed(1) + " / " + T_END.toFixed(1) + " s";
      mark("blit");
      if (!F.length) return;
      ctx.save(); ctx.beginPath(); ctx.rect(0, 0, view.w, view.sh); ctx.clip();
      st.crowded = crowded(u);
      if (layers.trails && D.trail > 0) drawTrails(u);
      mark("trails");
      drawGroups(u);
      mark("groups");
      drawAgents(u);
      mark("agents");
      drawArrows(u);
      ctx.restore();
      mark("arrows");
    }

    function setTime(t) {
      if (!F.length) { draw(); return; }
      t = Math.max(F[0].t, Math.min(F[F.length - 1].t, Number(t) || 0));
      st.t = t; stateAt(t); st.fi = cur.fi; slider.value = String(st.fi);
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
    // Keyboard shortcuts (listed under the canvas).
    function stepFrame(d) {
      if (!F.length) return;
      setPlaying(false);
      var k = Math.max(0, Math.min(F.length - 1, frameAt(st.t) + d));
      if (d < 0 && F[frameAt(st.t)].t < st.t - 1e-9) k = frameAt(st.t);
      setTime(F[k].t);
    }
    function nextFollow() { setFollow(st.follow + 1 < groups.length ? st.follow + 1 : -1); draw(); }
    document.addEventListener("keydown", function (e) {
      if (e.target.tagName === "SELECT" || e.target.tagName === "INPUT" && e.target.type !== "checkbox") return;
      var k = e.key, mid = [view.w / 2, view.sh / 2];
      if (e.code === "Space") { e.preventDefault(); setPlaying(!st.playing); }
      else if (k === "ArrowRight") { e.preventDefault(); stepFrame(1); }
      else if (k === "ArrowLeft") { e.preventDefault(); stepFrame(-1); }
      else if (k === "+" || k === "=") zoomAt(1.25, mid[0], mid[1]);
      else if (k === "-" || k === "_") zoomAt(0.8, mid[0], mid[1]);
      else if (k === "0") { fit(); draw(); }
      else if (k === "f" || k === "F") nextFollow();
      else if (k === "Escape") { setFollow(-1); draw(); }
    });
    function local(e) { var r = cv.getBoundingClientRect(); return [e.clientX - r.left, e.clientY - r.top]; }
    // The robot drawn nearest to (mx, my) within reach of its body, or -1.
    function robotAt(mx, my) {
      var best = -1, bd = Math.max(9, bodySize(ui(), D.body)[0] + 4);
      if (my > view.sh) return -1;
      for (var id = 0; id < N; id++) {
        var dd = Math.hypot(screen[2 * id] - mx, screen[2 * id + 1] - my);
        if (dd < bd) { bd = dd; best = id; }
      }
      return best;
    }
    // Wheel: zoom about the pointer.
    cv.addEventListener("wheel", function (e) {
      e.preventDefault();
      var m = local(e), d = e.deltaMode === 1 ? e.deltaY * 16 : e.deltaY;
      zoomAt(Math.exp(-d * 0.0015), m[0], m[1]);
    }, { passive: false });
    // Pointers: one drags the view, two pinch-zoom about their midpoint;
    // a press that does not move is a click (follow the robot's group).
    var pointers = {}, drag = null;
    cv.addEventListener("pointerdown", function (e) {
      pointers[e.pointerId] = local(e);
      if (cv.setPointerCapture) { try { cv.setPointerCapture(e.pointerId); } catch (err) { /* synthetic pointer */ } }
      drag = { start: local(e), moved: 0 };
    });
    cv.addEventListener("pointermove", function (e) {
      var m = local(e), prev = pointers[e.pointerId];
      if (!prev) {
        var id = robotAt(m[0], m[1]);
        if (id < 0) tip.style.display = "none"; else showTip(id, m[0], m[1]);
        return;
      }
      var ids = Object.keys(pointers);
      if (ids.length >= 2) {
        var a = pointers[ids[0]], b = pointers[ids[1]];
        var d0 = Math.hypot(a[0] - b[0], a[1] - b[1]);
        pointers[e.pointerId] = m;
        a = pointers[ids[0]]; b = pointers[ids[1]];
        var d1 = Math.hypot(a[0] - b[0], a[1] - b[1]);
        if (d0 > 0 && d1 > 0) zoomAt(d1 / d0, (a[0] + b[0]) / 2, (a[1] + b[1]) / 2);
      } else {
        pointers[e.pointerId] = m;
        var dx = m[0] - prev[0], dy = m[1] - prev[1];
        if (drag) drag.moved += Math.abs(dx) + Math.abs(dy);
        if (drag && drag.moved > 3) { tip.style.display = "none"; panBy(dx, dy); }
      }
    });
    function release(e) {
      var m = local(e), was = pointers[e.pointerId];
      delete pointers[e.pointerId];
      if (was && drag && drag.moved <= 3 && Object.keys(pointers).length === 0) {
        var id = robotAt(m[0], m[1]);
        if (id >= 0) { setFollow(groupOf[id]); draw(); }
      }
      if (!Object.keys(pointers).length) drag = null;
    }
    cv.addEventListener("pointerup", release);
    cv.addEventListener("pointercancel", function (e) { delete pointers[e.pointerId]; drag = null; });
    cv.addEventListener("dblclick", function (e) { e.preventDefault(); fit(); draw(); });
    if (followSel) {
      groups.forEach(function (g, gi) {
        var o = document.createElement("option"); o.value = String(gi); o.textContent = groupName(gi); followSel.appendChild(o);
      });
      followSel.addEventListener("change", function () { setFollow(Number(followSel.value)); draw(); });
    }
    // The tooltip beside the pointer, kept inside the canvas.
    function showTip(id, mx, my) {
      var a = cur.a, o = id * 6;
      tip.textContent = "agent " + id + " (" + groupName(groupOf[id]) + ")\nx = " + a[o].toFixed(3) + " m\ny = " + a[o + 1].toFixed(3) + " m" +
        "\nheading = " + (a[o + 2] * 180 / Math.PI).toFixed(1) + "\u00b0\nv = " + a[o + 3].toFixed(3) + " m/s" +
        "\n\u03c9 = " + a[o + 4].toFixed(3) + " rad/s\narrived: " + ((a[o + 5] & 1) ? "yes" : "no") +
        "\noutside: " + ((a[o + 5] & 2) ? "yes" : "no");
      tip.style.display = "block";
      var tw = tip.offsetWidth, th = tip.offsetHeight, x0 = cv.offsetLeft, y0 = cv.offsetTop;
      var x = mx + 24, y = my + 14;
      if (x + tw > view.w - 4) x = mx - 16 - tw;
      if (y + th > view.h - 4) y = my - 14 - th;
      x = Math.max(4, Math.min(x, view.w - tw - 4)); y = Math.max(4, Math.min(y, view.h - th - 4));
      tip.style.left = (x0 + x) + "px"; tip.style.top = (y0 + y) + "px";
      extra.tip = { x: x, y: y, w: tw, h: th, canvas_w: view.w, canvas_h: view.h };
    }
    cv.addEventListener("mouseleave", function () { tip.style.display = "none"; });
    window.addEventListener("resize", function () { layout(); draw(); });

    // The legend: each group's colour and name (their count beyond eight), what the marks mean, the shortcuts.
    (function legend() {
      var el = document.getElementById("legend"), html = [];
      function esc(t) { return String(t).replace(/&/g, "&amp;").replace(/</g, "&lt;"); }
      if (groups.length === 1) {
        html.push('<span class="sw" style="background:' + GC[0] + '"></span>robots');
      } else if (groups.length <= GC.length) {
        groups.forEach(function (g, gi) { html.push('<span class="sw" style="background:' + GC[gi] + '"></span>' + esc(groupName(gi))); });
      } else {
        html.push(groups.length + " formations (8 colours, repeating; follow one from the list)");
      }
      html.push('&nbsp; faded: arrived <span class="sw ring"></span>outside its boundary; arrow: formation heading');
      html.push('<br>keys: space play/pause, \u2190/\u2192 frame, +/\u2212 zoom, 0 or double-click fit, f follow next group, Esc stop following;' +
        ' wheel or pinch zooms, drag pans, click a robot to follow its group, hover for its state');
      el.innerHTML = html.join(" ");
    })();

    api.setTime = setTime;
    api.frameIndex = function () { return st.fi; };
    api.time = function () { return st.t; };
    api.drawnAgents = function () {
      var list = [];
      if (!F.length) return list;
      for (var id = 0; id < N; id++) list.push({ id: id, x: cur.a[id * 6], y: cur.a[id * 6 + 1] });
      return list;
    };
    api.play = function () { setPlaying(true); };
    api.view = function () { return { zoom: view.zoom, s: view.s, cx: view.cx, cy: view.cy, follow: st.follow, w: view.w, h: view.h, scene_h: view.sh }; };
    api.zoomAt = zoomAt; api.panBy = panBy; api.fit = function () { fit(); draw(); };
    api.follow = function (g) { setFollow(g); draw(); };
    api.screenOf = function (id) { return [screen[2 * id], screen[2 * id + 1]]; };
    // `?selftest=1`: drives the page with real events (wheel, drag,
    // double-click, a click on a robot, the follow list, keys) and records
    // the view after each in the test output.
    api.selfTest = function () {
      var r = cv.getBoundingClientRect(), log = {};
      function at(x, y) { return { clientX: r.left + x, clientY: r.top + y, bubbles: true, cancelable: true, pointerId: 1 }; }
      function snap() { var v = api.view(); return { zoom: v.zoom, cx: v.cx, cy: v.cy, follow: v.follow }; }
      log.start = snap(); log.scale_start = extra.scale;
      cv.dispatchEvent(new WheelEvent("wheel", Object.assign(at(view.w * 0.3, view.sh * 0.4), { deltaY: -800 })));
      log.wheel = snap(); log.scale_zoomed = extra.scale;
      cv.dispatchEvent(new PointerEvent("pointerdown", at(200, 100)));
      cv.dispatchEvent(new PointerEvent("pointermove", at(260, 130)));
      cv.dispatchEvent(new PointerEvent("pointerup", at(260, 130)));
      log.drag = snap();
      cv.dispatchEvent(new MouseEvent("dblclick", at(100, 100)));
      log.fit = snap();
      var target = Number(params.get("selftest")) || 0, p = api.screenOf(target);
      cv.dispatchEvent(new PointerEvent("pointerdown", at(p[0], p[1])));
      cv.dispatchEvent(new PointerEvent("pointerup", at(p[0], p[1])));
      log.click = snap(); log.click_group = groupOf[target];
      var c = followCentre(); log.click_centre = [c[0], c[1]];
      setTime(st.t + (T_END - st.t) / 2);
      log.follow_later = snap(); c = followCentre(); log.follow_later_centre = [c[0], c[1]];
      if (followSel) { followSel.value = String(groups.length - 1); followSel.dispatchEvent(new Event("change")); }
      log.list = snap();
      document.dispatchEvent(new KeyboardEvent("keydown", { key: "Escape", bubbles: true }));
      document.dispatchEvent(new KeyboardEvent("keydown", { key: "+", bubbles: true }));
      log.keys = snap();
      showTip(0, view.w - 2, view.h - 2); log.tip_corner = extra.tip;
      tip.style.display = "none";
      return log;
    };
    api.pause = function () { setPlaying(false); };

    // `?bench=n`: how long one frame of playback takes at this run's size.
    // Draws n states at times spread over the run (after 5 untimed ones)
    // and times each, by part: the interpolation (`stateAt`) and each part
    // of `draw` with its rasterisation (see `mark`). Returns
    // {n, agents, frames, crowded, median_ms, p95_ms, mean_ms, max_ms,
    // parts: {part: median ms}}; a frame's time is the sum of its parts.
    api.bench = function (n) {
      n = Math.max(1, Math.min(100000, Math.floor(n) || 1));
      if (!F.length) return null;
      var t0 = F[0].t, t1 = F[F.length - 1].t, totals = [], byPart = {}, warm = 5;
      for (var k = -warm; k < n; k++) {
        var t = t0 + (t1 - t0) * ((k + warm) % n + 0.5) / n;
        prof = { t: performance.now(), parts: {} };
        var a = prof.t;
        stateAt(t); st.t = t; st.fi = cur.fi;
        mark("state");
        draw();
        var total = performance.now() - a;
        if (k < 0) continue;
        totals.push(total);
        for (var name in prof.parts) (byPart[name] = byPart[name] || []).push(prof.parts[name]);
      }
      prof = null;
      var parts = {};
      for (var name2 in byPart) parts[name2] = quantile(byPart[name2], 0.5);
      var mean = totals.reduce(function (s, x) { return s + x; }, 0) / totals.length;
      return { n: n, agents: N, frames: F.length, crowded: !!st.crowded, median_ms: quantile(totals, 0.5),
        p95_ms: quantile(totals, 0.95), mean_ms: mean, max_ms: quantile(totals, 1), parts: parts };
    };
    // The nearest-rank q-quantile of xs (sorted in place).
    function quantile(xs, q) {
      xs.sort(function (x, y) { return x - y; });
      return xs.length ? xs[Math.min(xs.length - 1, Math.max(0, Math.ceil(q * xs.length) - 1))] : null;
    }

    document.title = D.title;
    layout();
    fit();
    // `?zoom=4&follow=1`: open zoomed in, following group 1 (a view to share).
    if (params.has("zoom")) { view.zoom = Math.max(0.25, Math.min(500, Number(params.get("zoom")) || 1)); view.s = view.s0 * view.zoom; }
    if (params.has("follow")) setFollow(Number(params.get("follow")));
    if (params.has("bench")) extra.bench = api.bench(Number(params.get("bench")) || 100);
    setTime(params.has("t") ? parseFloat(params.get("t")) : (F.length ? F[0].t : 0));
    if (params.has("selftest")) extra.selftest = api.selfTest();
    if (params.has("hover")) {
      var h = Number(params.get("hover"));
      if (h >= 0 && h < N) showTip(h, screen[2 * h], screen[2 * h + 1]);
    }
    api.ready = true;
  } catch (e) {
    window.__flockformErrors.push(String(e && e.stack || e));
  }
  report();
  window.addEventListener("load", report);
})();
