//! `recording.jsonl`: the sampled frames of a run as JSON Lines, written
//! frame by frame while the run goes and read back in passes, so neither
//! side holds the run in memory.
//!
//! Line 1 is the header: `{"format":"flockform-recording","version":2,
//! "dt","every","agents","body","sensing","groups":[{"name","agents":{"start","end"},
//! "body","sensing"}],"goals":[[x,y,r],…],"agent_fields":[…],
//! "outline_tolerance","map":{"file","hash"}}`: a group's `name` (absent
//! when unnamed, and in recordings written before names were) and `map`,
//! the ROS map the world was built from with the hash of its files
//! (absent without a map), are optional, so older recordings still read. Then, in time
//! order, one line per frame and one per route as it is planned:
//!
//! - frame: `{"t":s,"s":step,"a":[x,y,θ,v,ω,flags, …],"g":[{…}]}` — `a` holds
//!   six numbers per agent in id order (`agent_fields`; flags: 1 arrived,
//!   2 outside its boundary), `g` one object per group: `c` centre, `h`
//!   heading, `n` control nodes, `se` sensor ends, `sb` sensor blocked
//!   (0/1), `k` boundary kind, `b` boundary polyline (thinned to within
//!   [`OUTLINE_TOLERANCE_M`]), `r` reference points
//!   (points as flat `[x,y,x,y,…]`), `ar` area ratio;
//! - route: `{"route":{"t":s,"g":group,"p":[x,y,…]}}`;
//!
//! and last `{"end":{"frames":n,"steps":s,"t":s}}`, so a file cut short is
//! told from a finished one. Numbers are written at
//! [`PRECISION`](super::PRECISION); a non-finite value is `null`.

use super::{PRECISION, Precision, push_fixed, round_to};
use crate::guidance::RouteSample;
use crate::math::{Real, Vec2};
use crate::sim::Simulation;
use crate::sim::record::{
    AgentSample, BoundaryKind, Frame, GroupInfo, GroupSample, MapStamp, Recording,
};
use serde::{Deserialize, Serialize};
use std::io::{self, BufRead, Write};
use std::path::{Path, PathBuf};

/// The `format` value of a recording header.
pub const FORMAT: &str = "flockform-recording";
/// The format version this library writes and reads.
pub const VERSION: u32 = 2;
/// The per-agent numbers of a frame's `a` array, in order.
pub const AGENT_FIELDS: [&str; 6] = ["x", "y", "theta", "v", "omega", "flags"];
/// Boundary outlines are thinned (Douglas–Peucker) to within this of the
/// method's own polyline, m: they are drawn, not measured, and 1 mm is
/// finer than a pixel of any picture while it halves the recording.
pub const OUTLINE_TOLERANCE_M: Real = 1e-3;

/// A recording that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The file cannot be opened or read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: io::Error,
    },
    /// A line is not the JSON it should be.
    #[error("{path}:{line}:{column}: not a flockform recording: {message}")]
    Parse {
        /// The file.
        path: String,
        /// Line, from 1.
        line: u64,
        /// Column, from 1.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// The lines parse but do not make a recording (wrong format or
    /// version, agent counts that disagree, times out of order, cut short).
    #[error("{path}:{line}: {message}")]
    Format {
        /// The file.
        path: String,
        /// Line, from 1.
        line: u64,
        /// What is wrong.
        message: String,
    },
}

#[derive(Serialize, Deserialize)]
struct HeaderLine {
    format: String,
    version: u32,
    dt: Real,
    every: u64,
    agents: usize,
    body: (Real, Real),
    sensing: (Real, Real),
    groups: Vec<GroupInfo>,
    goals: Vec<[Real; 3]>,
    agent_fields: Vec<String>,
    #[serde(default)]
    outline_tolerance: Real,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    map: Option<MapStamp>,
}

