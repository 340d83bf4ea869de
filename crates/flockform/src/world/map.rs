//! ROS occupancy-grid maps (`map_server` / `nav2_map_server`): a YAML file
//! naming a PGM or PNG image, read as those servers document it, and the
//! map's occupied cells merged into axis-aligned rectangles so that the
//! polygon [`World`](super::World) senses them exactly to the cell.
//!
//! Semantics (ROS 1 `map_server`, ROS 2 `nav2_map_server`):
//! - Image row 0 is the top of the map (the largest y); the map's cell
//!   (0, 0) is the image's bottom-left pixel, its lower-left corner at
//!   `origin` [x, y] (m), the whole grid rotated by `origin`'s yaw (rad,
//!   counter-clockwise) about that corner.
//! - A pixel's shade is the mean of its colour channels (alpha excluded)
//!   over the image's largest value (255, or a PGM's `maxval`, or 65535
//!   for 16-bit PNG). Its occupancy probability is p = 1 − shade (`negate:
//!   1`: p = shade).
//! - `trinary` (default): p > `occupied_thresh` is occupied, p <
//!   `free_thresh` free, anything else unknown; alpha is ignored.
//! - `scale`: a pixel that is not fully opaque is unknown; otherwise as
//!   trinary, except that a p between the thresholds gets the ROS value
//!   round(99·(p − free)/(occupied − free)). **Our choice:** such a cell is
//!   not known to be free, so it is treated as unknown.
//! - `raw`: the pixel's integer value (the channel mean, `negate` ignored,
//!   as nav2 does) is the occupancy in percent: 0–100 is compared with the
//!   thresholds as p = value/100, anything above 100 (255 in ROS maps) is
//!   unknown.
//! - Unknown cells are obstacles unless the scenario says
//!   `[world] unknown = "free"` ([`UnknownCells`]).
//!
//! YAML keys: `image` (required; relative to the YAML file's folder),
//! `resolution` (required; m per cell, > 0), `origin` (required; [x, y,
//! yaw]), `negate` (0/1 or a boolean; default 0), `occupied_thresh`
//! (default 0.65), `free_thresh` (default 0.25; both in [0, 1] and free <
//! occupied), `mode` (default `trinary`). Other keys are ignored, as the
//! servers do.

use super::Obstacle;
use crate::math::{Aabb, MAX_COORD, Real, Vec2, rotate, v2};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

/// Most cells a map may have (25·10⁶, e.g. 5000 × 5000).
pub const MAX_MAP_CELLS: u64 = 25_000_000;
/// Largest map YAML file read, bytes (1 MiB).
pub const MAX_YAML_BYTES: u64 = 1 << 20;
/// Largest image file read, bytes (256 MiB).
pub const MAX_IMAGE_BYTES: u64 = 256 << 20;

/// What unknown cells are (`[world] unknown`).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum UnknownCells {
    /// Obstacles (default): a robot never enters what was never seen.
    #[default]
    Occupied,
    /// Free space.
    Free,
}

/// How the image's values are read (`mode` in the YAML).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MapMode {
    /// Occupied, free or unknown by the thresholds (default).
    #[default]
    Trinary,
    /// As trinary, with values between the thresholds scaled (unknown for us).
    Scale,
    /// The pixel value is the occupancy in percent.
    Raw,
}

/// A map cell's class.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cell {
    /// Known free.
    Free,
    /// Known occupied.
    Occupied,
    /// Unknown (or, in `scale` mode, between the thresholds).
    Unknown,
}

/// Why a map could not be read: the file, the place in it, what is wrong
/// and how to fix it.
#[derive(Clone, Debug, PartialEq)]
pub struct MapError {
    /// The file at fault (the YAML file or the image).
    pub file: PathBuf,
    /// Where in it: `line 3`, `key \`resolution\``, `byte 17`, … (empty: the whole file).
    pub place: String,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub hint: String,
}

impl fmt::Display for MapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if !self.place.is_empty() {
            write!(f, " ({})", self.place)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for MapError {}

/// The map's YAML settings.
#[derive(Clone, Debug, PartialEq)]
pub struct MapMeta {
    /// The image file, resolved against the YAML file's folder.
    pub image: PathBuf,
    /// Cell side, m.
    pub resolution: Real,
    /// Lower-left corner of the map [x, y] (m) and its yaw (rad).
    pub origin: [Real; 3],
    /// Whether white means occupied.
    pub negate: bool,
    /// Probability above which a cell is occupied, [0, 1].
    pub occupied_thresh: Real,
    /// Probability below which a cell is free, [0, 1].
    pub free_thresh: Real,
    /// How values are read.
    pub mode: MapMode,
}

/// A decoded image: per pixel (row 0 at the top) the channel mean and,
/// when the image has one, the alpha value.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// The largest sample value (255, 65535 or a PGM's maxval).
    pub maxval: u32,
    /// Channel mean of each pixel, row-major from the top-left.
    pub grey: Vec<u32>,
    /// Alpha of each pixel, if the image has an alpha channel.
    pub alpha: Option<Vec<u32>>,
}

