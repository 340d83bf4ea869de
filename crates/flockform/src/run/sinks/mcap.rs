//! `run.mcap`: the run as an [MCAP](https://mcap.dev) file that Foxglove
//! opens with no plugin (cargo feature `mcap`, on by default). Messages are
//! JSON with Foxglove's well-known schemas, so the 3D panel draws the scene
//! and the plot panel plots the series:
//!
//! | topic | schema | when |
//! |---|---|---|
//! | `/world` | `foxglove.SceneUpdate` | once at t = 0: walls (extruded 0.15 m), discs, the world's bounds, the goal circles |
//! | `/robots` | `foxglove.SceneUpdate` | once at t = 0: each robot's body (its ellipse) and a heading arrow, frame-locked to its frame `robot_<id>` |
//! | `/tf` | `foxglove.FrameTransforms` | every step: `world` → `robot_<id>` for every agent; at recorded frames also `world` → `formation_<k>` (centre, heading) |
//! | `/robots/poses` | `foxglove.PosesInFrame` | every step: every agent's pose in `world`, by id |
//! | `/robots/speeds` | `flockform.AgentSpeeds` | every step: `v` (m/s) and `omega` (rad/s) per agent, by id |
//! | `/formations` | `foxglove.SceneUpdate` | every recorded frame: per group its boundary, control nodes, sensor rays (blocked ones red) and a heading arrow |
//! | `/routes` | `foxglove.SceneUpdate` | whenever a group's route is planned: the route as a line |
//! | `/series` | `flockform.Series` | every time-series row: the columns of `timeseries.csv` |
//! | `/events` | `foxglove.Log` | every event: overlap onsets and arrivals |
//!
//! Log and publish times are the simulated time in nanoseconds from 0
//! (1970-01-01 in Foxglove's clock). Numbers are at
//! [`PRECISION`](crate::output::PRECISION), as in `trajectory.csv`
//! (orientations are quaternions about z at 1e-6). At the end the file
//! gets a `flockform.run` metadata record (scenario, method, seed, group
//! names, state hash) and the summary as an attachment `summary.json`.
//! Chunks are zstd-compressed.

use crate::math::{Real, Vec2};
use crate::metrics::{SeriesRow, TimeSeries};
use crate::output::{PRECISION, push_fixed, round_to};
use crate::run::{RunSink, RunSummary, SinkError};
use crate::sim::record::Frame;
use crate::sim::{Event, Simulation};
use ::mcap::records::MessageHeader;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Height walls and discs are extruded to in the 3D view, m.
const WALL_HEIGHT_M: Real = 0.15;

/// The channels, in the order they are added.
#[derive(Clone, Copy)]
enum Topic {
    World,
    Robots,
    Tf,
    Poses,
    Speeds,
    Formations,
    Routes,
    Series,
    Events,
}

const TOPICS: [(Topic, &str, &str); 9] = [
    (Topic::World, "/world", "foxglove.SceneUpdate"),
    (Topic::Robots, "/robots", "foxglove.SceneUpdate"),
    (Topic::Tf, "/tf", "foxglove.FrameTransforms"),
    (Topic::Poses, "/robots/poses", "foxglove.PosesInFrame"),
    (Topic::Speeds, "/robots/speeds", "flockform.AgentSpeeds"),
    (Topic::Formations, "/formations", "foxglove.SceneUpdate"),
    (Topic::Routes, "/routes", "foxglove.SceneUpdate"),
    (Topic::Series, "/series", "flockform.Series"),
    (Topic::Events, "/events", "foxglove.Log"),
];

type McapWriter = ::mcap::Writer<BufWriter<File>>;

/// Writes `run.mcap` into a folder.
pub struct McapSink {
    path: PathBuf,
    out: Option<McapWriter>,
    /// Channel id and next sequence number per [`TOPICS`] entry.
    channels: Vec<(u16, u32)>,
    /// Routes published so far, per group.
    routes: Vec<usize>,
    /// Each agent's group.
    group_of: Vec<u32>,
    /// Reused message text.
    text: String,
}

