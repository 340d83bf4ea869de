//! Streamed outputs: the recording file read back, its errors, the
//! trajectory rows, and pictures drawn in one bounded pass.

use flockform::guidance::RouteSample;
use flockform::math::{Real, Vec2, v2};
use flockform::output::recording::{
    FrameSource, MemorySource, OUTLINE_TOLERANCE_M, RecordingError, RecordingFile, RecordingWriter,
};
use flockform::output::trajectory::{HEADER, TrajectoryWriter};
use flockform::render::demo::{tunnel_run, tunnel_world};
use flockform::render::{HtmlOptions, Pictures, RenderOptions, render_run, render_source};
use flockform::sim::record::{AgentSample, BoundaryKind, Frame, GroupSample, Recording};
use std::path::Path;

fn demo() -> Recording {
    let w = tunnel_world();
    let mut rec = tunnel_run(&w, 15, 600, 10, BoundaryKind::LsFit);
    // Outlines with points on their chords, as a method's dense sampling
    // has: the writer thins them.
    for f in &mut rec.frames {
        let b = &f.groups[0].boundary;
        let dense = (0..b.len())
            .flat_map(|i| {
                let (p, q) = (b[i], b[(i + 1) % b.len()]);
                (0..4).map(move |k| p + (q - p) * (k as Real / 4.0))
            })
            .collect();
        f.groups[0].boundary = dense;
    }
    rec.routes = vec![
        RouteSample {
            t: 0.0,
            group: 0,
            points: vec![v2(2.0, 3.0), v2(12.0, 3.5), v2(22.5, 3.0)],
        },
        RouteSample {
            t: 12.345678,
            group: 0,
            points: vec![v2(10.0, 3.2), v2(22.5, 3.0)],
        },
    ];
    rec
}

fn write(rec: &Recording, path: &Path) {
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = RecordingWriter::new(f, &rec.header()).unwrap();
    for f in &rec.frames {
        w.frame(f).unwrap();
    }
    assert_eq!(w.frames(), rec.frames.len() as u64);
    w.finish().unwrap();
}

fn close(a: Real, b: Real, tol: Real) -> bool {
    (a - b).abs() <= tol + 1e-12 || (a.is_nan() && b.is_nan())
}

/// Distance from `p` to the closed polyline `poly`.
fn to_outline(p: Vec2, poly: &[Vec2]) -> Real {
    (0..poly.len())
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            let d = b - a;
            let s = ((p - a).dot(d) / d.length_squared().max(1e-18)).clamp(0.0, 1.0);
            (p - (a + d * s)).length()
        })
        .fold(Real::INFINITY, Real::min)
}