/// An occupancy-grid map: its settings and the class and ROS value
/// (−1 unknown, 0–100) of every cell.
#[derive(Clone, Debug, PartialEq)]
pub struct OccupancyMap {
    /// The YAML file it was read from.
    pub yaml: PathBuf,
    /// Its settings.
    pub meta: MapMeta,
    /// Cells across (image width).
    pub width: usize,
    /// Cells up (image height).
    pub height: usize,
    /// ROS value per cell, row-major from the *bottom* row (cell (x, y) at
    /// `y * width + x`): −1 unknown, 0 free … 100 occupied.
    pub values: Vec<i8>,
    /// Class per cell, same layout.
    pub cells: Vec<Cell>,
    /// FNV-1a 64 hash of the YAML file's and the image's bytes as read
    /// ([`file_hash`]); 0 for a map not read from files ([`from_image`](Self::from_image)).
    pub hash: u64,
}

/// Which map a world was built from: its YAML file and the hash of its
/// YAML and image bytes (`fnv1a64:` and 16 hex digits), recorded in a
/// recording's header so that drawing it over a map changed since is told.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct MapStamp {
    /// The map's YAML file, as the scenario named it (made absolute).
    pub file: String,
    /// `fnv1a64:` and the 16 hex digits of [`OccupancyMap::hash`].
    pub hash: String,
}

impl MapStamp {
    /// The stamp of `map`.
    pub fn of(map: &OccupancyMap) -> Self {
        Self {
            file: map.yaml.display().to_string(),
            hash: format!("fnv1a64:{:016x}", map.hash),
        }
    }
}

/// The hash of a map's files: FNV-1a 64 over the YAML file's length (8
/// bytes, little-endian), its bytes and the image's bytes.
pub fn file_hash(yaml_bytes: &[u8], image_bytes: &[u8]) -> u64 {
    let mut h = crate::math::Fnv1a::default();
    h.write(&(yaml_bytes.len() as u64).to_le_bytes());
    h.write(yaml_bytes);
    h.write(image_bytes);
    h.0
}

impl OccupancyMap {
    /// Reads a map YAML file and the image it names.
    pub fn load(yaml: &Path) -> Result<Self, MapError> {
        let yaml_bytes = read_bytes(yaml, MAX_YAML_BYTES, "map YAML file")?;
        let meta = meta_from(yaml, &yaml_bytes)?;
        let image_bytes = read_bytes(&meta.image, MAX_IMAGE_BYTES, "map image")?;
        let image = image_from(&meta.image, &image_bytes)?;
        let mut map = Self::from_image(yaml, meta, &image)?;
        map.hash = file_hash(&yaml_bytes, &image_bytes);
        Ok(map)
    }

    /// Classifies a decoded image's pixels with `meta`'s rules. `yaml`
    /// names the map in messages.
    pub fn from_image(yaml: &Path, meta: MapMeta, img: &Image) -> Result<Self, MapError> {
        let (w, h) = (img.width, img.height);
        let n = w.saturating_mul(h);
        if n == 0
            || n as u64 > MAX_MAP_CELLS
            || img.grey.len() != n
            || img.alpha.as_ref().is_some_and(|a| a.len() != n)
        {
            return Err(MapError {
                file: meta.image.clone(),
                place: String::new(),
                message: format!(
                    "a {w} × {h} image with {} values is empty, inconsistent or over the limit of {MAX_MAP_CELLS} cells",
                    img.grey.len()
                ),
                hint: "give an image of 1 to 25·10⁶ pixels, one value per pixel".into(),
            });
        }
        let res = meta.resolution;
        let ext = [w as Real * res, h as Real * res];
        let far = [0.0, 1.0]
            .iter()
            .flat_map(|&a| [0.0, 1.0].map(|b| v2(a * ext[0], b * ext[1])))
            .map(|q| v2(meta.origin[0], meta.origin[1]) + rotate(q, meta.origin[2]))
            .any(|p| p.x.abs() > MAX_COORD || p.y.abs() > MAX_COORD);
        if far {
            return Err(MapError {
                file: yaml.into(),
                place: "keys `origin`, `resolution`".into(),
                message: format!(
                    "the map ({w} × {h} cells of {res} m at [{}, {}]) reaches beyond ±{MAX_COORD:e} m",
                    meta.origin[0], meta.origin[1]
                ),
                hint: "check the resolution (metres per cell) and the origin (metres)".into(),
            });
        }
        let max = img.maxval.max(1) as Real;
        let mut values = vec![0i8; w * h];
        let mut cells = vec![Cell::Unknown; w * h];
        for row in 0..h {
            let y = h - 1 - row;
            for x in 0..w {
                let i = row * w + x;
                let g = img.grey[i];
                let opaque = img.alpha.as_ref().is_none_or(|a| a[i] >= img.maxval);
                let (value, cell) = classify(&meta, g, max, opaque);
                values[y * w + x] = value;
                cells[y * w + x] = cell;
            }
        }
        Ok(Self {
            yaml: yaml.into(),
            meta,
            width: w,
            height: h,
            values,
            cells,
            hash: 0,
        })
    }

    /// The class of cell (x, y) (x rightwards, y upwards from the bottom row).
    pub fn cell(&self, x: usize, y: usize) -> Cell {
        self.cells[y * self.width + x]
    }

    /// The ROS value of cell (x, y): −1 unknown, 0 free … 100 occupied.
    pub fn value(&self, x: usize, y: usize) -> i8 {
        self.values[y * self.width + x]
    }