/// Appends `pts` as a flat `[x,y,…]` array.
fn push_points(out: &mut String, pts: &[Vec2], d: usize) {
    out.push('[');
    for (i, p) in pts.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        push_fixed(out, p.x, d, "null");
        out.push(',');
        push_fixed(out, p.y, d, "null");
    }
    out.push(']');
}

fn kind_name(k: BoundaryKind) -> &'static str {
    match k {
        BoundaryKind::None => "none",
        BoundaryKind::Ellipse => "ellipse",
        BoundaryKind::Spline => "spline",
        BoundaryKind::LsFit => "ls-fit",
    }
}

/// Appends frame `f` as one JSON object (no newline) at precision `p`;
/// with `simplify = Some(tol)` boundary polylines are thinned to within
/// `tol` m (the replay page's level of detail).
pub(crate) fn push_frame(out: &mut String, f: &Frame, p: &Precision, simplify: Option<Real>) {
    out.push_str("{\"t\":");
    push_fixed(out, f.t, p.time, "null");
    out.push_str(",\"s\":");
    out.push_str(&f.step.to_string());
    out.push_str(",\"a\":[");
    for (i, a) in f.agents.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        push_fixed(out, a.x, p.position, "null");
        out.push(',');
        push_fixed(out, a.y, p.position, "null");
        out.push(',');
        push_fixed(out, a.theta, p.angle, "null");
        out.push(',');
        push_fixed(out, a.v, p.speed, "null");
        out.push(',');
        push_fixed(out, a.omega, p.turn_rate, "null");
        out.push(',');
        out.push(char::from(
            b'0' + (a.arrived as u8 | (a.outside as u8) << 1),
        ));
    }
    out.push_str("],\"g\":[");
    for (i, g) in f.groups.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push_str("{\"c\":");
        push_points(out, &[g.center], p.position);
        out.push_str(",\"h\":");
        push_fixed(out, g.heading, p.angle, "null");
        out.push_str(",\"n\":");
        push_points(out, &g.nodes, p.position);
        out.push_str(",\"se\":");
        push_points(out, &g.sensor_ends, p.position);
        out.push_str(",\"sb\":[");
        for (j, &b) in g.sensor_blocked.iter().enumerate() {
            if j > 0 {
                out.push(',');
            }
            out.push(if b { '1' } else { '0' });
        }
        out.push_str("],\"k\":\"");
        out.push_str(kind_name(g.boundary_kind));
        out.push_str("\",\"b\":");
        match simplify {
            Some(tol) if g.boundary.len() > 8 => {
                push_points(out, &simplify_closed(&g.boundary, tol), p.position)
            }
            _ => push_points(out, &g.boundary, p.position),
        }
        out.push_str(",\"r\":");
        push_points(out, &g.refs, p.position);
        out.push_str(",\"ar\":");
        push_fixed(out, g.area_ratio, p.ratio, "null");
        out.push('}');
    }
    out.push_str("]}");
}

/// Appends route `r` as `{"t","g","p"}` at precision `p`.
pub(crate) fn push_route(out: &mut String, r: &RouteSample, p: &Precision) {
    out.push_str("{\"t\":");
    push_fixed(out, r.t, p.time, "null");
    out.push_str(",\"g\":");
    out.push_str(&r.group.to_string());
    out.push_str(",\"p\":");
    push_points(out, &r.points, p.position);
    out.push('}');
}

/// A closed polyline thinned by Douglas–Peucker to within `tol` of the
/// original (both halves split at the point farthest from the first).
pub(crate) fn simplify_closed(pts: &[Vec2], tol: Real) -> Vec<Vec2> {
    let n = pts.len();
    if n < 4 {
        return pts.to_vec();
    }
    let far = (1..n)
        .max_by(|&a, &b| {
            (pts[a] - pts[0])
                .length_squared()
                .total_cmp(&(pts[b] - pts[0]).length_squared())
        })
        .unwrap_or(n / 2);
    // The ring closed by repeating the first point, split at `far`.
    let ring: Vec<Vec2> = pts.iter().copied().chain([pts[0]]).collect();
    let mut keep = vec![false; n + 1];
    keep[0] = true;
    keep[far] = true;
    dp(&ring, 0, far, tol, &mut keep);
    dp(&ring, far, n, tol, &mut keep);
    (0..n).filter(|&i| keep[i]).map(|i| pts[i]).collect()
}