/// Every value comes back within its precision (0.1 mm, 1 mrad, 0.1 mm/s,
/// 1 mrad/s), flags exactly, and every boundary within the outline
/// tolerance of the method's own polyline.
#[test]
fn recording_read_back_equals_the_frames_within_rounding() {
    let rec = demo();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("recording.jsonl");
    write(&rec, &path);
    let file = RecordingFile::open(&path).unwrap();
    assert_eq!(file.frame_count(), rec.frames.len());
    let (a, b) = file.span().unwrap();
    assert_eq!((a, b), (rec.frames[0].t, rec.frames.last().unwrap().t));
    let back = RecordingFile::load(&path).unwrap();
    assert_eq!(back.dt, rec.dt);
    assert_eq!(back.every, rec.every);
    assert_eq!(back.groups, rec.groups);
    assert_eq!(back.goals.len(), 15);
    assert_eq!(back.routes.len(), 2);
    assert!(close(back.routes[1].t, 12.345678, 1e-6));
    assert_eq!(back.routes[1].points.len(), 2);
    assert_eq!(back.frames.len(), rec.frames.len());
    let mut thinned = 0;
    for (f, g) in rec.frames.iter().zip(&back.frames) {
        assert!(close(f.t, g.t, 0.5e-6) && f.step == g.step);
        for (a, b) in f.agents.iter().zip(&g.agents) {
            assert!(
                close(a.x, b.x, 0.5e-4) && close(a.y, b.y, 0.5e-4),
                "{a:?} {b:?}"
            );
            assert!(close(a.theta, b.theta, 0.5e-3), "{a:?} {b:?}");
            assert!(close(a.v, b.v, 0.5e-4) && close(a.omega, b.omega, 0.5e-3));
            assert_eq!((a.arrived, a.outside), (b.arrived, b.outside));
        }
        for (p, q) in f.groups.iter().zip(&g.groups) {
            assert!(close(p.center.x, q.center.x, 0.5e-4) && close(p.heading, q.heading, 0.5e-3));
            assert_eq!(p.boundary_kind, q.boundary_kind);
            assert_eq!(p.sensor_blocked, q.sensor_blocked);
            assert!(close(p.area_ratio, q.area_ratio, 0.5e-4));
            for (x, y) in p
                .nodes
                .iter()
                .zip(&q.nodes)
                .chain(p.refs.iter().zip(&q.refs))
            {
                assert!((*x - *y).length() < 1e-4);
            }
            assert!(q.boundary.len() <= p.boundary.len());
            thinned += p.boundary.len() - q.boundary.len();
            for &x in &p.boundary {
                let d = to_outline(x, &q.boundary);
                assert!(d <= OUTLINE_TOLERANCE_M + 1e-4, "boundary point {d} m off");
            }
        }
    }
    assert!(thinned > 0, "outlines are thinned");
}

/// A recording that cannot be read says where and why.
#[test]
fn broken_recordings_are_refused_with_line_and_reason() {
    let rec = demo();
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.jsonl");
    write(&rec, &good);
    let text = std::fs::read_to_string(&good).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let case = |name: &str, body: String| {
        let p = dir.path().join(name);
        std::fs::write(&p, body).unwrap();
        match RecordingFile::open(&p) {
            Ok(_) => panic!("{name} was accepted"),
            Err(e) => (e.to_string(), e),
        }
    };
    // Cut short: no closing line.
    let (msg, e) = case("cut.jsonl", lines[..lines.len() - 1].join("\n"));
    assert!(matches!(e, RecordingError::Format { .. }), "{msg}");
    assert!(
        msg.contains("closing line") && msg.contains("cut.jsonl:"),
        "{msg}"
    );
    // Not JSON on line 3.
    let mut bad = lines.clone();
    bad[2] = "{ not json";
    let (msg, e) = case("bad.jsonl", bad.join("\n"));
    assert!(matches!(e, RecordingError::Parse { line: 3, .. }), "{msg}");
    assert!(msg.contains("bad.jsonl:3:"), "{msg}");
    // Another format version.
    let newer = text.replacen("\"version\":2", "\"version\":3", 1);
    let (msg, _) = case("v3.jsonl", newer);
    assert!(msg.contains("version 3"), "{msg}");
    // The older single-object recording.json is not this format.
    let old = serde_json::to_string(&rec).unwrap();
    let (msg, _) = case("old.jsonl", old);
    assert!(msg.contains("not a flockform recording"), "{msg}");
    // A frame with the wrong number of agents.
    let mut short = rec.clone();
    short.frames[3].agents.pop();
    let p = dir.path().join("short.jsonl");
    write(&short, &p);
    let msg = RecordingFile::open(&p).err().unwrap().to_string();
    assert!(
        msg.contains("agent numbers") && msg.contains("short.jsonl:"),
        "{msg}"
    );
    assert!(RecordingFile::open(&dir.path().join("missing.jsonl")).is_err());
}