    /// Whether cell (x, y) is an obstacle, unknown cells as `unknown` says.
    pub fn blocked(&self, x: usize, y: usize, unknown: UnknownCells) -> bool {
        match self.cell(x, y) {
            Cell::Occupied => true,
            Cell::Free => false,
            Cell::Unknown => unknown == UnknownCells::Occupied,
        }
    }

    /// A point given in the map's own frame (m from the lower-left corner,
    /// along the rows and columns) in world coordinates.
    pub fn to_world(&self, local: Vec2) -> Vec2 {
        let o = self.meta.origin;
        v2(o[0], o[1]) + rotate(local, o[2])
    }

    /// The centre of cell (x, y), m.
    pub fn cell_center(&self, x: usize, y: usize) -> Vec2 {
        self.to_world(v2(x as Real + 0.5, y as Real + 0.5) * self.meta.resolution)
    }

    /// The centre of the image pixel at `col`, `row` (row 0 at the top), m.
    pub fn pixel_center(&self, col: usize, row: usize) -> Vec2 {
        self.cell_center(col, self.height - 1 - row)
    }

    /// The cell holding world point `p`, if it lies on the map.
    pub fn cell_of(&self, p: Vec2) -> Option<(usize, usize)> {
        let o = self.meta.origin;
        let q = rotate(p - v2(o[0], o[1]), -o[2]) / self.meta.resolution;
        let (x, y) = (q.x.floor(), q.y.floor());
        (x >= 0.0 && y >= 0.0 && x < self.width as Real && y < self.height as Real)
            .then_some((x as usize, y as usize))
    }

    /// The map's four corners (lower-left, lower-right, upper-right,
    /// upper-left in its own frame), m.
    pub fn corners(&self) -> [Vec2; 4] {
        let (wx, hy) = (
            self.width as Real * self.meta.resolution,
            self.height as Real * self.meta.resolution,
        );
        [v2(0.0, 0.0), v2(wx, 0.0), v2(wx, hy), v2(0.0, hy)].map(|q| self.to_world(q))
    }

    /// The world-axis box around the map, m (the world's boundary on a map).
    pub fn extent(&self) -> Aabb {
        let c = self.corners();
        c[1..]
            .iter()
            .fold(Aabb::from_corners(c[0], c[0]), |b, &p| b.include(p))
    }

    /// The blocked cells merged into maximal vertical stacks of equal row
    /// runs, as `[x0, x1, y0, y1]` cell ranges (ends exclusive), in a
    /// deterministic order.
    pub fn blocked_rects(&self, unknown: UnknownCells) -> Vec<[usize; 4]> {
        self.rects_where(|x, y| self.blocked(x, y, unknown))
    }

    /// The cells (x, y) for which `pick` holds merged as
    /// [`Self::blocked_rects`] merges blocked ones.
    pub fn rects_where(&self, pick: impl Fn(usize, usize) -> bool) -> Vec<[usize; 4]> {
        let mut out = Vec::new();
        // Open stacks: (x0, x1, first row), sorted by x0.
        let mut open: Vec<(usize, usize, usize)> = Vec::new();
        let mut next: Vec<(usize, usize, usize)> = Vec::new();
        for y in 0..=self.height {
            next.clear();
            let mut runs = Vec::new();
            if y < self.height {
                let mut x = 0;
                while x < self.width {
                    if pick(x, y) {
                        let x0 = x;
                        while x < self.width && pick(x, y) {
                            x += 1;
                        }
                        runs.push((x0, x));
                    } else {
                        x += 1;
                    }
                }
            }
            let mut k = 0;
            for &(x0, x1, y0) in &open {
                while k < runs.len() && runs[k].0 < x0 {
                    next.push((runs[k].0, runs[k].1, y));
                    k += 1;
                }
                if k < runs.len() && runs[k] == (x0, x1) {
                    next.push((x0, x1, y0));
                    k += 1;
                } else {
                    out.push([x0, x1, y0, y]);
                }
            }
            for &(x0, x1) in &runs[k..] {
                next.push((x0, x1, y));
            }
            std::mem::swap(&mut open, &mut next);
        }
        out.sort_unstable_by_key(|r| (r[2], r[0]));
        out
    }

    /// The blocked cells as solid polygons (merged rectangles, see
    /// [`Self::blocked_rects`]), plus, for a rotated map, the four
    /// triangles between the map and its world-axis [`Self::extent`], so
    /// that nothing outside the map is free.
    pub fn obstacles(&self, unknown: UnknownCells) -> Vec<Obstacle> {
        let r = self.meta.resolution;
        let mut out: Vec<Obstacle> = self
            .blocked_rects(unknown)
            .into_iter()
            .map(|[x0, x1, y0, y1]| {
                let (x0, x1, y0, y1) = (x0 as Real, x1 as Real, y0 as Real, y1 as Real);
                Obstacle::Polygon(
                    [v2(x0, y0), v2(x1, y0), v2(x1, y1), v2(x0, y1)]
                        .map(|q| self.to_world(q * r))
                        .to_vec(),
                )
            })
            .collect();
        {
            let c = self.corners();
            let b = self.extent();
            let box_c = [b.min, v2(b.max.x, b.min.y), b.max, v2(b.min.x, b.max.y)];
            for i in 0..4 {
                let (p, q) = (c[i], c[(i + 1) % 4]);
                // The box corner beyond the edge p→q (on its right side).
                let n = v2(q.y - p.y, p.x - q.x);
                let m = (p + q) * 0.5;
                if let Some(&k) = box_c
                    .iter()
                    .max_by(|a, b| (**a - m).dot(n).total_cmp(&(**b - m).dot(n)))
                    && (k - m).dot(n) > 1e-9
                {
                    out.push(Obstacle::Polygon(vec![p, k, q]));
                }
            }
        }
        out
    }
}