fn dp(pts: &[Vec2], a: usize, b: usize, tol: Real, keep: &mut [bool]) {
    if b <= a + 1 {
        return;
    }
    let (p, q) = (pts[a], pts[b]);
    let d = q - p;
    let len2 = d.length_squared();
    let (mut worst, mut at) = (0.0, a);
    for (i, &x) in pts.iter().enumerate().take(b).skip(a + 1) {
        let e = if len2 > 0.0 {
            let s = ((x - p).dot(d) / len2).clamp(0.0, 1.0);
            (x - (p + d * s)).length()
        } else {
            (x - p).length()
        };
        if e > worst {
            (worst, at) = (e, i);
        }
    }
    if worst > tol {
        keep[at] = true;
        dp(pts, a, at, tol, keep);
        dp(pts, at, b, tol, keep);
    }
}

/// Writes a recording line by line: the header at creation, then frames and
/// routes as they come, and the closing line at [`finish`](Self::finish).
pub struct RecordingWriter<W: Write> {
    out: W,
    line: String,
    frames: u64,
    last: Option<(Real, u64)>,
    routes_written: Vec<usize>,
}

impl<W: Write> RecordingWriter<W> {
    /// Writes the header of `header` (its constant data; its frames are
    /// ignored and its routes written as route lines).
    pub fn new(mut out: W, header: &Recording) -> io::Result<Self> {
        let p = PRECISION.position;
        let h = HeaderLine {
            format: FORMAT.into(),
            version: VERSION,
            dt: header.dt,
            every: header.every,
            agents: header.goals.len(),
            body: (round_to(header.body.0, p), round_to(header.body.1, p)),
            sensing: (round_to(header.sensing.0, p), round_to(header.sensing.1, p)),
            groups: header
                .group_infos()
                .into_iter()
                .map(|g| GroupInfo {
                    body: (round_to(g.body.0, p), round_to(g.body.1, p)),
                    sensing: (round_to(g.sensing.0, p), round_to(g.sensing.1, p)),
                    ..g
                })
                .collect(),
            goals: header
                .goals
                .iter()
                .map(|(c, r)| [round_to(c.x, p), round_to(c.y, p), round_to(*r, p)])
                .collect(),
            agent_fields: AGENT_FIELDS.iter().map(|s| s.to_string()).collect(),
            outline_tolerance: OUTLINE_TOLERANCE_M,
            map: header.map.clone(),
        };
        serde_json::to_writer(&mut out, &h).map_err(io::Error::other)?;
        out.write_all(b"\n")?;
        let mut w = Self {
            out,
            line: String::new(),
            frames: 0,
            last: None,
            routes_written: Vec::new(),
        };
        for r in &header.routes {
            w.route(r)?;
            if w.routes_written.len() <= r.group {
                w.routes_written.resize(r.group + 1, 0);
            }
            w.routes_written[r.group] += 1;
        }
        Ok(w)
    }

