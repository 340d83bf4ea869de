//! Render module: real content checks on a small synthetic world and run.

use flockform::guidance::RouteSample;
use flockform::math::{Aabb, PI, Real, Vec2, v2};
use flockform::render::*;
use flockform::sim::record::{AgentSample, BoundaryKind, Frame, GroupInfo, GroupSample, Recording};
use flockform::world::{Obstacle, World};
use std::path::Path;

const N_FRAMES: usize = 50;

fn world() -> World {
    World::new(
        Aabb::from_corners(v2(0.0, 0.0), v2(10.0, 5.0)),
        &[
            Obstacle::Rectangle {
                center: v2(3.0, 4.0),
                size: v2(2.0, 1.0),
                angle: 0.0,
            },
            Obstacle::Polygon(vec![v2(6.0, 0.5), v2(8.0, 0.5), v2(8.0, 1.5), v2(6.0, 1.5)]),
        ],
    )
}

fn agent_pos(k: usize, id: usize) -> Vec2 {
    v2(1.0 + 0.15 * k as Real, 2.0 + 0.5 * id as Real)
}

/// 3 agents moving in +x in a line across y, one LS-fit group.
fn recording() -> Recording {
    let frames = (0..N_FRAMES)
        .map(|k| {
            let agents: Vec<AgentSample> = (0..3)
                .map(|id| {
                    let p = agent_pos(k, id);
                    AgentSample {
                        x: p.x,
                        y: p.y,
                        theta: 0.0,
                        v: 1.5,
                        omega: 0.0,
                        arrived: false,
                        outside: id == 2 && k > 40,
                    }
                })
                .collect();
            let c = agent_pos(k, 1);
            let ring = |n: usize, a: Real, b: Real| -> Vec<Vec2> {
                (0..n)
                    .map(|i| {
                        c + v2(
                            a * (i as Real * 2.0 * PI / n as Real).cos(),
                            b * (i as Real * 2.0 * PI / n as Real).sin(),
                        )
                    })
                    .collect()
            };
            let g = GroupSample {
                center: c,
                heading: 0.0,
                nodes: ring(8, 1.0, 0.8),
                sensor_ends: ring(8, 1.3, 1.1),
                sensor_blocked: (0..8).map(|i| i == 2).collect(),
                boundary_kind: BoundaryKind::LsFit,
                boundary: ring(32, 0.9, 0.7),
                refs: (0..3).map(|id| agent_pos(k, id) + v2(0.05, 0.0)).collect(),
                area_ratio: 1.0 - 0.002 * k as Real,
            };
            Frame {
                t: 0.1 * k as Real,
                step: 2 * k as u64,
                agents,
                groups: vec![g],
            }
        })
        .collect();
    Recording {
        dt: 0.05,
        every: 2,
        body: (0.12, 0.08),
        sensing: (0.3, 0.2),
        goals: vec![(v2(9.4, 2.5), 0.4); 3],
        groups: vec![GroupInfo {
            name: String::new(),
            agents: 0..3,
            body: (0.12, 0.08),
            sensing: (0.3, 0.2),
        }],
        frames,
        // A first route, and a re-plan at t = 1.5 s with one more vertex.
        routes: vec![
            RouteSample {
                t: 0.0,
                group: 0,
                points: vec![v2(0.5, 2.5), v2(5.0, 4.0), v2(9.4, 2.5)],
            },
            RouteSample {
                t: 1.5,
                group: 0,
                points: vec![v2(4.0, 3.0), v2(6.0, 4.2), v2(8.0, 4.0), v2(9.4, 2.5)],
            },
        ],
        map: None,
    }
}

fn px_color(pm: &tiny_skia::Pixmap, p: (f32, f32)) -> Rgba {
    pixel_rgba(pm, p.0.round() as u32, p.1.round() as u32).expect("pixel in image")
}

fn close(a: Rgba, b: Rgba, tol: i32) -> bool {
    (a.r as i32 - b.r as i32).abs() <= tol
        && (a.g as i32 - b.g as i32).abs() <= tol
        && (a.b as i32 - b.b as i32).abs() <= tol
}

/// The body of `<g id="name" ...>` up to its first closing tag (layer groups
/// hold no nested groups except boundary kinds).
fn group<'a>(svg: &'a str, id: &str) -> Option<&'a str> {
    let start = svg.find(&format!("<g id=\"{id}\""))?;
    let line = svg[..start].rfind('\n').map_or(0, |i| i + 1);
    let indent = &svg[line..start];
    let rest = &svg[start..];
    let end = rest.find(&format!("\n{indent}</g>")).unwrap_or(rest.len());
    Some(&rest[..end])
}

#[test]
fn snapshot_png_has_obstacles_and_agents_where_the_world_puts_them() {
    let (w, rec) = (world(), recording());
    let opts = SnapshotOptions::default();
    let (view, width, height) = snapshot_view(&w, &opts);
    let scene = snapshot(&w, &rec, N_FRAMES - 1, &opts);
    assert_eq!((scene.width, scene.height), (width, height));
    let png = scene.to_png().unwrap();
    let pm = tiny_skia::Pixmap::decode_png(&png).unwrap();
    assert_eq!((pm.width(), pm.height()), (width, height));
    // Obstacles.
    assert!(close(
        px_color(&pm, view.px(v2(7.0, 1.0))),
        palette::OBSTACLE,
        2
    ));
    assert!(close(
        px_color(&pm, view.px(v2(3.0, 4.0))),
        palette::OBSTACLE,
        2
    ));
    // Free space.
    assert_eq!(px_color(&pm, view.px(v2(4.5, 0.3))), palette::BACKGROUND);
    // Agent bodies (behind the centre; the heading tick points forward).
    let last = &rec.frames[N_FRAMES - 1];
    for (id, a) in last.agents.iter().enumerate() {
        // Every body in its group's colour (one group here), whether
        // outside its boundary or not...
        let c = px_color(&pm, view.px(v2(a.x - 0.06, a.y)));
        assert!(close(c, palette::AGENT, 6), "agent {id}: {c:?}");
        // ...and a red ring at the rim of those outside it.
        let rim = px_color(&pm, view.px(v2(a.x - 0.12, a.y)));
        let red = rim.r > 180 && rim.g < 90 && rim.b < 90;
        assert_eq!(red, a.outside, "agent {id} rim {rim:?}");
    }
    // The blocked sensor ray (index 2 points +y) is red half-way out.
    let g = &last.groups[0];
    let mid = g.center + (g.sensor_ends[2] - g.center) * 0.8;
    let c = px_color(&pm, view.px(mid));
    assert!(
        c.r > 180 && c.g < 90 && c.b < 90,
        "blocked sensor colour {c:?}"
    );
}