/// The ROS value and class of one pixel.
fn classify(meta: &MapMeta, grey: u32, max: Real, opaque: bool) -> (i8, Cell) {
    let (occ_t, free_t) = (meta.occupied_thresh, meta.free_thresh);
    if meta.mode == MapMode::Raw {
        if grey > 100 {
            return (-1, Cell::Unknown);
        }
        let p = grey as Real / 100.0;
        let cell = if p > occ_t {
            Cell::Occupied
        } else if p < free_t {
            Cell::Free
        } else {
            Cell::Unknown
        };
        return (grey as i8, cell);
    }
    if meta.mode == MapMode::Scale && !opaque {
        return (-1, Cell::Unknown);
    }
    let shade = grey as Real / max;
    let p = if meta.negate { shade } else { 1.0 - shade };
    if p > occ_t {
        (100, Cell::Occupied)
    } else if p < free_t {
        (0, Cell::Free)
    } else if meta.mode == MapMode::Trinary {
        (-1, Cell::Unknown)
    } else {
        let v = (99.0 * (p - free_t) / (occ_t - free_t)).round();
        (v.clamp(0.0, 99.0) as i8, Cell::Unknown)
    }
}

/// Reads a file of at most `limit` bytes, refusing folders and special
/// files with a message that says so.
fn read_bytes(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, MapError> {
    use std::io::Read;
    let err = |message: String, hint: &str| MapError {
        file: path.into(),
        place: String::new(),
        message,
        hint: hint.into(),
    };
    let check = "check the path (an image is looked for relative to the map's YAML file)";
    let meta = std::fs::metadata(path).map_err(|e| {
        let m = match e.kind() {
            std::io::ErrorKind::NotFound => format!("no such {what}"),
            std::io::ErrorKind::PermissionDenied => {
                format!("cannot read the {what}: permission denied")
            }
            _ => format!("cannot read the {what}: {e}"),
        };
        err(m, check)
    })?;
    if meta.is_dir() {
        return Err(err(
            format!("the {what} is a folder, not a file"),
            "name a file",
        ));
    }
    if !meta.is_file() {
        return Err(err(
            format!("the {what} is not a regular file (a device, FIFO or socket)"),
            "name a file",
        ));
    }
    let too_big = || {
        err(
            format!("the {what} is larger than the {} MiB limit", limit >> 20),
            "use a smaller map (crop it or coarsen its resolution)",
        )
    };
    if meta.len() > limit {
        return Err(too_big());
    }
    let mut buf = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(limit + 1).read_to_end(&mut buf))
        .map_err(|e| err(format!("cannot read the {what}: {e}"), check))?;
    if buf.len() as u64 > limit {
        return Err(too_big());
    }
    Ok(buf)
}

/// The 1-based line where `key:` is written at the start of a line, for messages.
fn key_line(text: &str, key: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            l.trim_start()
                .strip_prefix(key)
                .is_some_and(|r| r.trim_start().starts_with(':'))
        })
        .map(|i| i + 1)
}

/// Deepest nesting of brackets (or indentation levels) a map YAML file
/// may have: a map_server file nests one level (`origin: [x, y, yaw]`);
/// the bound keeps parsing linear in the file's size.
const MAX_YAML_DEPTH: usize = 32;

/// The first line that reads as TOML (`key = value` or a `[table]`
/// header), which a map_server YAML file never has.
fn toml_like_line(text: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            let l = l.trim();
            let header = l.starts_with('[')
                && l.ends_with(']')
                && l[1..l.len() - 1]
                    .trim_matches(['[', ']'])
                    .chars()
                    .all(|c| c.is_alphanumeric() || "_.-".contains(c))
                && l.len() > 2;
            let assign = l.split_once('=').is_some_and(|(k, _)| {
                let k = k.trim();
                !k.is_empty()
                    && !l.contains(':')
                    && k.chars()
                        .all(|c| c.is_alphanumeric() || "_.-\"".contains(c))
            });
            header || assign
        })
        .map(|i| i + 1)
}

/// The first line where brackets nest (or indentation steps in) more than
/// [`MAX_YAML_DEPTH`] levels, and how deep; quoted text and comments
/// ignored.
fn too_deep(text: &str) -> Option<(usize, usize)> {
    let mut depth = 0usize;
    let mut indents: Vec<usize> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let indent = line.len() - line.trim_start_matches(' ').len();
        if !line.trim().is_empty() && !line.trim_start().starts_with('#') && depth == 0 {
            while indents.last().is_some_and(|&d| d >= indent) {
                indents.pop();
            }
            indents.push(indent);
            if indents.len() > MAX_YAML_DEPTH {
                return Some((i + 1, indents.len()));
            }
        }
        let mut quote: Option<char> = None;
        for c in line.chars() {
            match (quote, c) {
                (Some(q), c) if c == q => quote = None,
                (Some(_), _) => {}
                (None, '"' | '\'') => quote = Some(c),
                (None, '#') => break,
                (None, '[' | '{') => {
                    depth += 1;
                    if depth > MAX_YAML_DEPTH {
                        return Some((i + 1, depth));
                    }
                }
                (None, ']' | '}') => depth = depth.saturating_sub(1),
                _ => {}
            }
        }
    }
    None
}