    /// Writes one frame.
    pub fn frame(&mut self, f: &Frame) -> io::Result<()> {
        self.line.clear();
        push_frame(&mut self.line, f, &PRECISION, Some(OUTLINE_TOLERANCE_M));
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())?;
        self.frames += 1;
        self.last = Some((f.t, f.step));
        Ok(())
    }

    /// Writes one route.
    pub fn route(&mut self, r: &RouteSample) -> io::Result<()> {
        self.line.clear();
        self.line.push_str("{\"route\":");
        push_route(&mut self.line, r, &PRECISION);
        self.line.push_str("}\n");
        self.out.write_all(self.line.as_bytes())
    }

    /// Writes the routes `sim`'s groups planned since the last call (or
    /// since the header's routes).
    pub fn new_routes(&mut self, sim: &Simulation) -> io::Result<()> {
        for (gi, g) in sim.groups().iter().enumerate() {
            let Some(log) = g.guide.as_ref().map(|r| r.log()) else {
                continue;
            };
            if self.routes_written.len() <= gi {
                self.routes_written.resize(gi + 1, 0);
            }
            while self.routes_written[gi] < log.len() {
                let (t, pts) = &log[self.routes_written[gi]];
                let r = RouteSample {
                    t: *t,
                    group: gi,
                    points: pts.clone(),
                };
                self.route(&r)?;
                self.routes_written[gi] += 1;
            }
        }
        Ok(())
    }

    /// Step of the last frame written.
    pub fn last_step(&self) -> Option<u64> {
        self.last.map(|l| l.1)
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Writes the closing line, flushes, and returns the inner writer.
    pub fn finish(mut self) -> io::Result<W> {
        let (t, s) = self.last.unwrap_or((0.0, 0));
        self.line.clear();
        self.line.push_str("{\"end\":{\"frames\":");
        self.line.push_str(&self.frames.to_string());
        self.line.push_str(",\"steps\":");
        self.line.push_str(&s.to_string());
        self.line.push_str(",\"t\":");
        push_fixed(&mut self.line, t, PRECISION.time, "null");
        self.line.push_str("}}\n");
        self.out.write_all(self.line.as_bytes())?;
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Frames for the pictures, read in passes in time order: a recording file
/// ([`RecordingFile`]) or one held in memory ([`MemorySource`]).
pub trait FrameSource {
    /// The run's constant data and every route (no frames).
    fn header(&self) -> &Recording;
    /// Number of frames.
    fn frame_count(&self) -> usize;
    /// Times of the first and last frame, s (`None`: no frames).
    fn span(&self) -> Option<(Real, Real)>;
    /// Calls `f` with every frame in time order (each call a fresh pass).
    fn pass(&mut self, f: &mut dyn FnMut(Frame)) -> Result<(), RecordingError>;
}

/// A [`Recording`] in memory as a [`FrameSource`].
pub struct MemorySource<'a> {
    rec: &'a Recording,
    header: Recording,
}

impl<'a> MemorySource<'a> {
    /// Wraps `rec`.
    pub fn new(rec: &'a Recording) -> Self {
        Self {
            rec,
            header: rec.header(),
        }
    }
}

impl FrameSource for MemorySource<'_> {
    fn header(&self) -> &Recording {
        &self.header
    }
    fn frame_count(&self) -> usize {
        self.rec.frames.len()
    }
    fn span(&self) -> Option<(Real, Real)> {
        Some((self.rec.frames.first()?.t, self.rec.frames.last()?.t))
    }
    fn pass(&mut self, f: &mut dyn FnMut(Frame)) -> Result<(), RecordingError> {
        for fr in &self.rec.frames {
            f(fr.clone());
        }
        Ok(())
    }
}

#[derive(Deserialize)]
struct GroupLine {
    c: Vec<Option<Real>>,
    h: Option<Real>,
    n: Vec<Option<Real>>,
    se: Vec<Option<Real>>,
    sb: Vec<u8>,
    k: BoundaryKind,
    b: Vec<Option<Real>>,
    r: Vec<Option<Real>>,
    ar: Option<Real>,
}

#[derive(Deserialize)]
struct RouteLine {
    t: Real,
    g: usize,
    p: Vec<Option<Real>>,
}

#[derive(Deserialize)]
struct EndLine {
    frames: u64,
}

/// Any line after the header.
#[derive(Deserialize)]
struct Line {
    t: Option<Real>,
    s: Option<u64>,
    a: Option<Vec<Option<Real>>>,
    g: Option<Vec<GroupLine>>,
    route: Option<RouteLine>,
    end: Option<EndLine>,
}