impl McapSink {
    /// The file name.
    pub const FILE: &'static str = "run.mcap";

    /// A sink writing `dir/run.mcap` (created when the run begins).
    pub fn new(dir: &Path) -> Self {
        McapSink {
            path: dir.join(Self::FILE),
            out: None,
            channels: Vec::new(),
            routes: Vec::new(),
            group_of: Vec::new(),
            text: String::new(),
        }
    }

    fn err(&self) -> impl FnOnce(::mcap::McapError) -> SinkError + '_ {
        move |e| SinkError::io("writing", &self.path)(std::io::Error::other(e))
    }

    /// Writes `data` on `topic` at simulated time `t`.
    fn publish(&mut self, topic: Topic, t: Real, data: &[u8]) -> Result<(), SinkError> {
        let (channel_id, seq) = &mut self.channels[topic as usize];
        let header = MessageHeader {
            channel_id: *channel_id,
            sequence: *seq,
            log_time: nanos(t),
            publish_time: nanos(t),
        };
        *seq += 1;
        let path = self.path.clone();
        if let Some(w) = self.out.as_mut() {
            w.write_to_known_channel(&header, data)
                .map_err(|e| SinkError::io("writing", &path)(std::io::Error::other(e)))?;
        }
        Ok(())
    }

    fn publish_json(&mut self, topic: Topic, t: Real, v: &Value) -> Result<(), SinkError> {
        let text = v.to_string();
        self.publish(topic, t, text.as_bytes())
    }

    /// The per-step messages: transforms, poses, speeds.
    fn publish_step(&mut self, sim: &Simulation) -> Result<(), SinkError> {
        let p = PRECISION;
        let t = sim.time();
        let mut stamp = String::new();
        push_stamp(&mut stamp, t);
        let s = &mut self.text;
        s.clear();
        s.push_str("{\"transforms\":[");
        for (i, pose) in sim.poses().iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            s.push_str("{\"timestamp\":");
            s.push_str(&stamp);
            s.push_str(",\"parent_frame_id\":\"world\",\"child_frame_id\":\"robot_");
            s.push_str(&i.to_string());
            s.push_str("\",\"translation\":");
            push_vec3(s, pose.p, p.position);
            s.push_str(",\"rotation\":");
            push_quat(s, pose.theta);
            s.push('}');
        }
        s.push_str("]}");
        let text = std::mem::take(&mut self.text);
        let r = self.publish(Topic::Tf, t, text.as_bytes());
        self.text = text;
        r?;

        let s = &mut self.text;
        s.clear();
        s.push_str("{\"timestamp\":");
        s.push_str(&stamp);
        s.push_str(",\"frame_id\":\"world\",\"poses\":[");
        for (i, pose) in sim.poses().iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            s.push_str("{\"position\":");
            push_vec3(s, pose.p, p.position);
            s.push_str(",\"orientation\":");
            push_quat(s, pose.theta);
            s.push('}');
        }
        s.push_str("]}");
        let text = std::mem::take(&mut self.text);
        let r = self.publish(Topic::Poses, t, text.as_bytes());
        self.text = text;
        r?;

        let s = &mut self.text;
        s.clear();
        s.push_str("{\"timestamp\":");
        s.push_str(&stamp);
        for (key, values, d) in [
            ("v", sim.speeds(), p.speed),
            ("omega", sim.turn_rates(), p.turn_rate),
        ] {
            s.push_str(",\"");
            s.push_str(key);
            s.push_str("\":[");
            for (i, &x) in values.iter().enumerate() {
                if i > 0 {
                    s.push(',');
                }
                push_fixed(s, x, d, "null");
            }
            s.push(']');
        }
        s.push('}');
        let text = std::mem::take(&mut self.text);
        let r = self.publish(Topic::Speeds, t, text.as_bytes());
        self.text = text;
        r
    }

    /// Routes planned since the last call, one scene update each.
    fn publish_routes(&mut self, sim: &Simulation) -> Result<(), SinkError> {
        let t = sim.time();
        let mut updates = Vec::new();
        for (gi, g) in sim.groups().iter().enumerate() {
            let Some(log) = g.guide.as_ref().map(|r| r.log()) else {
                continue;
            };
            if self.routes.len() <= gi {
                self.routes.resize(gi + 1, 0);
            }
            if self.routes[gi] < log.len() {
                let (_, pts) = &log[log.len() - 1];
                self.routes[gi] = log.len();
                let mut e = entity(&format!("route_{gi}"), "world", t, false);
                e["lines"] = json!([line(0, pts, 0.02, 0.01, rgba(&[0.90, 0.45, 0.0], 0.9))]);
                e["metadata"] = json!([
                    kv("group", &gi.to_string()),
                    kv("replans", &(log.len() - 1).to_string())
                ]);
                updates.push(e);
            }
        }
        if updates.is_empty() {
            return Ok(());
        }
        self.publish_json(Topic::Routes, t, &scene(updates))
    }
}