#[test]
fn zoomed_snapshot_clips_obstacles_to_the_figure_area() {
    let (w, rec) = (world(), recording());
    let mut opts = SnapshotOptions::default();
    opts.style.region = Some(Aabb::around(v2(3.0, 3.2), 0.5));
    opts.width = 400;
    let (view, width, _) = snapshot_view(&w, &opts);
    let pm = snapshot(&w, &rec, 0, &opts).to_pixmap();
    // Inside the region the rectangle is drawn...
    assert!(close(
        px_color(&pm, view.px(v2(3.0, 3.6))),
        palette::OBSTACLE,
        2
    ));
    // ...but not over the label band above it.
    let c = pixel_rgba(&pm, width - 4, 3).unwrap();
    assert_eq!(c, palette::BACKGROUND);
}

#[test]
fn snapshot_svg_has_one_element_per_thing_per_layer() {
    let (w, rec) = (world(), recording());
    let svg = snapshot(&w, &rec, 10, &SnapshotOptions::default()).to_svg();
    assert!(svg.starts_with("<svg"));
    let agents = group(&svg, "agents").expect("agents layer");
    assert_eq!(agents.matches("<ellipse").count(), 3);
    assert_eq!(
        group(&svg, "headings")
            .unwrap()
            .matches("<polyline")
            .count(),
        3
    );
    let obstacles = group(&svg, "obstacles").unwrap();
    assert_eq!(obstacles.matches("<polygon").count(), 2);
    let boundary = group(&svg, "boundary").unwrap();
    assert!(boundary.contains("class=\"ls-fit\""));
    assert_eq!(boundary.matches("<polygon").count(), 1);
    assert!(
        !boundary.contains("stroke-dasharray"),
        "LS-fit boundary is solid"
    );
    assert_eq!(group(&svg, "nodes").unwrap().matches("<rect").count(), 8);
    let sensors = group(&svg, "sensors").unwrap();
    assert_eq!(sensors.matches("<polyline").count(), 8);
    assert_eq!(
        sensors.matches("#dc1e1e").count(),
        2,
        "one blocked ray + its end dot"
    );
    assert_eq!(group(&svg, "refs").unwrap().matches("<polyline").count(), 6);
    assert!(group(&svg, "trails").unwrap().contains("stroke-opacity"));
    assert!(
        group(&svg, "goals").unwrap().matches("<circle").count() == 1,
        "identical goals drawn once"
    );
    assert!(
        svg.contains("t = 1.0 / 4.9 s"),
        "time and total in the label"
    );
    // The route in effect at t = 1.0 s (the first: one inner vertex dot).
    let route = group(&svg, "route").expect("route layer");
    assert_eq!(route.matches("<polyline").count(), 1);
    assert_eq!(route.matches("<circle").count(), 1);
    assert!(route.contains("stroke-dasharray"), "routes are dashed");
    // After the re-plan the new route is drawn instead.
    let later = snapshot(&w, &rec, N_FRAMES - 1, &SnapshotOptions::default()).to_svg();
    assert_eq!(
        group(&later, "route").unwrap().matches("<circle").count(),
        2
    );

    // Spline boundaries are dotted; layers switch off.
    let mut rec2 = rec.clone();
    rec2.frames[10].groups[0].boundary_kind = BoundaryKind::Spline;
    let mut opts = SnapshotOptions::default();
    opts.style.layers.sensors = false;
    opts.style.layers.trails = false;
    opts.style.layers.route = false;
    let svg2 = snapshot(&w, &rec2, 10, &opts).to_svg();
    assert!(
        group(&svg2, "boundary")
            .unwrap()
            .contains("class=\"spline\"")
    );
    assert!(
        group(&svg2, "boundary")
            .unwrap()
            .contains("stroke-dasharray")
    );
    assert!(!svg2.contains("id=\"sensors\"") && !svg2.contains("id=\"trails\""));
    assert!(!svg2.contains("id=\"route\""));
}

#[test]
fn sheet_has_six_captioned_panels_with_agents_in_place() {
    let (w, rec) = (world(), recording());
    let opts = SheetOptions::default();
    let scene = sheet(&w, &rec, &opts);
    let svg = scene.to_svg();
    assert_eq!(svg.matches("class=\"panel\"").count(), 6);
    for (k, t) in even_times(&rec, 6).iter().enumerate() {
        assert!(svg.contains(&panel_caption(k, *t)), "caption {k}");
    }
    assert!(svg.contains("(a) t = 0.0 s") && svg.contains("(f) t = 4.9 s"));
    assert_eq!(svg.matches("<ellipse").count(), 18);
    let views = sheet_views(&w, &rec, &opts);
    assert_eq!(views.len(), 6);
    assert_eq!(views[0].1, 0);
    assert_eq!(views[5].1, N_FRAMES - 1);
    let pm = scene.to_pixmap();
    assert_eq!(pm.width(), 3 * opts.panel_width);
    for (view, fi, _) in &views {
        let a = &rec.frames[*fi].agents[0];
        let c = px_color(&pm, view.px(v2(a.x - 0.07, a.y)));
        assert!(close(c, palette::AGENT, 10), "panel frame {fi}: {c:?}");
        assert!(close(
            px_color(&pm, view.px(v2(7.0, 1.0))),
            palette::OBSTACLE,
            2
        ));
    }
    // Captions are drawn in the PNG too: dark pixels under the panel.
    let (view, _, _) = &views[0];
    let [x, y, pw, ph] = view.rect();
    let below = (y + ph + 8.0) as u32..pm.height() / 2;
    let dark = below
        .flat_map(|yy| (x as u32..(x + pw) as u32).map(move |xx| (xx, yy)))
        .filter(|&(xx, yy)| pixel_rgba(&pm, xx, yy).unwrap().r < 80)
        .count();
    assert!(dark > 30, "caption pixels: {dark}");
}