/// The line and name of the first top-level key written twice, and the
/// line of its first writing.
fn duplicate_key_line(text: &str) -> Option<(usize, String, usize)> {
    let mut seen = std::collections::BTreeMap::new();
    for (i, line) in text.lines().enumerate() {
        if line.starts_with([' ', '\t', '#', '-']) {
            continue;
        }
        if let Some((k, _)) = line.split_once(':') {
            let k = k.trim().trim_matches(['"', '\'']).to_string();
            if k.is_empty() {
                continue;
            }
            if let Some(&first) = seen.get(&k) {
                return Some((i + 1, k, first));
            }
            seen.insert(k, i + 1);
        }
    }
    None
}

/// Reads and checks a map YAML file (not its image).
pub fn read_meta(yaml: &Path) -> Result<MapMeta, MapError> {
    meta_from(yaml, &read_bytes(yaml, MAX_YAML_BYTES, "map YAML file")?)
}

/// Checks the bytes of the map YAML file `yaml`.
fn meta_from(yaml: &Path, bytes: &[u8]) -> Result<MapMeta, MapError> {
    let bytes = bytes.to_vec();
    let err = |place: String, message: String, hint: &str| MapError {
        file: yaml.into(),
        place,
        message,
        hint: hint.into(),
    };
    let example = "a map_server YAML file looks like `image: map.pgm`, `resolution: 0.05`, `origin: [0.0, 0.0, 0.0]`, `negate: 0`, `occupied_thresh: 0.65`, `free_thresh: 0.25`";
    let text = String::from_utf8(bytes).map_err(|_| {
        err(
            String::new(),
            "is not UTF-8 text (is it the image rather than the YAML file?)".into(),
            example,
        )
    })?;
    // A byte-order mark is not part of the text (ROS's parser skips it).
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text).to_string();
    if let Some(line) = toml_like_line(&text) {
        return Err(err(
            format!("line {line}"),
            "looks like a TOML file (a scenario?), not a map_server YAML file".into(),
            "give --map (or `world.map`) the map's YAML file, which names its image; run a scenario file as `flockform run FILE.toml`",
        ));
    }
    if let Some((line, depth)) = too_deep(&text) {
        return Err(err(
            format!("line {line}"),
            format!("nests brackets or indentation {depth} levels deep (at most {MAX_YAML_DEPTH})"),
            example,
        ));
    }
    let doc: serde_norway::Value = serde_norway::from_str(&text).map_err(|e| {
        let message = e.to_string();
        match duplicate_key_line(&text) {
            Some((line, key, first)) if message.contains("duplicate") => err(
                format!("line {line}, key `{key}`"),
                format!("`{key}` is written twice (first on line {first})"),
                "keep one of the two lines",
            ),
            _ => err(
                e.location().map_or(String::new(), |l| {
                    format!("line {}, column {}", l.line(), l.column())
                }),
                format!("is not valid YAML: {message}"),
                example,
            ),
        }
    })?;
    let serde_norway::Value::Mapping(map) = doc else {
        return Err(err(
            String::new(),
            "is not a YAML mapping of keys to values".into(),
            example,
        ));
    };
    let place = |key: &str| match key_line(&text, key) {
        Some(l) => format!("line {l}, key `{key}`"),
        None => format!("key `{key}`"),
    };
    let get = |key: &str| map.get(serde_norway::Value::String(key.into()));
    let missing = |key: &str, what: &str| {
        err(
            String::new(),
            format!("has no `{key}`"),
            &format!("add `{key}: {what}`; {example}"),
        )
    };
    let number = |key: &str, default: Option<Real>| -> Result<Real, MapError> {
        match get(key) {
            None | Some(serde_norway::Value::Null) => default.ok_or_else(|| missing(key, "NUMBER")),
            Some(v) => v.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                err(
                    place(key),
                    format!("`{key}` must be a finite number, got {}", show(v)),
                    "write a plain number such as 0.05",
                )
            }),
        }
    };
    let image = match get("image") {
        Some(serde_norway::Value::String(s)) if !s.trim().is_empty() => s.clone(),
        None | Some(serde_norway::Value::Null) => return Err(missing("image", "FILE.pgm")),
        Some(v) => {
            return Err(err(
                place("image"),
                format!("`image` must be a file name, got {}", show(v)),
                "write the image's file name, e.g. `image: map.pgm`",
            ));
        }
    };
    let resolution = number("resolution", None)?;
    if resolution <= 0.0 || resolution > 1e3 {
        return Err(err(
            place("resolution"),
            format!("`resolution` {resolution} is out of range"),
            "give the cell side in metres per cell, in (0, 1000] (ROS maps are often 0.05)",
        ));
    }
    let origin = match get("origin") {
        None | Some(serde_norway::Value::Null) => {
            return Err(missing("origin", "[X, Y, YAW]"));
        }
        Some(serde_norway::Value::Sequence(s))
            if s.len() == 3 && s.iter().all(|v| v.as_f64().is_some_and(|x| x.is_finite())) =>
        {
            [0, 1, 2].map(|i| s[i].as_f64().unwrap_or(0.0))
        }
        Some(serde_norway::Value::Sequence(s))
            if s.len() == 3 && s.iter().all(|v| v.as_f64().is_some()) =>
        {
            return Err(err(
                place("origin"),
                format!(
                    "`origin` [x, y, yaw] must be finite numbers, got {}",
                    show(&serde_norway::Value::Sequence(s.clone()))
                ),
                "write the map's lower-left corner in metres and its yaw in radians, not .nan or .inf, e.g. `origin: [-10.0, -5.0, 0.0]`",
            ));
        }
        Some(v) => {
            return Err(err(
                place("origin"),
                format!(
                    "`origin` must be three numbers [x, y, yaw], got {}",
                    show(v)
                ),
                "write the map's lower-left corner in metres and its yaw in radians, e.g. `origin: [-10.0, -5.0, 0.0]`",
            ));
        }
    };
    let negate = match get("negate") {
        None | Some(serde_norway::Value::Null) => false,
        Some(serde_norway::Value::Bool(b)) => *b,
        Some(v) if v.as_f64() == Some(0.0) => false,
        Some(v) if v.as_f64() == Some(1.0) => true,
        Some(v) => {
            return Err(err(
                place("negate"),
                format!("`negate` must be 0 or 1, got {}", show(v)),
                "write `negate: 0` (black is occupied) or `negate: 1` (white is occupied)",
            ));
        }
    };
    let occupied_thresh = number("occupied_thresh", Some(0.65))?;
    let free_thresh = number("free_thresh", Some(0.25))?;
    for (k, t) in [
        ("occupied_thresh", occupied_thresh),
        ("free_thresh", free_thresh),
    ] {
        if !(0.0..=1.0).contains(&t) {
            return Err(err(
                place(k),
                format!("`{k}` {t} is outside [0, 1]"),
                "thresholds are probabilities: give a number in [0, 1] (ROS defaults: occupied 0.65, free 0.25)",
            ));
        }
    }
    if free_thresh >= occupied_thresh {
        return Err(err(
            place("free_thresh"),
            format!("`free_thresh` {free_thresh} is not below `occupied_thresh` {occupied_thresh}"),
            "make free_thresh < occupied_thresh (ROS defaults: 0.25 and 0.65)",
        ));
    }
    let mode = match get("mode") {
        None | Some(serde_norway::Value::Null) => MapMode::Trinary,
        Some(serde_norway::Value::String(s)) if s == "trinary" => MapMode::Trinary,
        Some(serde_norway::Value::String(s)) if s == "scale" => MapMode::Scale,
        Some(serde_norway::Value::String(s)) if s == "raw" => MapMode::Raw,
        Some(v) => {
            return Err(err(
                place("mode"),
                format!("unknown `mode` {}", show(v)),
                "use trinary (default), scale or raw",
            ));
        }
    };
    let dir = yaml.parent().unwrap_or(Path::new(""));
    Ok(MapMeta {
        image: dir.join(image.trim()),
        resolution,
        origin,
        negate,
        occupied_thresh,
        free_thresh,
        mode,
    })
}