impl RunSink for McapSink {
    fn name(&self) -> &str {
        "mcap"
    }
    fn wants_frames(&self) -> bool {
        true
    }
    fn begin(&mut self, sim: &Simulation) -> Result<(), SinkError> {
        let (path, w) = super::create(self.path.parent().unwrap_or(Path::new(".")), Self::FILE)?;
        let mut writer = ::mcap::WriteOptions::new()
            .compression(Some(::mcap::Compression::Zstd))
            .compression_threads(0)
            .profile("")
            .library(concat!("flockform ", env!("CARGO_PKG_VERSION")))
            .create(w)
            .map_err(self.err())?;
        let mut schema_ids: BTreeMap<&str, u16> = BTreeMap::new();
        self.channels.clear();
        for (_, topic, schema) in TOPICS {
            let id = match schema_ids.get(schema) {
                Some(&id) => id,
                None => {
                    let text = schema_json(schema).to_string();
                    let id = writer
                        .add_schema(schema, "jsonschema", text.as_bytes())
                        .map_err(self.err())?;
                    schema_ids.insert(schema, id);
                    id
                }
            };
            let channel = writer
                .add_channel(id, topic, "json", &BTreeMap::new())
                .map_err(self.err())?;
            self.channels.push((channel, 0));
        }
        self.out = Some(writer);
        self.path = path;
        self.group_of = sim.group_of().to_vec();
        let world = world_scene(sim);
        self.publish_json(Topic::World, 0.0, &world)?;
        let robots = robots_scene(sim, &self.group_of);
        self.publish_json(Topic::Robots, 0.0, &robots)
    }
    fn step(&mut self, sim: &Simulation) -> Result<(), SinkError> {
        self.publish_routes(sim)?;
        self.publish_step(sim)
    }
    fn frame(&mut self, _: &Simulation, frame: &Frame) -> Result<(), SinkError> {
        if frame.groups.is_empty() {
            return Ok(());
        }
        let transforms: Vec<Value> = frame
            .groups
            .iter()
            .enumerate()
            .map(|(k, g)| {
                let p = pose(g.center, 0.0, g.heading);
                json!({
                    "timestamp": stamp(frame.t),
                    "parent_frame_id": "world",
                    "child_frame_id": format!("formation_{k}"),
                    "translation": p["position"],
                    "rotation": p["orientation"],
                })
            })
            .collect();
        self.publish_json(Topic::Tf, frame.t, &json!({ "transforms": transforms }))?;
        self.publish_json(Topic::Formations, frame.t, &formations_scene(frame))
    }
    fn series(&mut self, row: &SeriesRow, groups: usize) -> Result<(), SinkError> {
        let mut line = String::new();
        TimeSeries::push_csv_row(&mut line, row, groups);
        let header = TimeSeries::csv_header(groups);
        let mut s = String::from("{\"timestamp\":");
        push_stamp(&mut s, row.t_s);
        for (key, cell) in header.split(',').zip(line.trim_end().split(',')) {
            s.push_str(",\"");
            s.push_str(key);
            s.push_str("\":");
            s.push_str(if cell.is_empty() { "null" } else { cell });
        }
        s.push('}');
        self.publish(Topic::Series, row.t_s, s.as_bytes())
    }
    fn event(&mut self, event: &Event) -> Result<(), SinkError> {
        let (t, level, message) = match *event {
            Event::AgentAgentOverlap { t, a, b } => {
                (t, 3, format!("agents {a} and {b} begin to overlap"))
            }
            Event::AgentObstacleOverlap { t, agent } => {
                (t, 3, format!("agent {agent} begins to overlap an obstacle"))
            }
            Event::Arrived { t, agent } => (t, 2, format!("agent {agent} arrived")),
        };
        let v = json!({
            "timestamp": stamp(t),
            "level": level,
            "message": message,
            "name": "flockform",
            "file": "",
            "line": 0,
        });
        self.publish_json(Topic::Events, t, &v)
    }
    fn finish(
        &mut self,
        sim: &Simulation,
        summary: &RunSummary,
    ) -> Result<Vec<(Option<&'static str>, PathBuf)>, SinkError> {
        let _ = sim;
        let Some(mut w) = self.out.take() else {
            return Ok(vec![(None, self.path.clone())]);
        };
        let names: Vec<&str> = summary.groups.iter().map(|g| g.name.as_str()).collect();
        let metadata = BTreeMap::from([
            ("scenario".to_string(), summary.scenario.clone()),
            ("method".to_string(), summary.method.clone()),
            ("seed".to_string(), summary.seed.to_string()),
            ("agents".to_string(), summary.agents.to_string()),
            ("groups".to_string(), names.join(",")),
            ("state_hash".to_string(), summary.state_hash.clone()),
        ]);
        let end = nanos(summary.sim_time_s);
        let text = summary
            .to_json()
            .map_err(|e| SinkError::io("writing", &self.path)(e.into()))?;
        let path = self.path.clone();
        let io = |e: ::mcap::McapError| SinkError::io("writing", &path)(std::io::Error::other(e));
        w.write_metadata(&::mcap::records::Metadata {
            name: "flockform.run".into(),
            metadata,
        })
        .map_err(io)?;
        w.attach(&::mcap::Attachment {
            log_time: end,
            create_time: end,
            name: "summary.json".into(),
            media_type: "application/json".into(),
            data: text.into_bytes().into(),
        })
        .map_err(io)?;
        w.finish().map_err(io)?;
        drop(w);
        Ok(vec![(None, self.path.clone())])
    }
}

