// The replay page's viewer (embedded by html.rs). Reads the JSON in
// #flockform-data: world geometry, goals, groups (agent ranges and body
// sizes), the group colours (palette), routes and frames
// ({t, s, a: [x,y,θ,v,ω,flags]*, g: [...]}).
// Between two frames it interpolates. Drawing is sized for 1,000 agents
// (`?bench=N` times it; scripts/replay-bench, docs/PERFORMANCE.md): the
// static world goes into a layer a quarter of the view larger on each
// side, drawn again only on a new layout or zoom or when the view moves
// past that margin; many small shapes are filled or stroked 64 to a path;
// tiny dots are `fillRect` squares; large runs draw lines up to 1.5 px as
// 1 px ones; groups out of view are skipped. The camera: a zoom factor
// over the fitted view and the world point at the scene's centre; the
// scale bar sits in a strip under the scene, never over it.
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
    // Group colours (`#rrggbb`, and "r,g,b" for the trails' rgba()): the
    // library's one palette (output::palette, Okabe-Ito), from the page's data.
    var GC = D.palette && D.palette.length ? D.palette : ["#0072b2"];
    var GRGB = GC.map(function (h) { return [1, 3, 5].map(function (i) { return parseInt(h.substr(i, 2), 16); }).join(","); });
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
      // The static layer reaches a quarter of the view beyond each side, so
      // a pan or a followed group moves it without a redraw.
      view.mx = Math.ceil(w / 4); view.my = Math.ceil(sh / 4);
      cv.width = Math.round(w * dpr); cv.height = Math.round(view.h * dpr);
      bg.width = Math.round((w + 2 * view.mx) * dpr); bg.height = Math.round((sh + 2 * view.my) * dpr);
      cv.style.width = w + "px"; cv.style.height = view.h + "px";
      ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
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

    // Obstacles, world frame and goals, into the static layer `c` (whose
    // origin is the view's top left corner): drawn again only when the
    // layout or the zoom changes, or the view moves past the layer's margin.
    function drawStatic(c, u) {
      var i, q, p;
      c.fillStyle = "#ffffff"; c.fillRect(-view.mx, -view.my, view.w + 2 * view.mx, view.sh + 2 * view.my);
      c.save(); c.beginPath(); c.rect(-view.mx, -view.my, view.w + 2 * view.mx, view.sh + 2 * view.my); c.clip();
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

    // Many small shapes go 64 to a path: Chromium's software canvas
    // rasterises one path of a thousand shapes several times slower than
    // the same shapes in paths of 64 (docs/PERFORMANCE.md, "The replay
    // page"). `paint(path)` fills or strokes one full path, sets its own style.
    var CHUNK = 64;
    function Batch(paint) { this.paint = paint; this.p = new Path2D(); this.n = 0; }
    // Counts a shape added to `this.p`; paints the path when it is full.
    Batch.prototype.add = function () { if (++this.n >= CHUNK) this.flush(); };
    Batch.prototype.flush = function () {
      if (this.n) { this.paint(this.p); this.p = new Path2D(); this.n = 0; }
    };
    // A line width of `w` px, or with 200 agents or more 1 px for any width
    // up to 1.5: the canvas draws 1 px lines on a fast path, several times
    // quicker than 1.1 px ones.
    function thin(w) { return N >= 200 && w <= 1.5 ? 1 : w; }
    function onScreen(x, y, pad) { return x >= -pad && y >= -pad && x <= view.w + pad && y <= view.sh + pad; }

    // Trails: each frame's positions back to `trail` seconds, then the
    // current ones; batched by opacity band and group colour.
    function drawTrails(u) {
      var now = cur.t, secs = D.trail, BANDS = 6, fi = cur.fi, start = fi, k;
      while (start > 0 && F[start - 1].t >= now - secs) start--;
      var pts = [];
      for (k = start; k <= fi; k++) if (F[k].t < now - 1e-9) pts.push(F[k]);
      pts.push({ t: now, a: cur.a });
      if (pts.length < 2) return;
      ctx.lineWidth = thin(1.4 * u); ctx.lineCap = "round"; ctx.lineJoin = "round";
      var colours = Math.min(GC.length, groups.length), batches = [], style = [];
      for (k = 0; k < colours; k++) {
        batches.push(new Batch((function (k) { return function (path) { ctx.strokeStyle = style[k]; ctx.stroke(path); }; })(k)));
      }
      for (var band = 0; band < BANDS; band++) {
        var alpha = (0.12 + 0.75 * (band + 1) / BANDS).toFixed(3);
        for (k = 0; k < colours; k++) style[k] = "rgba(" + GRGB[k] + "," + alpha + ")";
        for (var j = 0; j + 1 < pts.length; j++) {
          var b = Math.min(BANDS - 1, Math.max(0, Math.floor((1 - (now - pts[j + 1].t) / secs) * BANDS)));
          if (b !== band) continue;
          var A = pts[j].a, Z = pts[j + 1].a;
          for (var id = 0; id < N; id++) {
            var p = px(A[id * 6], A[id * 6 + 1]), q = px(Z[id * 6], Z[id * 6 + 1]);
            if (!onScreen(p[0], p[1], 4) && !onScreen(q[0], q[1], 4)) continue;
            var bt = batches[groupOf[id] % GC.length];
            bt.p.moveTo(p[0], p[1]); bt.p.lineTo(q[0], q[1]); bt.add();
          }
        }
        for (k = 0; k < colours; k++) batches[k].flush();
      }
    }

    // Each group's routes in time order, each with its bounding box, so a
    // frame finds a group's current route without a scan of them all.
    var routesOf = groups.map(function () { return []; });
    (D.routes || []).forEach(function (r) {
      if (!routesOf[r.g] || r.p.length < 4) return;
      var bb = [Infinity, Infinity, -Infinity, -Infinity];
      for (var i = 0; i + 1 < r.p.length; i += 2) grow(bb, r.p[i], r.p[i + 1]);
      routesOf[r.g].push({ t: r.t, p: r.p, bb: bb });
    });
    routesOf.forEach(function (list) { list.sort(function (x, y) { return x.t - y.t; }); });
    function routeAt(gi, t) {
      var list = routesOf[gi] || [], best = null;
      for (var k = 0; k < list.length && list[k].t <= t + 1e-9; k++) best = list[k];
      return best;
    }
    function grow(bb, x, y) {
      if (x < bb[0]) bb[0] = x; if (y < bb[1]) bb[1] = y; if (x > bb[2]) bb[2] = x; if (y > bb[3]) bb[3] = y;
    }
    // Whether the world box bb, widened by pad px, reaches into the scene.
    function visible(bb, pad) {
      var a = px(bb[0], bb[3]), b = px(bb[2], bb[1]);
      return b[0] >= -pad && a[0] <= view.w + pad && b[1] >= -pad && a[1] <= view.sh + pad;
    }
    // Adds the polyline `flat` (x, y, x, y, …) to path `P`, closed if asked.
    function addPoly(P, flat, close) {
      for (var i = 0; i + 1 < flat.length; i += 2) {
        var p = px(flat[i], flat[i + 1]);
        if (i === 0) P.moveTo(p[0], p[1]); else P.lineTo(p[0], p[1]);
      }
      if (close && flat.length >= 4) P.closePath();
    }

    // Dots every `gap` px along the screen polyline `flat` (closed), of
    // diameter `d` px and colour `col`: discs into batch `bt`, or below
    // 3 px, where a square and a disc look alike, squares (`fillRect`, far
    // quicker than any path).
    function dotted(bt, col, flat, gap, d) {
      var n = flat.length >> 1, carry = 0, r = d / 2, prev = px(flat[0], flat[1]);
      for (var i = 1; i <= n; i++) {
        var q = px(flat[(i % n) * 2], flat[(i % n) * 2 + 1]);
        var dx = q[0] - prev[0], dy = q[1] - prev[1], len = Math.hypot(dx, dy), at = carry;
        for (; at < len; at += gap) {
          var x = prev[0] + dx * at / len, y = prev[1] + dy * at / len;
          if (d < 3) { ctx.fillStyle = col; ctx.fillRect(x - r, y - r, d, d); continue; }
          bt.p.moveTo(x + r, y); bt.p.arc(x, y, r, 0, TAU); bt.add();
        }
        carry = at - len; prev = q;
      }
    }

    // Routes, boundaries, sensors, control nodes and reference points of
    // every group in view, layer by layer, batched by colour and style.
    var shown = new Uint8Array(groups.length + 1), bb = [0, 0, 0, 0];
    function drawGroups(u) {
      var gi, g, i, p, k, K = GC.length, G = cur.g.length;
      var dotRefs = st.crowded, rr = 2.8 * u, s = 3.2 * u, tipR = 2.2 * u;
      function fill(col) { return new Batch(function (path) { ctx.fillStyle = col; ctx.fill(path); }); }
      function stroke(col, w, dash, cap) {
        return new Batch(function (path) {
          ctx.strokeStyle = col; ctx.lineWidth = w; ctx.setLineDash(dash); ctx.lineCap = cap; ctx.stroke(path); ctx.setLineDash([]);
        });
      }
      function flush(list) { list.forEach(function (b) { b.flush(); }); }
      if (shown.length < G) shown = new Uint8Array(G);
      // Which groups reach into the view (their centre, boundary, sensors, nodes and reference points).
      for (gi = 0; gi < G; gi++) {
        g = cur.g[gi];
        bb[0] = bb[1] = Infinity; bb[2] = bb[3] = -Infinity;
        if (g.c) grow(bb, g.c[0], g.c[1]);
        [g.b, g.se, g.n, g.r].forEach(function (v) { for (var j = 0; j + 1 < v.length; j += 2) grow(bb, v[j], v[j + 1]); });
        shown[gi] = bb[0] <= bb[2] && visible(bb, 8 * u) ? 1 : 0;
      }
      if (layers.route) {
        var route = stroke(C.route, 1.6 * u, [7 * u, 4 * u], "butt"), routeDots = fill(C.route);
        for (gi = 0; gi < G; gi++) {
          var rt = routeAt(gi, cur.t);
          if (!rt || !visible(rt.bb, 4 * u)) continue;
          addPoly(route.p, rt.p, false); route.add();
          for (i = 2; i + 3 < rt.p.length; i += 2) {
            p = px(rt.p[i], rt.p[i + 1]); routeDots.p.moveTo(p[0] + 2 * u, p[1]); routeDots.p.arc(p[0], p[1], 2.0 * u, 0, TAU); routeDots.add();
          }
        }
        flush([route, routeDots]);
      }
      if (layers.boundary) {
        // By style (0 spline: dots, 1 ellipse: dashed, 2 polygon: solid) and colour.
        var bounds = [[], [], []];
        for (i = 0; i < K; i++) {
          bounds[0].push(fill(GC[i]));
          bounds[1].push(stroke(GC[i], thin(1.0 * u), [6 * u, 4 * u], "butt"));
          bounds[2].push(stroke(GC[i], thin(1.8 * u), [], "round"));
        }
        for (gi = 0; gi < G; gi++) {
          g = cur.g[gi];
          if (!shown[gi] || g.b.length < 4 || g.k === "none") continue;
          k = g.k === "spline" ? 0 : g.k === "ellipse" ? 1 : 2;
          if (k === 0) dotted(bounds[0][gi % K], GC[gi % K], g.b, 5 * u, 2.6 * u);
          else { addPoly(bounds[k][gi % K].p, g.b, true); bounds[k][gi % K].add(); }
        }
        flush(bounds[0].concat(bounds[1], bounds[2]));
      }
      if (layers.sensors) {
        var rays = [stroke(C.sensor, thin(0.9 * u), [], "butt"), stroke(C.blocked, thin(1.4 * u), [], "butt")];
        var tips = [fill(C.sensor), fill(C.blocked)];
        for (gi = 0; gi < G; gi++) {
          g = cur.g[gi];
          if (!shown[gi] || !g.se.length) continue;
          var c = px(g.c[0], g.c[1]);
          for (i = 0; i + 1 < g.se.length; i += 2) {
            var bl = g.sb[i / 2] === 1 ? 1 : 0;
            p = px(g.se[i], g.se[i + 1]);
            rays[bl].p.moveTo(c[0], c[1]); rays[bl].p.lineTo(p[0], p[1]); rays[bl].add();
            tips[bl].p.moveTo(p[0] + tipR, p[1]); tips[bl].p.arc(p[0], p[1], tipR, 0, TAU); tips[bl].add();
          }
        }
        flush([rays[0], tips[0], rays[1], tips[1]]);
      }
      if (layers.nodes) {
        ctx.fillStyle = C.node;
        for (gi = 0; gi < G; gi++) {
          g = cur.g[gi];
          if (!shown[gi]) continue;
          for (i = 0; i + 1 < g.n.length; i += 2) { p = px(g.n[i], g.n[i + 1]); ctx.fillRect(p[0] - s, p[1] - s, 2 * s, 2 * s); }
        }
      }
      if (layers.refs) {
        // Crowded: a pixel each; otherwise a cross each.
        var refs = stroke(C.ref, thin(1.2 * u), [], "butt");
        ctx.fillStyle = C.ref;
        for (gi = 0; gi < G; gi++) {
          g = cur.g[gi];
          if (!shown[gi]) continue;
          for (i = 0; i + 1 < g.r.length; i += 2) {
            p = px(g.r[i], g.r[i + 1]);
            if (dotRefs) { ctx.fillRect(p[0] - 0.5, p[1] - 0.5, 1, 1); continue; }
            refs.p.moveTo(p[0] - rr, p[1] - rr); refs.p.lineTo(p[0] + rr, p[1] + rr);
            refs.p.moveTo(p[0] - rr, p[1] + rr); refs.p.lineTo(p[0] + rr, p[1] - rr);
            refs.add();
          }
        }
        refs.flush();
      }
      ctx.lineCap = "butt";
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

    // A body's ellipse (radii rx, ry px, heading th) added to path P.
    function ellipse(P, x, y, rx, ry, th) {
      P.moveTo(x + Math.cos(th) * rx, y - Math.sin(th) * rx);
      P.ellipse(x, y, rx, ry, -th, 0, TAU);
    }

    // Bodies batched by group colour, moving agents filled and arrived ones
    // faded, each chunk outlined; red rings round those outside their
    // boundary; heading ticks in one batch.
    function drawAgents(u) {
      var a = cur.a, sizes = groups.map(function (g) { return bodySize(u, g.body || D.body); });
      var K = GC.length, moving = [], arrived = [], dots = st.crowded, edge = thin(0.9 * u);
      function body(col, alpha) {
        return new Batch(function (path) {
          ctx.globalAlpha = alpha; ctx.fillStyle = col; ctx.fill(path); ctx.globalAlpha = 1;
          if (!dots) { ctx.strokeStyle = C.edge; ctx.lineWidth = edge; ctx.stroke(path); }
        });
      }
      for (var k = 0; k < K; k++) { moving.push(body(GC[k], 1)); arrived.push(body(GC[k], 0.4)); }
      var ring = new Batch(function (path) { ctx.strokeStyle = C.outside; ctx.lineWidth = 2.2 * u; ctx.stroke(path); });
      var ticks = new Batch(function (path) { ctx.strokeStyle = C.edge; ctx.lineWidth = thin(1.3 * u); ctx.stroke(path); });
      for (var id = 0; id < N; id++) {
        var o = id * 6, th = a[o + 2], fl = a[o + 5], gi = groupOf[id], sz = sizes[gi];
        var p = px(a[o], a[o + 1]);
        screen[2 * id] = p[0]; screen[2 * id + 1] = p[1];
        if (!onScreen(p[0], p[1], 20)) continue;
        var bt = (fl & 1) ? arrived[gi % K] : moving[gi % K];
        if (dots) {
          var r = Math.max(0.75, Math.min(sz[0], sz[1]) * 0.5);
          ctx.fillStyle = GC[gi % K]; ctx.globalAlpha = (fl & 1) ? 0.4 : 1;
          ctx.fillRect(p[0] - r, p[1] - r, 2 * r, 2 * r); ctx.globalAlpha = 1;
          if (fl & 2) { ring.p.rect(p[0] - r - 1, p[1] - r - 1, 2 * r + 2, 2 * r + 2); ring.add(); }
          continue;
        }
        ellipse(bt.p, p[0], p[1], sz[0], sz[1], th); bt.add();
        if (fl & 2) { ellipse(ring.p, p[0], p[1], sz[0], sz[1], th); ring.add(); }
        ticks.p.moveTo(p[0], p[1]);
        ticks.p.lineTo(p[0] + Math.cos(th) * sz[0] * 1.7, p[1] - Math.sin(th) * sz[0] * 1.7); ticks.add();
      }
      for (k = 0; k < K; k++) { moving[k].flush(); arrived[k].flush(); }
      if (!dots) ticks.flush();
      ring.flush();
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
      // The static layer, drawn at the camera (view.bx, view.by), placed to
      // the nearest device pixel (at most half a pixel off).
      var key = [view.w, view.sh, view.s].join(","), dpr = window.devicePixelRatio || 1;
      var ox = Math.round((view.bx - view.cx) * view.s * dpr), oy = Math.round((view.cy - view.by) * view.s * dpr);
      if (key !== view.key || !(Math.abs(ox) <= view.mx * dpr && Math.abs(oy) <= view.my * dpr)) {
        view.bx = view.cx; view.by = view.cy; ox = oy = 0;
        bgx.setTransform(dpr, 0, 0, dpr, view.mx * dpr, view.my * dpr); drawStatic(bgx, u); view.key = key;
        if (prof) bgx.getImageData(0, 0, 1, 1);
        mark("world");
      }
      ctx.setTransform(1, 0, 0, 1, 0, 0);
      var sw = cv.width, shp = Math.round(view.sh * dpr);
      ctx.drawImage(bg, Math.round(view.mx * dpr) - ox, Math.round(view.my * dpr) - oy, sw, shp, 0, 0, sw, shp);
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