/// Decodes a GIF into its frames as a viewer shows them (each frame's
/// rectangle drawn over the last, transparent pixels kept): (canvas size,
/// RGBA canvases, rectangles `[left, top, w, h]`, delays).
#[allow(clippy::type_complexity)]
fn decode_gif(bytes: &[u8]) -> ((u16, u16), Vec<Vec<u8>>, Vec<[u16; 4]>, Vec<u16>) {
    let mut dopts = ::gif::DecodeOptions::new();
    dopts.set_color_output(::gif::ColorOutput::RGBA);
    let mut dec = dopts.read_info(bytes).unwrap();
    let (w, h) = (dec.width(), dec.height());
    let mut canvas = vec![0u8; w as usize * h as usize * 4];
    let (mut shown, mut rects, mut delays) = (Vec::new(), Vec::new(), Vec::new());
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert!(
            f.left + f.width <= w && f.top + f.height <= h,
            "frame inside the canvas"
        );
        for y in 0..f.height as usize {
            for x in 0..f.width as usize {
                let i = (y * f.width as usize + x) * 4;
                if f.buffer[i + 3] == 0 {
                    continue;
                }
                let j = ((y + f.top as usize) * w as usize + x + f.left as usize) * 4;
                canvas[j..j + 4].copy_from_slice(&f.buffer[i..i + 4]);
            }
        }
        shown.push(canvas.clone());
        rects.push([f.left, f.top, f.width, f.height]);
        delays.push(f.delay);
    }
    ((w, h), shown, rects, delays)
}

#[test]
fn gif_has_one_frame_per_tick_at_the_requested_size() {
    let (w, rec) = (world(), recording());
    let opts = GifOptions {
        fps: 10.0,
        width: 320,
        ..GifOptions::default()
    };
    let mut bytes = Vec::new();
    let n = write_gif(&w, &rec, &opts, &mut bytes).unwrap();
    assert_eq!(n, gif_times(&rec, &opts).len());
    assert!((50..=51).contains(&n), "{n} frames for 4.9 s at 10 fps");
    let (gw, gh) = gif_size(&w, &opts);
    assert_eq!(gw, 320);
    let (size, shown, rects, delays) = decode_gif(&bytes);
    assert_eq!(size, (gw, gh));
    assert_eq!(shown.len(), n);
    assert!(delays.iter().all(|&d| d == 10));
    // The first frame is whole; the others hold only what changed.
    assert_eq!(rects[0], [0, 0, gw, gh]);
    let full = gw as u32 * gh as u32;
    assert!(
        rects[1..]
            .iter()
            .all(|r| (r[2] as u32 * r[3] as u32) < full)
    );
    let view = gif_view(&w, &opts);
    let at = |k: usize, p: Vec2| {
        let (x, y) = view.px(p);
        let i = (y as usize * gw as usize + x as usize) * 4;
        [shown[k][i], shown[k][i + 1], shown[k][i + 2]]
    };
    let c = at(0, v2(7.0, 1.0));
    assert!(
        (c[0] as i32 - 150).abs() < 8 && (c[1] as i32 - 150).abs() < 8,
        "obstacle grey in the first frame: {c:?}"
    );
    // Agent 0 where each frame puts it, the obstacle still there.
    for k in [0, 10, 25, n - 1] {
        let fi = frame_at(&rec, gif_times(&rec, &opts)[k]);
        let a = &rec.frames[fi].agents[0];
        let c = at(k, v2(a.x - 0.06, a.y));
        assert!(c[2] > 150 && c[0] < 110, "agent 0 in GIF frame {k}: {c:?}");
        let c = at(k, v2(7.0, 1.0));
        assert!(
            (c[0] as i32 - 150).abs() < 8,
            "obstacle in GIF frame {k}: {c:?}"
        );
    }
}

/// Each GIF frame, as shown after composing the changed rectangles, is the
/// frame drawn whole (up to the quantiser's rounding).
#[test]
fn gif_frames_compose_to_the_whole_frames() {
    let (w, rec) = (world(), recording());
    let opts = GifOptions {
        fps: 10.0,
        width: 240,
        ..GifOptions::default()
    };
    let mut bytes = Vec::new();
    let n = write_gif(&w, &rec, &opts, &mut bytes).unwrap();
    let (_, shown, _, _) = decode_gif(&bytes);
    let times = gif_times(&rec, &opts);
    for k in [1, n / 2, n - 1] {
        // A one-frame animation of frame k is drawn whole.
        let mut one = Vec::new();
        let mut g = GifStream::new(&w, &rec, &opts, &mut one)
            .unwrap()
            .with_end(rec.frames[N_FRAMES - 1].t);
        g.frame(&rec, frame_at(&rec, times[k])).unwrap();
        g.finish().unwrap();
        let (_, whole, _, _) = decode_gif(&one);
        let off = shown[k]
            .chunks_exact(4)
            .zip(whole[0].chunks_exact(4))
            .filter(|(a, b)| (0..3).any(|c| (a[c] as i32 - b[c] as i32).abs() > 24))
            .count();
        assert!(
            off * 1000 < shown[k].len() / 4,
            "frame {k}: {off} pixels differ"
        );
    }
}

