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
        let c = px_color(&pm, view.px(v2(a.x - 0.06, a.y)));
        let want = if a.outside {
            palette::AGENT_OUTSIDE
        } else {
            palette::AGENT
        };
        assert!(close(c, want, 6), "agent {id}: {c:?} vs {want:?}");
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
    assert!(svg.contains("t = 1.0 s"));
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
    let view = View::fit(
        w.bounds(),
        [0.0, 0.0, gw as f32, gh as f32],
        opts.style.margin,
    );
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
        let mut g = GifStream::new(&w, &rec, &opts, &mut one).unwrap();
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