/// Interpolation mixes positions and headings the short way round and
/// keeps flags from the nearer frame.
#[test]
fn frames_interpolate_between_samples() {
    let agent = |x: Real, theta: Real, arrived| AgentSample {
        x,
        y: 2.0 * x,
        theta,
        v: x,
        omega: 0.0,
        arrived,
        outside: false,
    };
    let group = |c: Vec2, n: usize| GroupSample {
        center: c,
        boundary: (0..n).map(|i| c + v2(i as Real, 0.0)).collect(),
        ..GroupSample::default()
    };
    let a = Frame {
        t: 1.0,
        step: 10,
        agents: vec![agent(0.0, 3.0, false)],
        groups: vec![group(v2(0.0, 0.0), 4)],
    };
    let b = Frame {
        t: 2.0,
        step: 20,
        agents: vec![agent(1.0, -3.0, true)],
        groups: vec![group(v2(1.0, 0.0), 5)],
    };
    let m = a.interpolate(&b, 1.25);
    assert_eq!(m.t, 1.25);
    assert!(close(m.agents[0].x, 0.25, 1e-12) && close(m.agents[0].y, 0.5, 1e-12));
    // 3 → −3 rad goes through π (0.28 rad), not through 0 (6 rad).
    let turn = flockform::math::wrap_angle(-3.0 - 3.0);
    assert!(close(
        m.agents[0].theta,
        flockform::math::wrap_angle(3.0 + 0.25 * turn),
        1e-12
    ));
    assert!(!m.agents[0].arrived && m.step == 10);
    // Outlines of different lengths: the nearer one, moved with the centre.
    assert_eq!(m.groups[0].boundary.len(), 4);
    assert!((m.groups[0].boundary[1] - v2(1.25, 0.0)).length() < 1e-12);
    let late = a.interpolate(&b, 1.9);
    assert!(late.agents[0].arrived && late.groups[0].boundary.len() == 5);
    assert_eq!(a.interpolate(&b, 7.0).t, 2.0, "clamped to the later frame");
}

/// Rows of a real (short) run: the header with the group column, one row
/// per agent per step, numbers at their precision.
#[test]
fn trajectory_rows_have_groups_and_fixed_precision() {
    let (sc, _) = flockform::scenario::load("open-field").unwrap();
    let sc = sc.with(&flockform::scenario::Overrides {
        agents: Some(4),
        ..Default::default()
    });
    let mut sim = sc.build().expect("valid");
    let mut w = TrajectoryWriter::new(Vec::new(), &sim).unwrap();
    w.write_step(&sim).unwrap();
    for _ in 0..30 {
        sim.step();
        w.write_step(&sim).unwrap();
    }
    let text = String::from_utf8(w.finish().unwrap()).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(HEADER));
    assert_eq!(HEADER, "t,agent,group,x,y,heading,v,omega");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4 * 31);
    let decimals = |s: &str| s.split_once('.').map_or(0, |(_, d)| d.len());
    for r in &rows {
        assert_eq!(r.len(), 8);
        assert_eq!(r[2], "0", "one group");
        assert!(decimals(r[3]) <= 4 && decimals(r[4]) <= 4, "{r:?}");
        assert!(decimals(r[5]) <= 3 && decimals(r[6]) <= 4 && decimals(r[7]) <= 3);
    }
    let last = rows.last().unwrap();
    let p = sim.poses()[3];
    assert_eq!(last[1], "3");
    assert!(close(last[3].parse().unwrap(), p.p.x, 0.5e-4));
    assert!(close(last[5].parse().unwrap(), p.theta, 0.5e-3));
    assert!(close(last[0].parse().unwrap(), sim.time(), 1e-9));
}

/// Frames made on the fly, as many as asked: a long run without a file.
struct Endless {
    header: Recording,
    n: usize,
    passes: usize,
}