/// A recorded group name: empty, or what a scenario accepts (1–40 ASCII
/// letters, digits, `-`, `_`).
fn name_ok(n: &str) -> bool {
    n.len() <= 40
        && n.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_'))
}

/// A map hash as written: `fnv1a64:` and 16 lower-case hex digits.
fn hash_ok(h: &str) -> bool {
    h.strip_prefix("fnv1a64:").is_some_and(|d| {
        d.len() == 16
            && d.bytes()
                .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
    })
}

fn num(x: Option<Real>) -> Real {
    x.unwrap_or(Real::NAN)
}

fn points(v: &[Option<Real>]) -> Vec<Vec2> {
    v.chunks_exact(2)
        .map(|c| Vec2::new(num(c[0]), num(c[1])))
        .collect()
}

enum Parsed {
    Frame(Frame),
    Route(RouteSample),
    End(u64),
}

/// Reads a recording line by line.
struct Reader<R: BufRead> {
    r: R,
    path: String,
    line: String,
    lineno: u64,
    agents: usize,
    /// Groups in the header.
    groups: usize,
    /// The header's step length, s.
    dt: Real,
}

impl<R: BufRead> Reader<R> {
    fn io(&self, e: io::Error) -> RecordingError {
        RecordingError::Io {
            path: self.path.clone(),
            source: e,
        }
    }
    fn format(&self, message: String) -> RecordingError {
        RecordingError::Format {
            path: self.path.clone(),
            line: self.lineno,
            message,
        }
    }
    fn parse_err(&self, e: serde_json::Error) -> RecordingError {
        RecordingError::Parse {
            path: self.path.clone(),
            line: self.lineno,
            column: e.column(),
            message: e.to_string(),
        }
    }

    /// The next non-empty line, or `None` at the end of the file.
    fn next_line(&mut self) -> Result<Option<()>, RecordingError> {
        loop {
            self.line.clear();
            let n = self.r.read_line(&mut self.line).map_err(|e| self.io(e))?;
            if n == 0 {
                return Ok(None);
            }
            self.lineno += 1;
            if !self.line.trim().is_empty() {
                return Ok(Some(()));
            }
        }
    }

    fn header(&mut self) -> Result<Recording, RecordingError> {
        if self.next_line()?.is_none() {
            return Err(self.format("empty file: not a flockform recording".into()));
        }
        let h: HeaderLine = serde_json::from_str(&self.line).map_err(|e| self.parse_err(e))?;
        if h.format != FORMAT {
            return Err(self.format(format!(
                "format `{}` is not `{FORMAT}`: not a flockform recording",
                h.format
            )));
        }
        if h.version != VERSION {
            return Err(self.format(format!(
                "recording format version {} (this flockform reads version {VERSION}): re-run the scenario with this version",
                h.version
            )));
        }
        if h.agent_fields != AGENT_FIELDS {
            return Err(self.format(format!(
                "agent fields {:?} are not {AGENT_FIELDS:?}",
                h.agent_fields
            )));
        }
        if h.goals.len() != h.agents {
            return Err(self.format(format!("{} goals for {} agents", h.goals.len(), h.agents)));
        }
        if !(h.dt.is_finite() && h.dt > 0.0 && h.dt <= 1.0) {
            return Err(self.format(format!("step length dt = {} s is not in (0, 1]", h.dt)));
        }
        if h.every == 0 {
            return Err(self.format("`every` is 0: frames are every 1 or more steps".into()));
        }
        let size_ok = |v: (Real, Real)| {
            [v.0, v.1]
                .iter()
                .all(|x| x.is_finite() && *x > 0.0 && *x < 100.0)
        };
        if !size_ok(h.body) || !size_ok(h.sensing) {
            return Err(self.format(
                "a body or sensing size that is not a positive length under 100 m".into(),
            ));
        }
        if let Some(g) = h
            .goals
            .iter()
            .find(|g| !g.iter().all(|x| x.is_finite() && x.abs() <= MAX_RECORDED))
        {
            return Err(self.format(format!(
                "a goal at {g:?}: coordinates must be finite, within ±{MAX_RECORDED} m"
            )));
        }
        if h.groups.iter().any(|g| g.agents.end > h.agents) {
            return Err(self.format("a group lists agents beyond the agent count".into()));
        }
        if let Some(g) = h
            .groups
            .iter()
            .find(|g| g.agents.start > g.agents.end || !size_ok(g.body) || !size_ok(g.sensing))
        {
            return Err(self.format(format!(
                "a group with agents {}..{}, body {:?}, sensing {:?}: agents must be a range, sizes positive lengths under 100 m",
                g.agents.start, g.agents.end, g.body, g.sensing
            )));
        }
        if let Some(g) = h.groups.iter().find(|g| !name_ok(&g.name)) {
            return Err(self.format(format!(
                "a group named `{}`: a name is at most 40 ASCII letters, digits, `-` or `_`",
                g.name.escape_debug()
            )));
        }
        if let Some(m) = &h.map
            && (m.file.is_empty() || m.file.len() > 4096 || !hash_ok(&m.hash))
        {
            return Err(self.format(format!(
                "a map stamp with file `{}` and hash `{}`: the file is a path of 1 to 4096 bytes, the hash `fnv1a64:` and 16 hex digits",
                m.file.escape_debug(),
                m.hash.escape_debug()
            )));
        }
        self.agents = h.agents;
        self.groups = h.groups.len();
        self.dt = h.dt;
        Ok(Recording {
            dt: h.dt,
            every: h.every,
            body: h.body,
            sensing: h.sensing,
            goals: h
                .goals
                .iter()
                .map(|g| (Vec2::new(g[0], g[1]), g[2]))
                .collect(),
            groups: h.groups,
            frames: Vec::new(),
            routes: Vec::new(),
            map: h.map,
        })
    }