/// A YAML value as it would be written, for messages.
fn show(v: &serde_norway::Value) -> String {
    let s = serde_norway::to_string(v).unwrap_or_default();
    let s = s.trim();
    if s.chars().count() > 60 {
        format!("`{}…`", s.chars().take(60).collect::<String>())
    } else {
        format!("`{s}`")
    }
}

/// Reads a PGM (P2 or P5, 8 or 16 bit) or PNG image, by its first bytes.
pub fn read_image(path: &Path) -> Result<Image, MapError> {
    image_from(path, &read_bytes(path, MAX_IMAGE_BYTES, "map image")?)
}

/// Decodes the bytes of the image file `path`.
fn image_from(path: &Path, bytes: &[u8]) -> Result<Image, MapError> {
    if bytes.starts_with(b"P2") || bytes.starts_with(b"P5") {
        parse_pgm(bytes).map_err(|(place, message, hint)| MapError {
            file: path.into(),
            place,
            message,
            hint,
        })
    } else if bytes.starts_with(b"\x89PNG") {
        decode_png(bytes).map_err(|e| MapError {
            file: path.into(),
            place: e.place,
            message: e.message,
            hint: e.hint,
        })
    } else {
        Err(MapError {
            file: path.into(),
            place: String::new(),
            message: "is neither a PGM (P2, P5) nor a PNG image".into(),
            hint: "convert the map to PGM or PNG (e.g. `convert map.bmp map.pgm`)".into(),
        })
    }
}

/// A PGM problem: place, message, hint.
type PgmError = (String, String, String);