#[test]
fn replay_html_is_self_contained_and_embeds_the_run() {
    let (w, rec) = (world(), recording());
    let every_frame = HtmlOptions {
        interval_s: 0.1,
        ..HtmlOptions::default()
    };
    let html = replay_html(&w, &rec, &every_frame);
    assert!(!html.contains("http://") && !html.contains("https://"));
    assert!(
        !html.contains("<script src")
            && !html.contains("<link")
            && !html.contains("@font-face")
            && !html.contains("@import")
    );
    for needle in [
        "id=\"view\"",
        "id=\"play\"",
        "id=\"scrub\"",
        "id=\"speed\"",
        "layer-trails",
        "layer-boundary",
        "layer-sensors",
        "layer-refs",
        "layer-route",
        "window.flockform",
        "drawnAgents",
    ] {
        assert!(html.contains(needle), "{needle}");
    }
    let start = html
        .find("<script id=\"flockform-data\" type=\"application/json\">")
        .unwrap();
    let body = &html[start..];
    let body = &body[body.find('>').unwrap() + 1..body.find("</script>").unwrap()];
    let data: serde_json::Value = serde_json::from_str(body).unwrap();
    let frames = data["frames"].as_array().unwrap();
    assert_eq!(frames.len(), N_FRAMES);
    assert_eq!(data["world"]["polygons"].as_array().unwrap().len(), 2);
    let a = frames[20]["a"].as_array().unwrap();
    assert_eq!(a.len(), 3 * 6);
    let p = agent_pos(20, 1);
    assert!(
        (a[6].as_f64().unwrap() - p.x).abs() < 1e-4 && (a[7].as_f64().unwrap() - p.y).abs() < 1e-4
    );
    assert_eq!(frames[20]["g"][0]["k"], "ls-fit");
    let routes = data["routes"].as_array().unwrap();
    assert_eq!(routes.len(), 2);
    assert_eq!(routes[1]["p"].as_array().unwrap().len(), 8);
    assert_eq!(data["groups"][0]["a"], serde_json::json!([0, 3]));
    assert_eq!(
        data["goals"].as_array().unwrap().len(),
        1,
        "one circle per distinct goal"
    );
    assert_eq!(data["goal_of"], serde_json::json!([0, 0, 0]));

    // At its own rate (0.5 s by default) the page holds fewer frames, each
    // a recorded one, first and last included.
    let data = replay_data(&w, &rec, &HtmlOptions::default());
    let frames = data["frames"].as_array().unwrap();
    let steps: Vec<u64> = frames.iter().map(|f| f["s"].as_u64().unwrap()).collect();
    assert_eq!(
        frames.len(),
        11,
        "0, 0.5, …, 4.5 s and the last, 4.9 s: {steps:?}"
    );
    assert_eq!(steps[0], 0);
    assert_eq!(*steps.last().unwrap(), rec.frames.last().unwrap().step);
    // A large run is thinned to the agent-sample budget.
    let budget = HtmlOptions {
        max_agent_samples: 15,
        ..HtmlOptions::default()
    };
    assert_eq!(replay_times((0.0, 4.9), 3, &budget).len(), 5);
    assert_eq!(
        replay_times((0.0, 1e6), 10_000, &HtmlOptions::default()).len(),
        30
    );
}

#[test]
fn plots_and_bar_chart_have_axes_ticks_and_data() {
    let rec = recording();
    let m = run_metrics(&rec);
    assert_eq!(m.inside[0], 3.0);
    assert_eq!(m.inside[N_FRAMES - 1], 2.0);
    assert!((m.order[5] - 1.0).abs() < 1e-12);
    assert!((m.mean_speed[5] - 1.5).abs() < 1e-12);
    let plots = run_plots(&rec);
    let names: Vec<&str> = plots.iter().map(|p| p.0).collect();
    assert_eq!(
        names,
        ["plot_inside", "plot_order", "plot_speed", "plot_area"]
    );
    for (name, scene) in &plots {
        let svg = scene.to_svg();
        assert!(
            svg.contains("id=\"axes\"") && svg.contains("id=\"series\""),
            "{name}"
        );
        assert!(svg.contains("time (s)"), "{name}");
        assert!(
            group(&svg, "axes").unwrap().matches("<text").count() >= 6,
            "{name}: tick labels"
        );
        let pm = scene.to_pixmap();
        let coloured = pm
            .pixels()
            .iter()
            .filter(|p| {
                let c = p.demultiply();
                c.blue() > 150 && c.red() < 100
            })
            .count();
        assert!(coloured > 100, "{name}: series pixels {coloured}");
    }
    let order = plots[1].1.to_svg();
    assert!(
        order.contains(">0.5<") || order.contains(">0.4<"),
        "order ticks"
    );

    let bars = bar_chart(
        "Arrival time",
        &["FRF", "MDRRF-CC", "MDRRF-LS"],
        &[30.0, 22.5, 18.0],
        Some(&[2.0, 1.5, 1.0]),
    );
    let svg = bars.to_svg();
    assert_eq!(group(&svg, "bars").unwrap().matches("<rect").count(), 3);
    assert_eq!(
        group(&svg, "errors").unwrap().matches("<polyline").count(),
        9
    );
    assert!(svg.contains("MDRRF-LS") && svg.contains("Arrival time"));
    // Taller value → taller bar.
    let heights: Vec<f32> = group(&svg, "bars")
        .unwrap()
        .split("height=\"")
        .skip(1)
        .map(|s| s[..s.find('"').unwrap()].parse().unwrap())
        .collect();
    assert!(
        heights[0] > heights[1] && heights[1] > heights[2],
        "{heights:?}"
    );
}