    /// The next item, or `None` at the end of the file.
    fn next(&mut self) -> Result<Option<Parsed>, RecordingError> {
        if self.next_line()?.is_none() {
            return Ok(None);
        }
        let l: Line = serde_json::from_str(&self.line).map_err(|e| self.parse_err(e))?;
        if let Some(e) = l.end {
            return Ok(Some(Parsed::End(e.frames)));
        }
        if let Some(r) = l.route {
            check_route(&r, self.groups).map_err(|m| self.format(m))?;
            return Ok(Some(Parsed::Route(RouteSample {
                t: r.t,
                group: r.g,
                points: points(&r.p),
            })));
        }
        let (Some(t), Some(step), Some(a), Some(g)) = (l.t, l.s, l.a, l.g) else {
            return Err(self.format(
                "a line that is neither a frame (t, s, a, g), a route nor the end".into(),
            ));
        };
        if a.len() != 6 * self.agents {
            return Err(self.format(format!(
                "a frame with {} agent numbers (the header says {} agents, six numbers each)",
                a.len(),
                self.agents
            )));
        }
        if let Some((k, c)) = a.chunks_exact(6).enumerate().find(|(_, c)| {
            let (x, y) = (num(c[0]), num(c[1]));
            let finite = num(c[2]).is_finite() && num(c[3]).is_finite() && num(c[4]).is_finite();
            !(x.abs() <= MAX_RECORDED && y.abs() <= MAX_RECORDED && finite)
        }) {
            return Err(self.format(format!(
                "agent {k} at t = {t} s has x, y, θ, v, ω = {:?}: positions must be finite and within ±{MAX_RECORDED} m, the rest finite",
                &c[..5]
            )));
        }
        check_frame_numbers(t, step, self.dt, &a, &g, self.groups).map_err(|m| self.format(m))?;
        let agents = a
            .chunks_exact(6)
            .map(|c| {
                let flags = num(c[5]) as u8;
                AgentSample {
                    x: num(c[0]),
                    y: num(c[1]),
                    theta: num(c[2]),
                    v: num(c[3]),
                    omega: num(c[4]),
                    arrived: flags & 1 != 0,
                    outside: flags & 2 != 0,
                }
            })
            .collect();
        let groups = g
            .into_iter()
            .map(|g| GroupSample {
                center: points(&g.c).first().copied().unwrap_or(Vec2::NAN),
                heading: num(g.h),
                nodes: points(&g.n),
                sensor_ends: points(&g.se),
                sensor_blocked: g.sb.iter().map(|&b| b != 0).collect(),
                boundary_kind: g.k,
                boundary: points(&g.b),
                refs: points(&g.r),
                area_ratio: num(g.ar),
            })
            .collect();
        Ok(Some(Parsed::Frame(Frame {
            t,
            step,
            agents,
            groups,
        })))
    }
}