/// Parses a PGM image (P2 ASCII or P5 binary, maxval 1–65535, `#` comments
/// in the header).
pub fn parse_pgm(b: &[u8]) -> Result<Image, PgmError> {
    let line_of = |pos: usize| {
        b[..pos.min(b.len())]
            .iter()
            .filter(|&&c| c == b'\n')
            .count()
            + 1
    };
    let mut pos = 2;
    let token = |pos: &mut usize| -> Option<(usize, &[u8])> {
        loop {
            while *pos < b.len() && b[*pos].is_ascii_whitespace() {
                *pos += 1;
            }
            if *pos < b.len() && b[*pos] == b'#' {
                while *pos < b.len() && b[*pos] != b'\n' {
                    *pos += 1;
                }
                continue;
            }
            break;
        }
        let start = *pos;
        while *pos < b.len() && !b[*pos].is_ascii_whitespace() && b[*pos] != b'#' {
            *pos += 1;
        }
        (start < *pos).then(|| (start, &b[start..*pos]))
    };
    let header = |name: &str, pos: &mut usize, lo: u64, hi: u64| -> Result<u64, PgmError> {
        let Some((at, t)) = token(pos) else {
            return Err((
                "header".into(),
                format!("the header ends before the {name}"),
                "the file is cut short: write `P5 WIDTH HEIGHT MAXVAL` then the pixels".into(),
            ));
        };
        let s = String::from_utf8_lossy(t);
        match s.parse::<u64>() {
            Ok(v) if (lo..=hi).contains(&v) => Ok(v),
            Ok(v) => Err((
                format!("line {}", line_of(at)),
                format!("the {name} {v} is out of range"),
                format!("give a {name} in {lo}–{hi}"),
            )),
            Err(_) => Err((
                format!("line {}", line_of(at)),
                format!(
                    "bad token `{}` where the {name} should be",
                    s.escape_debug()
                ),
                "the header is `P2` or `P5`, width, height and maxval as whole numbers".into(),
            )),
        }
    };
    let w = header("width", &mut pos, 1, MAX_MAP_CELLS)?;
    let h = header("height", &mut pos, 1, MAX_MAP_CELLS)?;
    if w * h > MAX_MAP_CELLS {
        return Err((
            "header".into(),
            format!(
                "{w} × {h} = {} cells is over the limit of {MAX_MAP_CELLS}",
                w * h
            ),
            TOO_MANY_CELLS_HINT.into(),
        ));
    }
    let maxval = header("maxval", &mut pos, 1, 65535)? as u32;
    let n = (w * h) as usize;
    let mut grey = Vec::with_capacity(n);
    let over = |v: u32, at: String| {
        (
            at,
            format!("pixel value {v} is above the maxval {maxval}"),
            "fix the header's maxval or the pixel".to_string(),
        )
    };
    if b[1] == b'5' {
        // One whitespace byte ends the header.
        if pos >= b.len() || !b[pos].is_ascii_whitespace() {
            return Err((
                "header".into(),
                "no pixel data after the header".into(),
                "the file is cut short: it needs WIDTH × HEIGHT pixels".into(),
            ));
        }
        let data = &b[pos + 1..];
        let bpp = if maxval < 256 { 1 } else { 2 };
        let need = n * bpp;
        if data.len() < need {
            return Err((
                "pixels".into(),
                format!(
                    "truncated: {w} × {h} pixels need {need} bytes, the file has {}",
                    data.len()
                ),
                "the file is cut short or its header's width/height is wrong; save the map again"
                    .into(),
            ));
        }
        if data.len() > need {
            return Err((
                format!("byte {}", pos + 1 + need),
                format!("{} bytes follow the {w} × {h} pixels", data.len() - need),
                "the header's width or height is wrong for this file; save the map again".into(),
            ));
        }
        for i in 0..n {
            let v = if bpp == 1 {
                data[i] as u32
            } else {
                u16::from_be_bytes([data[2 * i], data[2 * i + 1]]) as u32
            };
            if v > maxval {
                return Err(over(v, format!("pixel {i}")));
            }
            grey.push(v);
        }
    } else {
        while let Some((at, t)) = token(&mut pos) {
            let v = std::str::from_utf8(t)
                .ok()
                .and_then(|s| s.parse::<u32>().ok())
                .ok_or_else(|| {
                    (
                        format!("line {}", line_of(at)),
                        format!(
                            "bad token `{}` where a pixel value should be",
                            String::from_utf8_lossy(t).escape_debug()
                        ),
                        "P2 pixels are whole numbers 0–maxval separated by spaces".to_string(),
                    )
                })?;
            if v > maxval {
                return Err(over(v, format!("line {}", line_of(at))));
            }
            if grey.len() == n {
                return Err((
                    format!("line {}", line_of(at)),
                    format!("more than {w} × {h} pixel values"),
                    "the header's width or height is wrong for this file".into(),
                ));
            }
            grey.push(v);
        }
        if grey.len() < n {
            return Err((
                "pixels".into(),
                format!("truncated: {w} × {h} pixels expected, {} found", grey.len()),
                "the file is cut short or its header's width/height is wrong".into(),
            ));
        }
    }
    Ok(Image {
        width: w as usize,
        height: h as usize,
        maxval,
        grey,
        alpha: None,
    })
}

/// Why a PNG cannot be a map image: where (`pixel (x, y)`, or empty for
/// the whole image), what, and how to fix it.
#[derive(Clone, Debug, PartialEq)]
pub struct PngError {
    /// Where in the image (empty: the whole image).
    pub place: String,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub hint: String,
}

impl PngError {
    /// A whole-image problem with the hint to save it again.
    fn resave(message: String) -> Self {
        Self {
            place: String::new(),
            message,
            hint: "save the map again as an 8- or 16-bit greyscale PNG or a PGM".into(),
        }
    }
}