/// Simulated time `t` (s) as nanoseconds.
fn nanos(t: Real) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

/// Foxglove's `time` of `t` s.
fn stamp(t: Real) -> Value {
    let ns = nanos(t);
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn push_stamp(s: &mut String, t: Real) {
    let ns = nanos(t);
    s.push_str("{\"sec\":");
    s.push_str(&(ns / 1_000_000_000).to_string());
    s.push_str(",\"nsec\":");
    s.push_str(&(ns % 1_000_000_000).to_string());
    s.push('}');
}

fn push_vec3(s: &mut String, p: Vec2, d: usize) {
    s.push_str("{\"x\":");
    push_fixed(s, p.x, d, "0");
    s.push_str(",\"y\":");
    push_fixed(s, p.y, d, "0");
    s.push_str(",\"z\":0}");
}

/// Decimals of quaternion components (a heading to well within 1 mrad).
const QUAT_DECIMALS: usize = 6;

/// The rotation by `theta` about z, as `{"x","y","z","w"}`.
fn push_quat(s: &mut String, theta: Real) {
    let (sz, cw) = (theta / 2.0).sin_cos();
    s.push_str("{\"x\":0,\"y\":0,\"z\":");
    push_fixed(s, sz, QUAT_DECIMALS, "0");
    s.push_str(",\"w\":");
    push_fixed(s, cw, QUAT_DECIMALS, "1");
    s.push('}');
}

fn num(x: Real, d: usize) -> Value {
    json!(round_to(x, d))
}

fn vec3(x: Real, y: Real, z: Real) -> Value {
    let d = PRECISION.position;
    json!({"x": num(x, d), "y": num(y, d), "z": num(z, d)})
}

fn pose(p: Vec2, z: Real, theta: Real) -> Value {
    let (sz, cw) = (theta / 2.0).sin_cos();
    json!({
        "position": vec3(p.x, p.y, z),
        "orientation": {"x": 0.0, "y": 0.0, "z": num(sz, QUAT_DECIMALS), "w": num(cw, QUAT_DECIMALS)},
    })
}

fn rgba(rgb: &[f64; 3], a: f64) -> Value {
    json!({"r": rgb[0], "g": rgb[1], "b": rgb[2], "a": a})
}

/// Group `g`'s colour (`output::palette`, as in the pictures and the
/// replay page), RGB 0–1 to 3 decimals.
fn group_colour(g: usize) -> [f64; 3] {
    crate::output::palette::group(g).map(|c| (c as f64 / 255.0 * 1000.0).round() / 1000.0)
}

fn kv(key: &str, value: &str) -> Value {
    json!({"key": key, "value": value})
}

/// A scene entity with every primitive list empty.
fn entity(id: &str, frame: &str, t: Real, frame_locked: bool) -> Value {
    json!({
        "timestamp": stamp(t),
        "frame_id": frame,
        "id": id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": frame_locked,
        "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [],
        "lines": [], "triangles": [], "texts": [], "models": [],
    })
}

fn scene(entities: Vec<Value>) -> Value {
    json!({"deletions": [], "entities": entities})
}

/// A line primitive (`kind` 0 strip, 1 loop, 2 list) at height `z`.
fn line(kind: u8, pts: &[Vec2], z: Real, thickness: Real, color: Value) -> Value {
    let points: Vec<Value> = pts.iter().map(|p| vec3(p.x, p.y, z)).collect();
    json!({
        "type": kind,
        "pose": pose(Vec2::ZERO, 0.0, 0.0),
        "thickness": thickness,
        "scale_invariant": false,
        "points": points,
        "color": color,
        "colors": [],
        "indices": [],
    })
}

fn cylinder(c: Vec2, theta: Real, size: (Real, Real, Real), color: Value) -> Value {
    json!({
        "pose": pose(c, size.2 / 2.0, theta),
        "size": vec3(size.0, size.1, size.2),
        "bottom_scale": 1.0,
        "top_scale": 1.0,
        "color": color,
    })
}

fn arrow(p: Vec2, theta: Real, length: Real, diameter: Real, z: Real, color: Value) -> Value {
    json!({
        "pose": pose(p, z, theta),
        "shaft_length": num(length * 0.7, PRECISION.position),
        "shaft_diameter": num(diameter * 0.4, PRECISION.position),
        "head_length": num(length * 0.3, PRECISION.position),
        "head_diameter": num(diameter, PRECISION.position),
        "color": color,
    })
}

/// Walls extruded from a closed outline: two triangles per edge, and the
/// outline on top.
fn extruded(pts: &[Vec2], height: Real, color: &Value) -> (Value, Value) {
    let mut tri = Vec::with_capacity(pts.len() * 6);
    for (i, &a) in pts.iter().enumerate() {
        let b = pts[(i + 1) % pts.len()];
        for (p, z) in [
            (a, 0.0),
            (b, 0.0),
            (b, height),
            (a, 0.0),
            (b, height),
            (a, height),
        ] {
            tri.push(vec3(p.x, p.y, z));
        }
    }
    let triangles = json!({
        "pose": pose(Vec2::ZERO, 0.0, 0.0),
        "points": tri,
        "color": color,
        "colors": [],
        "indices": [],
    });
    let top = line(1, pts, height, 0.01, rgba(&[0.2, 0.2, 0.2], 1.0));
    (triangles, top)
}

/// `/world`: walls, discs, bounds and goals.
fn world_scene(sim: &Simulation) -> Value {
    let world = sim.world();
    let wall = rgba(&[0.55, 0.55, 0.58], 0.9);
    let mut walls = entity("walls", "world", 0.0, false);
    let (mut triangles, mut lines, mut cylinders) = (Vec::new(), Vec::new(), Vec::new());
    // The world's grid rectangles (a ROS map) and polygons alike.
    for poly in world.polygons() {
        let (t, l) = extruded(&poly.pts, WALL_HEIGHT_M, &wall);
        triangles.push(t);
        lines.push(l);
    }
    for c in world.circles() {
        let d = 2.0 * c.r;
        cylinders.push(cylinder(c.c, 0.0, (d, d, WALL_HEIGHT_M), wall.clone()));
    }
    let b = world.bounds();
    let corners = [
        b.min,
        Vec2::new(b.max.x, b.min.y),
        b.max,
        Vec2::new(b.min.x, b.max.y),
    ];
    lines.push(line(1, &corners, 0.0, 0.02, rgba(&[0.3, 0.3, 0.3], 1.0)));
    walls["triangles"] = Value::Array(triangles);
    walls["lines"] = Value::Array(lines);
    walls["cylinders"] = Value::Array(cylinders);
    let mut goals = entity("goals", "world", 0.0, false);
    let (pts, radii) = sim.goals();
    goals["cylinders"] = pts
        .iter()
        .zip(radii)
        .map(|(&p, &r)| {
            cylinder(
                p,
                0.0,
                (2.0 * r, 2.0 * r, 0.002),
                rgba(&[0.1, 0.6, 0.2], 0.5),
            )
        })
        .collect();
    scene(vec![walls, goals])
}

/// `/robots`: one entity per robot in its own frame.
fn robots_scene(sim: &Simulation, group_of: &[u32]) -> Value {
    let mut entities = Vec::with_capacity(group_of.len());
    for (i, &g) in group_of.iter().enumerate() {
        let robot = sim.group_robot(g as usize);
        let (a, b) = (robot.body_a, robot.body_b);
        let colour = group_colour(g as usize);
        let mut e = entity(&format!("robot_{i}"), &format!("robot_{i}"), 0.0, true);
        e["cylinders"] = json!([cylinder(
            Vec2::ZERO,
            0.0,
            (2.0 * a, 2.0 * b, 0.03),
            rgba(&colour, 1.0)
        )]);
        e["arrows"] = json!([arrow(
            Vec2::ZERO,
            0.0,
            1.6 * a,
            0.6 * b,
            0.035,
            rgba(&[0.1, 0.1, 0.1], 1.0)
        )]);
        e["metadata"] = json!([kv("agent", &i.to_string()), kv("group", &g.to_string())]);
        entities.push(e);
    }
    scene(entities)
}

/// `/formations`: per group its boundary, nodes, sensors and heading.
fn formations_scene(frame: &Frame) -> Value {
    let mut entities = Vec::with_capacity(frame.groups.len());
    for (k, g) in frame.groups.iter().enumerate() {
        let colour = group_colour(k);
        let mut e = entity(&format!("formation_{k}"), "world", frame.t, false);
        let mut lines = Vec::new();
        if g.boundary.len() >= 2 {
            lines.push(line(1, &g.boundary, 0.01, 0.012, rgba(&colour, 1.0)));
        }
        let (mut free, mut blocked) = (Vec::new(), Vec::new());
        for (j, &end) in g.sensor_ends.iter().enumerate() {
            let list = match g.sensor_blocked.get(j) {
                Some(true) => &mut blocked,
                _ => &mut free,
            };
            list.extend([g.center, end]);
        }
        if !free.is_empty() {
            lines.push(line(2, &free, 0.005, 0.004, rgba(&[0.5, 0.5, 0.5], 0.6)));
        }
        if !blocked.is_empty() {
            lines.push(line(
                2,
                &blocked,
                0.005,
                0.006,
                rgba(&[0.85, 0.1, 0.1], 1.0),
            ));
        }
        e["lines"] = Value::Array(lines);
        e["cubes"] = g
            .nodes
            .iter()
            .map(|&n| {
                json!({
                    "pose": pose(n, 0.02, g.heading),
                    "size": vec3(0.04, 0.04, 0.04),
                    "color": rgba(&[0.05, 0.05, 0.05], 1.0),
                })
            })
            .collect();
        e["arrows"] = json!([arrow(
            g.center,
            g.heading,
            0.3,
            0.06,
            0.05,
            rgba(&colour, 1.0)
        )]);
        e["metadata"] = json!([
            kv("group", &k.to_string()),
            kv(
                "area_ratio",
                &format!("{}", round_to(g.area_ratio, PRECISION.ratio))
            ),
        ]);
        entities.push(e);
    }
    scene(entities)
}

/// A JSON Schema object with `props` (name, schema), all required.
fn object(title: &str, props: &[(&str, Value)]) -> Value {
    let properties: serde_json::Map<String, Value> = props
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    let required: Vec<&str> = props.iter().map(|(k, _)| *k).collect();
    let mut o = json!({"type": "object", "properties": properties, "required": required});
    if !title.is_empty() {
        o["title"] = json!(title);
    }
    o
}

fn array(items: Value) -> Value {
    json!({"type": "array", "items": items})
}

/// The JSON Schema of a channel's messages (the fields flockform writes;
/// Foxglove recognises its types by the schema name).
fn schema_json(name: &str) -> Value {
    let number = json!({"type": "number"});
    let nullable = json!({"type": ["number", "null"]});
    let string = json!({"type": "string"});
    let time = object(
        "time",
        &[
            ("sec", json!({"type": "integer", "minimum": 0})),
            (
                "nsec",
                json!({"type": "integer", "minimum": 0, "maximum": 999_999_999}),
            ),
        ],
    );
    let xyz = |t: &str| {
        object(
            t,
            &[
                ("x", number.clone()),
                ("y", number.clone()),
                ("z", number.clone()),
            ],
        )
    };
    let quat = object(
        "foxglove.Quaternion",
        &[
            ("x", number.clone()),
            ("y", number.clone()),
            ("z", number.clone()),
            ("w", number.clone()),
        ],
    );
    let pose = object(
        "foxglove.Pose",
        &[
            ("position", xyz("foxglove.Vector3")),
            ("orientation", quat.clone()),
        ],
    );
    let color = object(
        "foxglove.Color",
        &[
            ("r", number.clone()),
            ("g", number.clone()),
            ("b", number.clone()),
            ("a", number.clone()),
        ],
    );
    match name {
        "foxglove.FrameTransforms" => object(
            name,
            &[(
                "transforms",
                array(object(
                    "foxglove.FrameTransform",
                    &[
                        ("timestamp", time),
                        ("parent_frame_id", string.clone()),
                        ("child_frame_id", string),
                        ("translation", xyz("foxglove.Vector3")),
                        ("rotation", quat),
                    ],
                )),
            )],
        ),
        "foxglove.PosesInFrame" => object(
            name,
            &[
                ("timestamp", time),
                ("frame_id", string),
                ("poses", array(pose)),
            ],
        ),
        "foxglove.Log" => object(
            name,
            &[
                ("timestamp", time),
                (
                    "level",
                    json!({"type": "integer", "minimum": 0, "maximum": 5}),
                ),
                ("message", string.clone()),
                ("name", string.clone()),
                ("file", string),
                ("line", json!({"type": "integer", "minimum": 0})),
            ],
        ),
        "flockform.AgentSpeeds" => object(
            name,
            &[
                ("timestamp", time),
                (
                    "v",
                    array(json!({"type": "number", "description": "forward speed, m/s"})),
                ),
                (
                    "omega",
                    array(json!({"type": "number", "description": "turn rate, rad/s"})),
                ),
            ],
        ),
        "flockform.Series" => {
            // The columns of timeseries.csv (groups' area ratios as
            // `area_ratio_g<k>`, not required: their number varies).
            let header = TimeSeries::csv_header(0);
            let mut props = vec![("timestamp", time)];
            for key in header.split(',') {
                props.push((key, nullable.clone()));
            }
            let mut o = object(name, &props);
            o["additionalProperties"] = nullable;
            o
        }
        _ => {
            let prim = |t: &str, fields: &[(&str, Value)]| object(t, fields);
            let point = xyz("foxglove.Point3");
            let entity = object(
                "foxglove.SceneEntity",
                &[
                    ("timestamp", time.clone()),
                    ("frame_id", string.clone()),
                    ("id", string.clone()),
                    (
                        "lifetime",
                        object(
                            "duration",
                            &[
                                ("sec", json!({"type": "integer"})),
                                ("nsec", json!({"type": "integer"})),
                            ],
                        ),
                    ),
                    ("frame_locked", json!({"type": "boolean"})),
                    (
                        "metadata",
                        array(object(
                            "foxglove.KeyValuePair",
                            &[("key", string.clone()), ("value", string.clone())],
                        )),
                    ),
                    (
                        "arrows",
                        array(prim(
                            "foxglove.ArrowPrimitive",
                            &[
                                ("pose", pose.clone()),
                                ("shaft_length", number.clone()),
                                ("shaft_diameter", number.clone()),
                                ("head_length", number.clone()),
                                ("head_diameter", number.clone()),
                                ("color", color.clone()),
                            ],
                        )),
                    ),
                    (
                        "cubes",
                        array(prim(
                            "foxglove.CubePrimitive",
                            &[
                                ("pose", pose.clone()),
                                ("size", xyz("foxglove.Vector3")),
                                ("color", color.clone()),
                            ],
                        )),
                    ),
                    (
                        "spheres",
                        array(prim(
                            "foxglove.SpherePrimitive",
                            &[
                                ("pose", pose.clone()),
                                ("size", xyz("foxglove.Vector3")),
                                ("color", color.clone()),
                            ],
                        )),
                    ),
                    (
                        "cylinders",
                        array(prim(
                            "foxglove.CylinderPrimitive",
                            &[
                                ("pose", pose.clone()),
                                ("size", xyz("foxglove.Vector3")),
                                ("bottom_scale", number.clone()),
                                ("top_scale", number.clone()),
                                ("color", color.clone()),
                            ],
                        )),
                    ),
                    (
                        "lines",
                        array(prim(
                            "foxglove.LinePrimitive",
                            &[
                                (
                                    "type",
                                    json!({"type": "integer", "minimum": 0, "maximum": 2}),
                                ),
                                ("pose", pose.clone()),
                                ("thickness", number.clone()),
                                ("scale_invariant", json!({"type": "boolean"})),
                                ("points", array(point.clone())),
                                ("color", color.clone()),
                                ("colors", array(color.clone())),
                                ("indices", array(json!({"type": "integer", "minimum": 0}))),
                            ],
                        )),
                    ),
                    (
                        "triangles",
                        array(prim(
                            "foxglove.TriangleListPrimitive",
                            &[
                                ("pose", pose.clone()),
                                ("points", array(point)),
                                ("color", color.clone()),
                                ("colors", array(color)),
                                ("indices", array(json!({"type": "integer", "minimum": 0}))),
                            ],
                        )),
                    ),
                    (
                        "texts",
                        array(json!({"title": "foxglove.TextPrimitive", "type": "object"})),
                    ),
                    (
                        "models",
                        array(json!({"title": "foxglove.ModelPrimitive", "type": "object"})),
                    ),
                ],
            );
            let deletion = object(
                "foxglove.SceneEntityDeletion",
                &[
                    ("timestamp", time),
                    (
                        "type",
                        json!({"type": "integer", "minimum": 0, "maximum": 1}),
                    ),
                    ("id", string),
                ],
            );
            object(
                name,
                &[("deletions", array(deletion)), ("entities", array(entity))],
            )
        }
    }
}

#[cfg(test)]
mod tests {
    /// The MCAP scene colours a group as the pictures and the replay page
    /// do: the one palette, `output::palette`.
    #[test]
    fn groups_have_the_pictures_colours() {
        for g in 0..10 {
            let c = super::group_colour(g);
            let p = crate::output::palette::group(g);
            for k in 0..3 {
                assert!(
                    (c[k] * 255.0 - p[k] as f64).abs() < 0.2,
                    "group {g}: {c:?} vs {p:?}"
                );
            }
        }
    }
}