/// Largest coordinate a recording may hold, m (twice the scenario limit:
/// robots stay inside their world).
const MAX_RECORDED: Real = 2.0 * crate::math::MAX_COORD;

/// Latest time a recording may hold, s (the longest time limit a scenario
/// may set).
const MAX_RECORDED_T: Real = 1e6;

/// Whether `v` is a flat list of points (even length), each number null
/// (what the writer writes for NaN) or finite within ±[`MAX_RECORDED`].
fn points_ok(v: &[Option<Real>]) -> bool {
    v.len() % 2 == 0 && v.iter().flatten().all(|x| x.abs() <= MAX_RECORDED)
}

/// Checks a route line: a known group, a time within the run's range and
/// at least two finite points in range (a route runs from the formation to
/// its goal).
fn check_route(r: &RouteLine, groups: usize) -> Result<(), String> {
    if r.g >= groups.max(1) {
        return Err(format!(
            "a route for group {}, but the header has {groups} groups",
            r.g
        ));
    }
    if !(r.t.is_finite() && (0.0..=MAX_RECORDED_T).contains(&r.t)) {
        return Err(format!(
            "a route at t = {} s: times must be in [0, {MAX_RECORDED_T}] s",
            r.t
        ));
    }
    if r.p.len() < 4 || r.p.len() % 2 != 0 || r.p.iter().any(|x| x.is_none()) || !points_ok(&r.p) {
        return Err(format!(
            "a route of {} numbers: a route is at least two points as flat [x,y,x,y,…], finite and within ±{MAX_RECORDED} m",
            r.p.len()
        ));
    }
    Ok(())
}

/// Checks a frame's numbers beyond the agents' positions: its time (in
/// range and the step's, t = s·dt), agent flags (0–3), one state per
/// header group, and every group's points (flat, in range).
fn check_frame_numbers(
    t: Real,
    step: u64,
    dt: Real,
    a: &[Option<Real>],
    g: &[GroupLine],
    groups: usize,
) -> Result<(), String> {
    if !(t.is_finite() && (0.0..=MAX_RECORDED_T).contains(&t)) {
        return Err(format!(
            "a frame at t = {t} s: times must be in [0, {MAX_RECORDED_T}] s"
        ));
    }
    let at = step as Real * dt;
    if (t - at).abs() > 1e-3 + 1e-9 * at {
        return Err(format!(
            "a frame at t = {t} s on step {step}: with dt = {dt} s step {step} is t = {at} s"
        ));
    }
    if let Some((k, f)) = a
        .chunks_exact(6)
        .map(|c| num(c[5]))
        .enumerate()
        .find(|(_, f)| !(f.fract() == 0.0 && (0.0..=3.0).contains(f)))
    {
        return Err(format!(
            "agent {k} at t = {t} s has flags {f}: flags are 0–3 (1 arrived, 2 outside its boundary)"
        ));
    }
    if groups > 0 && g.len() != groups {
        return Err(format!(
            "a frame at t = {t} s with {} group states; the header has {groups} groups",
            g.len()
        ));
    }
    for (k, gl) in g.iter().enumerate() {
        let centre_ok = gl.c.len() == 2 && gl.c.iter().all(|x| x.is_some()) && points_ok(&gl.c);
        let lists_ok = [&gl.n, &gl.se, &gl.b, &gl.r].iter().all(|v| points_ok(v));
        let scalars_ok = [gl.h, gl.ar]
            .iter()
            .flatten()
            .all(|x| x.abs() <= MAX_RECORDED);
        if !(centre_ok && lists_ok && scalars_ok && gl.sb.iter().all(|&b| b <= 1)) {
            return Err(format!(
                "group {k} at t = {t} s: a centre of two finite numbers, point lists as flat [x,y,…] within ±{MAX_RECORDED} m, sensors blocked 0 or 1"
            ));
        }
    }
    Ok(())
}