#[test]
fn render_run_writes_every_file() {
    let (w, rec) = (world(), recording());
    let dir = tempfile::tempdir().unwrap();
    let mut opts = RenderOptions::default();
    opts.gif.width = 240;
    opts.snapshot.width = 600;
    opts.sheet.panel_width = 200;
    let files = render_run(&w, &rec, dir.path(), &opts).unwrap();
    assert_eq!(files.all().len(), 4 + 1 + 1 + 8);
    for p in files.all() {
        let meta = std::fs::metadata(p).unwrap();
        assert!(meta.len() > 200, "{}", p.display());
    }
    let png = tiny_skia::Pixmap::load_png(files.sheet_png.as_ref().unwrap()).unwrap();
    assert_eq!(png.width(), 600);
    // Errors name the path.
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, b"x").unwrap();
    let err = render_run(&w, &rec, &blocker.join("sub"), &opts).unwrap_err();
    assert!(err.to_string().contains("file"), "{err}");
}

fn chromium() -> Option<String> {
    if let Ok(p) = std::env::var("FLOCKFORM_CHROMIUM") {
        return Some(if p.is_empty() || p == "1" {
            "chromium".into()
        } else {
            p
        });
    }
    Path::new("/usr/bin/chromium")
        .exists()
        .then(|| "/usr/bin/chromium".into())
}