/// The hint for an image over [`MAX_MAP_CELLS`]: only fewer cells help.
pub const TOO_MANY_CELLS_HINT: &str = "crop the map to the area used, or downsample it (e.g. halve the image's width and height and double `resolution` in the YAML) to a coarser resolution";

/// A PNG decoder with the map limits and the given transformations.
fn png_reader(
    bytes: &[u8],
    transformations: png::Transformations,
) -> Result<png::Reader<std::io::Cursor<&[u8]>>, PngError> {
    let mut dec = png::Decoder::new_with_limits(
        std::io::Cursor::new(bytes),
        png::Limits {
            bytes: (MAX_MAP_CELLS as usize) * 8,
        },
    );
    dec.set_transformations(transformations);
    let reader = dec
        .read_info()
        .map_err(|e| PngError::resave(format!("is not a readable PNG: {e}")))?;
    let (w, h) = (reader.info().width as u64, reader.info().height as u64);
    if w * h > MAX_MAP_CELLS {
        return Err(PngError {
            place: String::new(),
            message: format!(
                "{w} × {h} = {} cells is over the limit of {MAX_MAP_CELLS} cells",
                w * h
            ),
            hint: TOO_MANY_CELLS_HINT.into(),
        });
    }
    Ok(reader)
}

/// The image's first frame: its bytes and layout.
fn decode_frame(
    reader: &mut png::Reader<std::io::Cursor<&[u8]>>,
) -> Result<(Vec<u8>, png::OutputInfo), PngError> {
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| PngError::resave("the PNG is too large to decode".into()))?;
    let mut buf = vec![0u8; size];
    let frame = reader.next_frame(&mut buf).map_err(|e| {
        PngError::resave(format!("is not a readable PNG (truncated or corrupt): {e}"))
    })?;
    Ok((buf, frame))
}

/// For a palette PNG, the first pixel (row-major from the top left) whose
/// index lies beyond the palette, as an error naming it: a decoder would
/// read it as black, an occupied cell the user never drew.
fn check_palette_indices(bytes: &[u8]) -> Result<(), PngError> {
    let mut reader = png_reader(bytes, png::Transformations::IDENTITY)?;
    let info = reader.info();
    if info.color_type != png::ColorType::Indexed {
        return Ok(());
    }
    let (entries, w) = (
        info.palette.as_ref().map_or(0, |p| p.len() / 3),
        info.width as usize,
    );
    let (buf, frame) = decode_frame(&mut reader)?;
    let depth = frame.bit_depth as usize;
    let per_byte = 8 / depth.clamp(1, 8);
    let mask = ((1u16 << depth.min(8)) - 1) as u8;
    for (y, row) in buf
        .chunks(frame.line_size)
        .take(frame.height as usize)
        .enumerate()
    {
        for x in 0..w {
            let byte = row[x / per_byte];
            let shift = 8 - depth.min(8) * (x % per_byte + 1);
            let index = ((byte >> shift) & mask) as usize;
            if index >= entries {
                return Err(PngError {
                    place: format!("pixel x {x}, y {y}, counted from the top left"),
                    message: format!(
                        "has palette index {index}, but the palette has {entries} colours (0–{})",
                        entries.saturating_sub(1)
                    ),
                    hint: "give the palette a colour for every index the image uses, or save the map again as an 8- or 16-bit greyscale PNG or a PGM".into(),
                });
            }
        }
    }
    Ok(())
}

/// Decodes a PNG (any colour type and depth: palettes and low depths
/// expanded; colour channels averaged to grey like map_server). A palette
/// index beyond the palette, or more than [`MAX_MAP_CELLS`] cells, is an
/// error.
pub fn decode_png(bytes: &[u8]) -> Result<Image, PngError> {
    check_palette_indices(bytes)?;
    let mut reader = png_reader(bytes, png::Transformations::EXPAND)?;
    let (w, h) = (reader.info().width as u64, reader.info().height as u64);
    let (buf, frame) = decode_frame(&mut reader)?;
    let (ct, depth) = (frame.color_type, frame.bit_depth);
    let channels = ct.samples();
    let sixteen = depth == png::BitDepth::Sixteen;
    let maxval = if sixteen { 65535 } else { 255 };
    let sample = |i: usize| -> u32 {
        if sixteen {
            u16::from_be_bytes([buf[2 * i], buf[2 * i + 1]]) as u32
        } else {
            buf[i] as u32
        }
    };
    let has_alpha = matches!(ct, png::ColorType::GrayscaleAlpha | png::ColorType::Rgba);
    let colour = if has_alpha { channels - 1 } else { channels };
    let n = (w * h) as usize;
    let stride = frame.line_size / if sixteen { 2 } else { 1 };
    let mut grey = Vec::with_capacity(n);
    let mut alpha = has_alpha.then(|| Vec::with_capacity(n));
    for row in 0..h as usize {
        for x in 0..w as usize {
            let base = row * stride + x * channels;
            let sum: u32 = (0..colour).map(|c| sample(base + c)).sum();
            grey.push(sum / colour as u32);
            if let Some(a) = &mut alpha {
                a.push(sample(base + colour));
            }
        }
    }
    Ok(Image {
        width: w as usize,
        height: h as usize,
        maxval,
        grey,
        alpha,
    })
}