/// A recording file read in passes: [`open`](Self::open) reads it through
/// once, checking every line and keeping the header, the routes, the frame
/// count and the time span; each [`pass`](FrameSource::pass) reads the
/// frames again. Memory: one frame at a time.
pub struct RecordingFile {
    path: PathBuf,
    header: Recording,
    frames: usize,
    span: Option<(Real, Real)>,
}

impl RecordingFile {
    /// Opens and checks `path`.
    pub fn open(path: &Path) -> Result<Self, RecordingError> {
        let mut r = Self::reader(path)?;
        let mut header = r.header()?;
        let mut frames = 0usize;
        let mut span: Option<(Real, Real)> = None;
        let mut ended = false;
        while let Some(item) = r.next()? {
            if ended {
                return Err(r.format("lines after the closing line".into()));
            }
            match item {
                Parsed::Frame(f) => {
                    if !f.t.is_finite() {
                        return Err(r.format("a frame without a finite time".into()));
                    }
                    if let Some((_, last)) = span
                        && f.t < last
                    {
                        return Err(r.format(format!(
                            "frame at t = {} s after one at t = {last} s: frames must be in time order",
                            f.t
                        )));
                    }
                    span = Some((span.map_or(f.t, |s| s.0), f.t));
                    frames += 1;
                }
                Parsed::Route(rt) => header.routes.push(rt),
                Parsed::End(n) => {
                    if n != frames as u64 {
                        return Err(r.format(format!(
                            "the closing line counts {n} frames, the file holds {frames}"
                        )));
                    }
                    ended = true;
                }
            }
        }
        if !ended {
            return Err(r.format(
                "the recording ends without its closing line (was the run interrupted?)".into(),
            ));
        }
        header
            .routes
            .sort_by(|a, b| a.group.cmp(&b.group).then(a.t.total_cmp(&b.t)));
        Ok(Self {
            path: path.into(),
            header,
            frames,
            span,
        })
    }

    fn reader(path: &Path) -> Result<Reader<io::BufReader<std::fs::File>>, RecordingError> {
        let label = path.display().to_string();
        let f = std::fs::File::open(path).map_err(|e| RecordingError::Io {
            path: label.clone(),
            source: e,
        })?;
        Ok(Reader {
            r: io::BufReader::with_capacity(1 << 16, f),
            path: label,
            line: String::new(),
            lineno: 0,
            agents: 0,
            groups: 0,
            dt: 1.0,
        })
    }

    /// Reads the whole file into memory (for tests and small runs).
    pub fn load(path: &Path) -> Result<Recording, RecordingError> {
        let mut f = Self::open(path)?;
        let mut rec = f.header.clone();
        f.pass(&mut |fr| rec.frames.push(fr))?;
        Ok(rec)
    }
}

impl FrameSource for RecordingFile {
    fn header(&self) -> &Recording {
        &self.header
    }
    fn frame_count(&self) -> usize {
        self.frames
    }
    fn span(&self) -> Option<(Real, Real)> {
        self.span
    }
    fn pass(&mut self, f: &mut dyn FnMut(Frame)) -> Result<(), RecordingError> {
        let mut r = Self::reader(&self.path)?;
        r.header()?;
        while let Some(item) = r.next()? {
            if let Parsed::Frame(fr) = item {
                f(fr);
            }
        }
        Ok(())
    }
}