/// Opens the replay page in headless Chromium at t = 2.55 s and compares
/// what was drawn with the recording.
#[test]
fn replay_page_draws_the_recorded_agents_in_chromium() {
    let Some(bin) = chromium() else {
        // CI installs Chromium and sets this, so the test cannot pass unrun there.
        assert!(
            std::env::var_os("FLOCKFORM_REQUIRE_CHROMIUM").is_none(),
            "FLOCKFORM_REQUIRE_CHROMIUM is set but no Chromium was found"
        );
        println!(
            "note: skipping the Chromium replay test (set FLOCKFORM_CHROMIUM or install /usr/bin/chromium)"
        );
        return;
    };
    let (w, rec) = (world(), recording());
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("replay.html");
    let every_frame = HtmlOptions {
        interval_s: 0.1,
        ..HtmlOptions::default()
    };
    std::fs::write(&page, replay_html(&w, &rec, &every_frame)).unwrap();
    let profile = dir.path().join("profile");
    let url = format!("file://{}?t=2.55&test=1", page.display());
    let out = std::process::Command::new(&bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--no-first-run",
            "--window-size=1200,800",
            "--virtual-time-budget=3000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(&url)
        .output()
        .expect("run chromium");
    let dom = String::from_utf8_lossy(&out.stdout);
    let start = dom.find("<pre id=\"test-output\">").unwrap_or_else(|| {
        panic!(
            "no test output; stderr: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    let body = &dom[start + "<pre id=\"test-output\">".len()..];
    let body = &body[..body.find("</pre>").unwrap()];
    let body = body
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&amp;", "&");
    let v: serde_json::Value =
        serde_json::from_str(&body).unwrap_or_else(|e| panic!("{e}: {body}"));
    assert_eq!(
        v["errors"].as_array().unwrap().len(),
        0,
        "JS errors: {}",
        v["errors"]
    );
    assert_eq!(v["ready"], true);
    let fi = frame_at(&rec, 2.55);
    assert_eq!(fi, 25);
    assert_eq!(v["frame"].as_u64().unwrap() as usize, fi);
    let drawn = v["agents"].as_array().unwrap();
    assert_eq!(drawn.len(), 3);
    // Between frames 25 (2.5 s) and 26 (2.6 s) the page draws the state
    // halfway between them.
    let mid = rec.frames[fi].interpolate(&rec.frames[fi + 1], 2.55);
    for d in drawn {
        let id = d["id"].as_u64().unwrap() as usize;
        let a = &mid.agents[id];
        let (x, y) = (d["x"].as_f64().unwrap(), d["y"].as_f64().unwrap());
        assert!(
            (x - a.x).abs() < 1e-3 && (y - a.y).abs() < 1e-3,
            "agent {id}: drawn ({x}, {y}) vs ({}, {})",
            a.x,
            a.y
        );
    }
}

/// The replay page's controls, driven in headless Chromium by real
/// events: the wheel zooms, a drag pans, a double-click fits the world, a
/// click on a robot follows its group (the view stays on the group's
/// centre as time goes on), the list follows another, Esc stops and `+`
/// zooms; the scale bar follows the zoom; the time reads `t / total`; the
/// tooltip stays inside the canvas; the legend names the groups; no
/// console errors.
#[test]
fn replay_page_zooms_pans_and_follows_groups_in_chromium() {
    let Some(bin) = chromium() else {
        assert!(
            std::env::var_os("FLOCKFORM_REQUIRE_CHROMIUM").is_none(),
            "FLOCKFORM_REQUIRE_CHROMIUM is set but no Chromium was found"
        );
        println!("note: skipping the Chromium replay controls test");
        return;
    };
    let (w, mut rec) = (world(), recording());
    // Two groups: agents 0–1 ("east", centred on agent 1) and 2 ("north").
    rec.groups = vec![
        GroupInfo {
            name: String::new(),
            agents: 0..2,
            body: (0.12, 0.08),
            sensing: (0.3, 0.2),
        },
        GroupInfo {
            name: String::new(),
            agents: 2..3,
            body: (0.12, 0.08),
            sensing: (0.3, 0.2),
        },
    ];
    for f in &mut rec.frames {
        let mut g = f.groups[0].clone();
        g.center = v2(f.agents[2].x, f.agents[2].y);
        f.groups.push(g);
    }
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("replay.html");
    let opts = HtmlOptions {
        interval_s: 0.1,
        names: vec!["east".into(), "north".into()],
        ..HtmlOptions::default()
    };
    std::fs::write(&page, replay_html(&w, &rec, &opts)).unwrap();
    let url = format!("file://{}?t=1.5&test=1&selftest=0", page.display());
    let out = std::process::Command::new(&bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--no-first-run",
            "--window-size=1200,800",
            "--virtual-time-budget=3000",
        ])
        .arg(format!(
            "--user-data-dir={}",
            dir.path().join("profile").display()
        ))
        .arg("--dump-dom")
        .arg(&url)
        .output()
        .expect("run chromium");
    let dom = String::from_utf8_lossy(&out.stdout);
    let tag = "<pre id=\"test-output\">";
    let body = &dom[dom.find(tag).expect("test output") + tag.len()..];
    let body = body[..body.find("</pre>").unwrap()]
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&amp;", "&");
    let v: serde_json::Value =
        serde_json::from_str(&body).unwrap_or_else(|e| panic!("{e}: {body}"));
    assert_eq!(v["errors"].as_array().unwrap().len(), 0, "{}", v["errors"]);
    let log = &v["extra"]["selftest"];
    let f = |k: &str, f: &str| {
        log[k][f]
            .as_f64()
            .unwrap_or_else(|| panic!("{k}.{f}: {log}"))
    };
    // Fitted at first: zoom 1 on the world's centre, nothing followed.
    assert_eq!(f("start", "zoom"), 1.0);
    assert!((f("start", "cx") - 5.0).abs() < 1e-9 && (f("start", "cy") - 2.5).abs() < 1e-9);
    assert_eq!(f("start", "follow"), -1.0);
    // The wheel zooms in about the pointer (left of centre: the centre moves left).
    assert!(f("wheel", "zoom") > 3.0, "{log}");
    assert!(f("wheel", "cx") < 5.0, "{log}");
    assert_ne!(
        log["scale_start"], log["scale_zoomed"],
        "scale bar follows the zoom"
    );
    // A drag right and down moves the view's centre left and up in the world.
    assert!(
        f("drag", "cx") < f("wheel", "cx") && f("drag", "cy") > f("wheel", "cy"),
        "{log}"
    );
    assert_eq!(f("drag", "zoom"), f("wheel", "zoom"));
    // Double-click fits.
    assert_eq!(f("fit", "zoom"), 1.0);
    assert!((f("fit", "cx") - 5.0).abs() < 1e-9);
    // A click on agent 0 follows its group, centred on the group.
    assert_eq!(f("click", "follow"), 0.0);
    assert_eq!(log["click_group"], 0);
    let centre = |k: &str| {
        let c = log[k].as_array().unwrap();
        (c[0].as_f64().unwrap(), c[1].as_f64().unwrap())
    };
    let (gx, gy) = centre("click_centre");
    assert!((f("click", "cx") - gx).abs() < 1e-6 && (f("click", "cy") - gy).abs() < 1e-6);
    // Later the view has moved with the group.
    let (lx, ly) = centre("follow_later_centre");
    assert!(lx > gx + 0.5, "the group moved: {gx} → {lx}");
    assert!(
        (f("follow_later", "cx") - lx).abs() < 1e-6 && (f("follow_later", "cy") - ly).abs() < 1e-6
    );
    // The list follows the last group; Esc stops, `+` zooms by 1.25.
    assert_eq!(f("list", "follow"), 1.0);
    assert_eq!(f("keys", "follow"), -1.0);
    assert!((f("keys", "zoom") - 1.25).abs() < 1e-9, "{log}");
    // The tooltip at the canvas's far corner is kept inside it.
    let tip = &log["tip_corner"];
    let g = |k: &str| tip[k].as_f64().unwrap();
    assert!(g("w") > 40.0 && g("h") > 40.0, "{tip}");
    assert!(g("x") >= 0.0 && g("x") + g("w") <= g("canvas_w"), "{tip}");
    assert!(g("y") >= 0.0 && g("y") + g("h") <= g("canvas_h"), "{tip}");
    // Time as t / total; the groups named in the legend and the list.
    let label = v["time_label"].as_str().unwrap();
    assert!(label.ends_with("/ 4.9 s"), "{label}");
    let legend = &dom[dom.find("id=\"legend\"").unwrap()..];
    let legend = &legend[..legend.find("</div>").unwrap()];
    assert!(
        legend.contains("east") && legend.contains("north"),
        "{legend}"
    );
    assert!(
        legend.contains("double-click"),
        "shortcuts listed: {legend}"
    );
    assert!(
        dom.contains("<option value=\"1\">north</option>"),
        "follow list"
    );
}

/// Every text item of `items`, recursively.
fn texts(items: &[Item], out: &mut Vec<String>) {
    for it in items {
        match it {
            Item::Text { text, .. } => out.push(text.clone()),
            Item::Group { items, .. } => texts(items, out),
            _ => {}
        }
    }
}

/// The raster font has a glyph for every character the pictures write:
/// captions, titles with em dashes, legends, plot and bar-chart labels of
/// every compared metric (en dashes, m/s²), "n/a" (no box drawn for a
/// missing glyph).
#[test]
fn every_character_the_pictures_write_has_a_glyph() {
    use flockform::experiment::{GROUP_TABLE_METRICS, TABLE_METRICS};
    let (w, mut rec) = (world(), recording());
    rec.groups.push(GroupInfo {
        name: String::new(),
        agents: 3..3,
        body: (0.12, 0.08),
        sensing: (0.3, 0.2),
    });
    let mut all = Vec::new();
    let mut sheet_opts = SheetOptions {
        title: Some("tunnel \u{2014} mdrrf-ls \u{2014} seed 1 \u{2014} 15 agents".into()),
        ..SheetOptions::default()
    };
    sheet_opts.style.names = vec!["east".into(), "north".into()];
    texts(&sheet(&w, &rec, &sheet_opts).items, &mut all);
    texts(
        &snapshot(&w, &rec, 10, &SnapshotOptions::default()).items,
        &mut all,
    );
    for (_, p) in run_plots(&rec) {
        texts(&p.items, &mut all);
    }
    for (_, label) in TABLE_METRICS.iter().chain(GROUP_TABLE_METRICS) {
        let chart = BarChart {
            title: format!("{label} \u{2014} tunnel"),
            y_label: label.to_string(),
            x_label: "method".into(),
            note: "bars: mean over seeds; error bars: 95 % bootstrap CI; n = 20 runs per method"
                .into(),
            categories: vec!["mdrrf-ls".into(), "olfati-saber".into()],
            bars: vec![
                Bar {
                    value: Some(1.0),
                    lo: Some(0.5),
                    hi: Some(1.5),
                    n: 20,
                },
                Bar::default(),
            ],
        };
        texts(&bar_chart_of(&chart).items, &mut all);
    }
    all.push("t = 0.0 / 119.8 s".into());
    assert!(
        all.iter().any(|t| t.contains('\u{2014}')),
        "an em dash is checked"
    );
    assert!(all.iter().any(|t| t == "n/a"), "n/a is drawn");
    for t in &all {
        for c in t.chars() {
            assert!(has_glyph(c), "{c:?} in {t:?} has no glyph");
        }
    }
}

/// A bar chart for a paper: labelled axes, a note on what the error bars
/// are, a 95 % interval drawn from lo to hi, and an undefined value drawn
/// as "n/a" (no zero-height bar).
#[test]
fn bar_chart_labels_axes_describes_error_bars_and_marks_undefined_values() {
    let chart = BarChart {
        title: "time to goal \u{2014} tunnel".into(),
        y_label: "time to goal, all agents (s)".into(),
        x_label: "method".into(),
        note: "bars: mean over seeds; error bars: 95 % bootstrap CI; n = 20 runs per method".into(),
        categories: vec!["frf".into(), "mdrrf-ls".into(), "orca".into()],
        bars: vec![
            Bar {
                value: Some(100.0),
                lo: Some(90.0),
                hi: Some(120.0),
                n: 20,
            },
            Bar {
                value: Some(60.0),
                lo: Some(58.0),
                hi: Some(61.0),
                n: 20,
            },
            Bar {
                value: None,
                lo: None,
                hi: None,
                n: 0,
            },
        ],
    };
    let svg = bar_chart_of(&chart).to_svg();
    assert!(svg.contains("time to goal, all agents (s)") && svg.contains(">method<"));
    assert!(svg.contains("95 % bootstrap CI"));
    assert_eq!(group(&svg, "bars").unwrap().matches("<rect").count(), 2);
    assert_eq!(group(&svg, "missing").unwrap().matches(">n/a<").count(), 1);
    // The n differ (20, 20, 0): each is written under its bar.
    assert!(svg.contains("orca (n = 0)"), "{svg}");
    // The interval: asymmetric around the mean, 30 s long against 3 s.
    let lens: Vec<f32> = group(&svg, "errors")
        .unwrap()
        .split("points=\"")
        .skip(1)
        .filter_map(|s| {
            let p: Vec<f32> = s[..s.find('"').unwrap()]
                .split([' ', ','])
                .filter_map(|v| v.parse().ok())
                .collect();
            (p.len() == 4 && (p[0] - p[2]).abs() < 1e-3).then(|| (p[1] - p[3]).abs())
        })
        .collect();
    assert_eq!(lens.len(), 2, "one vertical error bar per defined mean");
    assert!(lens[0] > 8.0 * lens[1], "{lens:?}");
}

/// Scale bars and legends sit in a band under the scene, never over it;
/// the legend names each group in its colour; each formation has a
/// heading arrow on its centre.
#[test]
fn snapshot_keeps_the_scale_bar_and_legend_under_the_scene() {
    let (w, mut rec) = (world(), recording());
    rec.groups = vec![
        GroupInfo {
            name: String::new(),
            agents: 0..2,
            body: (0.12, 0.08),
            sensing: (0.3, 0.2),
        },
        GroupInfo {
            name: String::new(),
            agents: 2..3,
            body: (0.12, 0.08),
            sensing: (0.3, 0.2),
        },
    ];
    for f in &mut rec.frames {
        let g = f.groups[0].clone();
        f.groups.push(g);
    }
    let mut opts = SnapshotOptions::default();
    opts.style.names = vec!["east".into(), "north".into()];
    let (view, _, h) = snapshot_view(&w, &opts);
    let scene = snapshot(&w, &rec, N_FRAMES - 1, &opts);
    let svg = scene.to_svg();
    let footer = group(&svg, "footer").expect("footer");
    assert!(
        footer.contains(">east<") && footer.contains(">north<"),
        "{footer}"
    );
    assert!(footer.contains(&format!("{} m", scale_length(&view))));
    // The scene ends above the footer band.
    let [_, y, _, vh] = view.rect();
    let band = footer_height((opts.width as f32 / 900.0).clamp(0.45, 2.5));
    assert!(
        y + vh <= h as f32 - band + 1.0,
        "scene {y}+{vh}, footer at {}",
        h as f32 - band
    );
    // The second group's body in its colour, the first's in the first.
    let pm = scene.to_pixmap();
    let last = &rec.frames[N_FRAMES - 1];
    let c0 = px_color(&pm, view.px(v2(last.agents[0].x - 0.06, last.agents[0].y)));
    let c2 = px_color(&pm, view.px(v2(last.agents[2].x - 0.06, last.agents[2].y)));
    assert!(close(c0, palette::GROUPS[0], 6), "{c0:?}");
    assert!(close(c2, palette::GROUPS[1], 6), "{c2:?}");
    assert_eq!(
        group(&svg, "arrows").unwrap().matches("<polygon").count(),
        2
    );
}

/// The GIF's first frame is at t = 0 (the recording's start) and its last
/// at the end; the bands above and below the scene hold the title and
/// the scale bar, the scene between them.
#[test]
fn gif_starts_at_zero_with_title_and_scale_bar_in_margins() {
    let (w, rec) = (world(), recording());
    let opts = GifOptions {
        title: Some("demo \u{2014} mdrrf-ls \u{2014} seed 1".into()),
        ..GifOptions::default()
    };
    let times = gif_times(&rec, &opts);
    assert_eq!(times[0], 0.0);
    assert_eq!(*times.last().unwrap(), rec.frames[N_FRAMES - 1].t);
    let (gw, gh) = gif_size(&w, &opts);
    let view = gif_view(&w, &opts);
    let [_, y, _, vh] = view.rect();
    assert!(y >= 16.0, "a title band above the scene: {y}");
    assert!(
        y + vh <= gh as f32 - 16.0,
        "a footer band under it: {} of {gh}",
        y + vh
    );
    let mut bytes = Vec::new();
    write_gif(&w, &rec, &opts, &mut bytes).unwrap();
    let (_, shown, _, _) = decode_gif(&bytes);
    let dark = |row: u32| {
        (0..gw as u32)
            .filter(|&x| {
                let i = (row as usize * gw as usize + x as usize) * 4;
                shown[0][i] < 90 && shown[0][i + 1] < 90
            })
            .count()
    };
    // Ink (title, time, scale bar) in the bands.
    let top_ink: usize = (0..y as u32).map(dark).sum();
    let foot_ink: usize = ((y + vh) as u32 + 2..gh as u32).map(dark).sum();
    assert!(
        top_ink > 30 && foot_ink > 20,
        "top {top_ink}, footer {foot_ink}"
    );
}

/// The area plot names its groups in a legend right of the data; past
/// eight groups it draws their median over their range instead of a line
/// each, and the legend says so.
#[test]
fn plots_name_groups_and_band_many_of_them() {
    let t: Vec<Real> = (0..50).map(|k| k as Real).collect();
    let mut m = RunMetrics {
        t: t.clone(),
        inside: vec![3.0; 50],
        order: vec![1.0; 50],
        mean_speed: vec![0.1; 50],
        area: vec![vec![1.0; 50], vec![1.2; 50]],
    };
    let names = vec!["east".to_string(), "north".to_string()];
    let plots = flockform::render::plots::plots_of(&m, 3, &names);
    let area = plots
        .iter()
        .find(|p| p.0 == "plot_area")
        .unwrap()
        .1
        .to_svg();
    let legend = group(&area, "legend").expect("legend");
    assert!(
        legend.contains(">east<") && legend.contains(">north<"),
        "{legend}"
    );
    // Right of the data: every legend item starts past the x axis' end.
    let axes = group(&area, "axes").unwrap();
    let pts = &axes[axes.find("points=\"").unwrap() + 8..];
    let right: f32 = pts[..pts.find('"').unwrap()]
        .split(' ')
        .filter_map(|p| p.split(',').next()?.parse().ok())
        .fold(0.0, f32::max);
    let first_x: f32 = {
        let at = legend.find("points=\"").unwrap() + 8;
        legend[at..].split(',').next().unwrap().parse().unwrap()
    };
    assert!(first_x > right, "legend at {first_x}, data ends at {right}");
    // Twenty groups: a band, not twenty lines.
    m.area = (0..20)
        .map(|g| {
            t.iter()
                .map(|&x| 1.0 + 0.01 * g as Real + 0.001 * x)
                .collect()
        })
        .collect();
    let plots = flockform::render::plots::plots_of(&m, 60, &[]);
    let area = plots
        .iter()
        .find(|p| p.0 == "plot_area")
        .unwrap()
        .1
        .to_svg();
    assert!(area.contains("class=\"range\""), "range band");
    assert_eq!(
        area.matches("class=\"series\"").count(),
        0,
        "no line per group"
    );
    assert!(area.contains("median of 20 groups"));
    let band = flockform::render::plots::summary_band(&[
        Series {
            name: "a".into(),
            points: vec![(0.0, 1.0), (1.0, 4.0)],
            ..Series::default()
        },
        Series {
            name: "b".into(),
            points: vec![(0.0, 3.0), (1.0, 2.0)],
            ..Series::default()
        },
        Series {
            name: "c".into(),
            points: vec![(0.0, 2.0)],
            ..Series::default()
        },
    ]);
    assert_eq!(band, vec![(0.0, 2.0, 1.0, 3.0), (1.0, 3.0, 2.0, 4.0)]);
}

/// Drawn without names in the options (a library user drawing a
/// recording alone), the pictures name the groups as the recording's
/// header does; a group named nowhere is `group K`.
#[test]
fn pictures_name_groups_from_the_recording_when_the_options_do_not() {
    use flockform::output::recording::MemorySource;
    let (w, mut rec) = (world(), recording());
    rec.groups = vec![
        GroupInfo {
            name: "east".into(),
            agents: 0..2,
            body: (0.12, 0.08),
            sensing: (0.3, 0.2),
        },
        GroupInfo {
            name: String::new(),
            agents: 2..3,
            body: (0.12, 0.08),
            sensing: (0.3, 0.2),
        },
    ];
    for f in &mut rec.frames {
        let g = f.groups[0].clone();
        f.groups.push(g);
    }
    let dir = tempfile::tempdir().unwrap();
    let opts = RenderOptions {
        pictures: Pictures {
            replay: true,
            snapshot: true,
            ..Pictures::NONE
        },
        ..RenderOptions::default()
    };
    let files = render_source(&w, &mut MemorySource::new(&rec), dir.path(), &opts).unwrap();
    let html = std::fs::read_to_string(files.html.unwrap()).unwrap();
    assert!(html.contains("{\"name\":\"east\""), "the header's name");
    assert!(html.contains("{\"name\":\"group 1\""), "the fallback");
    let svg = std::fs::read_to_string(files.snapshot_svg.unwrap()).unwrap();
    assert!(
        svg.contains(">east<") && svg.contains(">group 1<"),
        "legend"
    );
}
