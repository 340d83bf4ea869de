// The replay page's viewer (embedded by html.rs). Reads the JSON in
// #flockform-data: world geometry, goals, groups (agent ranges and body
// sizes), routes and frames ({t, s, a: [x,y,θ,v,ω,flags]*, g: [...]}).
// Between two frames it interpolates; bodies, trails and headings are drawn
// in a few batched paths, the static world once per layout.
(function () {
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
      agents: api.drawnAgents(), draw_ms: api.drawMs || null, errors: window.__flockformErrors
    });
  }
  try {
    var D = JSON.parse(document.getElementById("flockform-data").textContent);
    var F = D.frames, B = D.world.bounds, MARGIN = 12, TAU = 2 * Math.PI;
    var N = F.length ? F[0].a.length / 6 : 0;
    var cv = document.getElementById("view"), ctx = cv.getContext("2d");
    var bg = document.createElement("canvas"), bgx = bg.getContext("2d");
    var slider = document.getElementById("scrub"), timeEl = document.getElementById("time");
    var playBtn = document.getElementById("play"), speedSel = document.getElementById("speed");
    var tip = document.getElementById("tip");
    var layers = { trails: true, route: true, boundary: true, sensors: true, refs: true, nodes: true };
    var st = { t: F.length ? F[0].t : 0, fi: 0, playing: false, speed: 1, last: null };
    var view = { s: 1, ox: 0, oy: 0, w: 800, h: 400 };
    var C = { obstacle: "#969696", obstacleEdge: "#5a5a5a", frame: "#3c3c3c", goal: "#28963c", boundary: "#1e3cc8",
      node: "#141414", sensor: "#6eaa6e", blocked: "#dc1e1e", ref: "#aa3caa", agent: "#286edc", outside: "#f08c14",
      arrived: "#1ea046", edge: "#0a1432", trail: "40,110,220", route: "#e67800" };
    // Each agent's group, for its body size.
    var groups = D.groups && D.groups.length ? D.groups : [{ a: [0, N], body: D.body }];
    var groupOf = new Int32Array(N);
    groups.forEach(function (g, gi) { for (var i = g.a[0]; i < g.a[1] && i < N; i++) groupOf[i] = gi; });
    // The state drawn: interpolated agents and groups at time cur.t.
    var cur = { t: 0, fi: 0, a: new Float64Array(N * 6), g: [] };
    var screen = new Float64Array(N * 2);

    function layout() {
      var bw = Math.max(B[2] - B[0], 1e-9), bh = Math.max(B[3] - B[1], 1e-9);
      var w = Math.max(320, Math.min(window.innerWidth - 24, 1800));
      var hMax = Math.max(240, window.innerHeight - 110);
      var s = Math.min((w - 2 * MARGIN) / bw, (hMax - 2 * MARGIN) / bh);
      var h = Math.ceil(bh * s + 2 * MARGIN);
      w = Math.ceil(bw * s + 2 * MARGIN);
      view = { s: s, w: w, h: h, ox: (w - bw * s) / 2, oy: (h - bh * s) / 2 };
      var dpr = window.devicePixelRatio || 1;
      cv.width = bg.width = Math.round(w * dpr); cv.height = bg.height = Math.round(h * dpr);
      cv.style.width = w + "px"; cv.style.height = h + "px";
      ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
      bgx.setTransform(dpr, 0, 0, dpr, 0, 0);
      drawStatic(bgx, ui());
    }
    function px(x, y) { return [view.ox + (x - B[0]) * view.s, view.oy + (B[3] - y) * view.s]; }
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

    // Obstacles, world frame and goals: drawn once per layout.
    function drawStatic(c, u) {
      var i, q, p;
      c.fillStyle = "#ffffff"; c.fillRect(0, 0, view.w, view.h);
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
      for (var band = 0; band < BANDS; band++) {
        var any = false;
        ctx.beginPath();
        for (var j = 0; j + 1 < pts.length; j++) {
          var b = Math.min(BANDS - 1, Math.max(0, Math.floor((1 - (now - pts[j + 1].t) / secs) * BANDS)));
          if (b !== band) continue;
          var A = pts[j].a, Z = pts[j + 1].a;
          for (var id = 0; id < N; id++) {
            var p = px(A[id * 6], A[id * 6 + 1]), q = px(Z[id * 6], Z[id * 6 + 1]);
            ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]);
          }
          any = true;
        }
        if (!any) continue;
        ctx.strokeStyle = "rgba(" + C.trail + "," + (0.12 + 0.75 * (band + 1) / BANDS).toFixed(3) + ")";
        ctx.stroke();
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
          ctx.strokeStyle = C.boundary; ctx.lineCap = "round";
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
    function drawAgents(u) {
      var a = cur.a, sizes = groups.map(function (g) { return bodySize(u, g.body || D.body); });
      var fills = [new Path2D(), new Path2D(), new Path2D()], ticks = new Path2D();
      var dots = st.crowded, cols = [C.agent, C.outside, C.arrived];
      for (var id = 0; id < N; id++) {
        var o = id * 6, th = a[o + 2], fl = a[o + 5], sz = sizes[groupOf[id]];
        var p = px(a[o], a[o + 1]);
        screen[2 * id] = p[0]; screen[2 * id + 1] = p[1];
        var path = fills[(fl & 2) ? 1 : (fl & 1) ? 2 : 0];
        if (dots) {
          var r = Math.max(0.75, Math.min(sz[0], sz[1]) * 0.5);
          path.rect(p[0] - r, p[1] - r, 2 * r, 2 * r);
          continue;
        }
        path.moveTo(p[0] + Math.cos(-th) * sz[0], p[1] + Math.sin(-th) * sz[0]);
        path.ellipse(p[0], p[1], sz[0], sz[1], -th, 0, TAU);
        ticks.moveTo(p[0], p[1]);
        ticks.lineTo(p[0] + Math.cos(th) * sz[0] * 1.7, p[1] - Math.sin(th) * sz[0] * 1.7);
      }
      for (var k = 0; k < 3; k++) { ctx.fillStyle = cols[k]; ctx.fill(fills[k]); }
      if (dots) return;
      ctx.strokeStyle = C.edge; ctx.lineWidth = 0.9 * u;
      for (k = 0; k < 3; k++) ctx.stroke(fills[k]);
      ctx.lineWidth = 1.3 * u; ctx.stroke(ticks);
    }

    function draw() {
      var u = ui();
      ctx.setTransform(1, 0, 0, 1, 0, 0);
      ctx.drawImage(bg, 0, 0);
      var dpr = window.devicePixelRatio || 1;
      ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
      if (!F.length) return;
      st.crowded = crowded(u);
      if (layers.trails && D.trail > 0) drawTrails(u);
      drawGroups(u);
      drawAgents(u);
      var f = F[cur.fi];
      timeEl.textContent = "t = " + cur.t.toFixed(2) + " s  (frame " + (cur.fi + 1) + "/" + F.length + ", step " + f.s + ")";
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
    document.addEventListener("keydown", function (e) {
      if (e.code === "Space" && e.target.tagName !== "SELECT") { e.preventDefault(); setPlaying(!st.playing); }
    });
    cv.addEventListener("mousemove", function (e) {
      var r = cv.getBoundingClientRect(), mx = e.clientX - r.left, my = e.clientY - r.top;
      var best = -1, bd = Math.max(9, bodySize(ui(), D.body)[0] + 4);
      for (var id = 0; id < N; id++) {
        var dd = Math.hypot(screen[2 * id] - mx, screen[2 * id + 1] - my);
        if (dd < bd) { bd = dd; best = id; }
      }
      if (best < 0) { tip.style.display = "none"; return; }
      showTip(best, mx, my);
    });
    function showTip(id, mx, my) {
      var a = cur.a, o = id * 6;
      tip.textContent = "agent " + id + " (group " + groupOf[id] + ")\nx = " + a[o].toFixed(3) + " m\ny = " + a[o + 1].toFixed(3) + " m" +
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
    api.drawnAgents = function () {
      var list = [];
      if (!F.length) return list;
      for (var id = 0; id < N; id++) list.push({ id: id, x: cur.a[id * 6], y: cur.a[id * 6 + 1] });
      return list;
    };
    api.play = function () { setPlaying(true); };
    api.pause = function () { setPlaying(false); };

    // Mean time to draw one state over n times spread across the run, ms
    // (`?bench=n`: how responsive playback is for this run's size).
    api.bench = function (n) {
      if (!F.length) return 0;
      var t0 = F[0].t, t1 = F[F.length - 1].t, start = performance.now();
      for (var k = 0; k < n; k++) setTime(t0 + (t1 - t0) * (k + 0.5) / n);
      return (performance.now() - start) / n;
    };

    document.title = D.title;
    layout();
    if (params.has("bench")) api.drawMs = api.bench(Number(params.get("bench")) || 20);
    setTime(params.has("t") ? parseFloat(params.get("t")) : (F.length ? F[0].t : 0));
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