impl FrameSource for Endless {
    fn header(&self) -> &Recording {
        &self.header
    }
    fn frame_count(&self) -> usize {
        self.n
    }
    fn span(&self) -> Option<(Real, Real)> {
        Some((0.0, (self.n - 1) as Real * 0.1))
    }
    fn pass(&mut self, f: &mut dyn FnMut(Frame)) -> Result<(), RecordingError> {
        self.passes += 1;
        for k in 0..self.n {
            let t = k as Real * 0.1;
            let agents = (0..3)
                .map(|i| AgentSample {
                    x: 2.0 + (t * 0.01 + i as Real) % 20.0,
                    y: 1.0 + i as Real,
                    theta: 0.0,
                    v: 0.1,
                    omega: 0.0,
                    arrived: false,
                    outside: false,
                })
                .collect();
            f(Frame {
                t,
                step: 2 * k as u64,
                agents,
                groups: vec![GroupSample {
                    center: v2(3.0, 2.0),
                    area_ratio: 1.0,
                    ..GroupSample::default()
                }],
            });
        }
        Ok(())
    }
}

/// A run of 40,000 frames is drawn in one pass, and what the pictures keep
/// does not grow with it: the replay page holds at most its frame budget,
/// each plot at most 4,096 points, the GIF at most its frame count.
#[test]
fn pictures_of_a_long_run_stay_bounded() {
    let mut header = tunnel_run(&tunnel_world(), 3, 10, 2, BoundaryKind::None).header();
    header.routes.clear();
    let mut src = Endless {
        header,
        n: 40_000,
        passes: 0,
    };
    let dir = tempfile::tempdir().unwrap();
    let mut opts = RenderOptions::default();
    opts.gif.width = 160;
    opts.gif.max_frames = 40;
    opts.snapshot.width = 300;
    opts.sheet.panel_width = 160;
    opts.html = HtmlOptions {
        max_frames: 500,
        ..HtmlOptions::default()
    };
    let files = render_source(&tunnel_world(), &mut src, dir.path(), &opts).unwrap();
    assert_eq!(src.passes, 1, "one pass over the frames");
    let html = std::fs::read_to_string(files.html.unwrap()).unwrap();
    assert_eq!(html.matches("{\"t\":").count(), 500, "replay frames");
    let plot = std::fs::read_to_string(dir.path().join("plot_speed.svg")).unwrap();
    let pts = plot
        .split("<polyline")
        .filter_map(|p| p.split("points=\"").nth(1))
        .map(|p| p[..p.find('"').unwrap()].split(' ').count())
        .max()
        .unwrap();
    assert!((2048..=4097).contains(&pts), "{pts} plot points");
    let gif = std::fs::read(files.gif.unwrap()).unwrap();
    let mut dec = gif::DecodeOptions::new().read_info(gif.as_slice()).unwrap();
    let mut frames = 0;
    while dec.read_next_frame().unwrap().is_some() {
        frames += 1;
    }
    assert_eq!(frames, 40);
}

/// Drawing from the file gives the same pictures as drawing the same
/// frames from memory.
#[test]
fn pictures_from_the_file_equal_pictures_from_memory() {
    let rec = demo();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("recording.jsonl");
    write(&rec, &path);
    let back = RecordingFile::load(&path).unwrap();
    let mut opts = RenderOptions::default();
    opts.gif.width = 200;
    opts.snapshot.width = 400;
    opts.sheet.panel_width = 200;
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let mut file = RecordingFile::open(&path).unwrap();
    let fa = render_source(&tunnel_world(), &mut file, &a, &opts).unwrap();
    let fb = render_run(&tunnel_world(), &back, &b, &opts).unwrap();
    assert_eq!(fa.all().len(), 14);
    for (x, y) in fa.all().iter().zip(fb.all()) {
        assert_eq!(
            std::fs::read(x).unwrap(),
            std::fs::read(y).unwrap(),
            "{}",
            x.display()
        );
    }
    // A subset draws only what it names.
    opts.pictures = Pictures {
        sheet: true,
        ..Pictures::NONE
    };
    let c = dir.path().join("c");
    let fc = render_source(&tunnel_world(), &mut MemorySource::new(&back), &c, &opts).unwrap();
    assert_eq!(fc.all().len(), 2);
    assert!(c.join("sheet.svg").exists() && !c.join("replay.html").exists());
}
