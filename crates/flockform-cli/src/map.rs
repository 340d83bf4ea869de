//! `map`: what a ROS occupancy-grid map holds (extent, resolution, free,
//! occupied and unknown shares, the largest free region, two far-apart
//! points a formation fits at) and a picture of it with a metre grid; and
//! `validate MAP.yaml`, which describes the map instead of reading it as a
//! scenario.

use crate::BadInput;
use flockform::math::{Real, Vec2};
use flockform::render::{MapMark, map_picture};
use flockform::scenario::{Overrides, Scenario, Source};
use flockform::world::census::MapCensus;
use flockform::world::map::{OccupancyMap, UnknownCells};
use std::path::{Path, PathBuf};

/// Whether `arg` names a map YAML file rather than a scenario (by its
/// extension: `.yaml` or `.yml`).
pub fn is_map_yaml(arg: &str) -> bool {
    Path::new(arg)
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("yaml") || e.eq_ignore_ascii_case("yml"))
}

/// Parses `--unknown`.
pub fn parse_unknown(s: &str) -> Result<UnknownCells, String> {
    match s {
        "occupied" => Ok(UnknownCells::Occupied),
        "free" => Ok(UnknownCells::Free),
        _ => Err(format!(
            "`{s}` is not a way to read unknown cells: use `occupied` (the default) or `free`"
        )),
    }
}

/// Reads the map, every problem bad input naming the file and the fix.
fn load(yaml: &str) -> anyhow::Result<OccupancyMap> {
    OccupancyMap::load(Path::new(yaml))
        .map_err(|e| BadInput(format!("{e}\n  hint: {}", e.hint)).into())
}

/// What `map` found: the map, its census and the suggested pair.
struct Described {
    map: OccupancyMap,
    census: MapCensus,
    /// Clearance a formation of `agents` needs, m, and the two points.
    need: Real,
    pair: Option<(Vec2, Vec2)>,
}

/// Describes `yaml` on stdout; `agents` sizes the formation whose
/// clearance the suggested start and goal keep.
fn describe(yaml: &str, unknown: UnknownCells, agents: usize) -> anyhow::Result<Described> {
    let map = load(yaml)?;
    let census = map.census(unknown);
    let ext = map.extent();
    let m = &map.meta;
    let cells = (map.width * map.height) as Real;
    let pct = |n: usize| 100.0 * n as Real / cells;
    say!(
        "{yaml}: {} x {} cells of {} m, origin [{}, {}] yaw {:.1}°",
        map.width,
        map.height,
        m.resolution,
        m.origin[0],
        m.origin[1],
        m.origin[2].to_degrees()
    );
    say!(
        "  extent: x [{:.2}, {:.2}] m, y [{:.2}, {:.2}] m ({:.2} x {:.2} m)",
        ext.min.x,
        ext.max.x,
        ext.min.y,
        ext.max.y,
        ext.max.x - ext.min.x,
        ext.max.y - ext.min.y
    );
    let unknown_is = match unknown {
        UnknownCells::Occupied => {
            "obstacles (`[world] unknown = \"free\"` or --unknown free to change)"
        }
        UnknownCells::Free => "free",
    };
    say!(
        "  cells: free {:.1} %, occupied {:.1} %, unknown {:.1} % (unknown cells are {unknown_is})",
        pct(census.free),
        pct(census.occupied),
        pct(census.unknown)
    );
    let free_total: usize = census.regions.iter().map(|r| r.cells).sum();
    let Some(r) = census.regions.first() else {
        say!("  free regions: none: no free cell to start or end in");
        return Ok(Described {
            map,
            census,
            need: 0.0,
            pair: None,
        });
    };
    say!(
        "  free regions: {}; the largest {:.2} m² ({:.0} % of the free space), x [{:.2}, {:.2}] m, y [{:.2}, {:.2}] m",
        census.regions.len(),
        r.area_m2,
        100.0 * r.cells as Real / free_total as Real,
        r.bounds.min.x,
        r.bounds.max.x,
        r.bounds.min.y,
        r.bounds.max.y
    );
    say!(
        "  its most open point: [{:.2}, {:.2}], {:.2} m from the nearest wall",
        r.deepest.x,
        r.deepest.y,
        r.clearance_m
    );
    // The clearance a default formation of `agents` needs on this map.
    let mut sc = Scenario::on_map(yaml, ([0.0, 0.0], None), ([1.0, 0.0], None));
    sc.agents = agents;
    let g = &sc.groups()[0];
    let need = g.route_search().need;
    // Room for the whole start and goal layouts: the formation's larger
    // semi-axis plus a body, and a cell for rounding.
    let (a_f, b_f) = g.size();
    let end_need = a_f.max(b_f) + g.robot.body_reach() + m.resolution;
    let pair = map.far_pair(&census, 0, need, end_need);
    match pair {
        Some(p) => {
            say!(
                "  a formation of {agents} needs {need:.2} m from every wall ({:.2} m passages) and {end_need:.2} m at its start and goal; two far-apart points of the largest region that have it:",
                2.0 * need
            );
            say!(
                "    A [{:.2}, {:.2}] and B [{:.2}, {:.2}], {:.1} m apart along free cells",
                p.a.x,
                p.a.y,
                p.b.x,
                p.b.y,
                p.walk_m
            );
            say!("    {}", route_between(yaml, agents, p.a, p.b));
            say!(
                "  try: flockform run --map {yaml} --start {:.2},{:.2} --goal {:.2},{:.2}{}",
                p.a.x,
                p.a.y,
                p.b.x,
                p.b.y,
                match agents {
                    15 => String::new(),
                    n => format!(" --agents {n}"),
                }
            );
        }
        None => say!(
            "  no point of the largest region has the {end_need:.2} m from every wall a formation of {agents} needs to start or end there: try fewer agents (--agents)"
        ),
    }
    Ok(Described {
        map,
        census,
        need,
        pair: pair.map(|p| (p.a, p.b)),
    })
}

/// `flockform map YAML`: describes the map and writes its picture to
/// `out` (PNG, with an SVG beside it; default `out/map-<stem>.png`).
pub fn map_cmd(
    yaml: &str,
    unknown: UnknownCells,
    agents: usize,
    out: Option<PathBuf>,
) -> anyhow::Result<()> {
    if agents == 0 {
        return Err(BadInput("--agents 0: a formation needs at least 1 agent\n  hint: give --agents 1 or more (default 15)".into()).into());
    }
    let d = describe(yaml, unknown, agents)?;
    let stem = Path::new(yaml)
        .file_stem()
        .map_or("map".into(), |s| s.to_string_lossy().into_owned());
    let png = out.unwrap_or_else(|| PathBuf::from(format!("out/map-{stem}.png")));
    if png.extension().and_then(|e| e.to_str()) != Some("png") {
        return Err(BadInput(format!(
            "--out {}: the picture is a PNG\n  hint: give a path ending in .png (an .svg is written beside it)",
            png.display()
        ))
        .into());
    }
    if let Some(dir) = png.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let marks: Vec<MapMark> = match d.pair {
        Some((a, b)) => vec![
            MapMark {
                at: a,
                label: "A".into(),
            },
            MapMark {
                at: b,
                label: "B".into(),
            },
        ],
        None => Vec::new(),
    };
    let title = format!(
        "{stem}: {} x {} cells of {} m; A, B: far-apart points {:.2} m from walls",
        d.map.width, d.map.height, d.map.meta.resolution, d.need
    );
    let scene = map_picture(&d.map, &d.census, &marks, &title, 1200);
    let svg = png.with_extension("svg");
    flockform::render::save_png(&scene, &png)?;
    flockform::render::save_svg(&scene, &svg)?;
    say!("  picture: {} ({})", png.display(), svg.display());
    Ok(())
}

/// `flockform validate MAP.yaml`: the map read and described (no
/// picture), with how to run on it.
pub fn validate_map(yaml: &str) -> anyhow::Result<()> {
    describe(yaml, UnknownCells::Occupied, 15)?;
    say!(
        "{yaml}: ok, a ROS map (not a scenario): `flockform map {yaml}` draws it with a metre grid; run on it with `flockform run --map {yaml} --start X,Y --goal X,Y`, or name it in a scenario's `[world] map`"
    );
    Ok(())
}

/// The formation's route between `a` and `b` as `run --map` plans it:
/// its length, or why there is none.
fn route_between(yaml: &str, agents: usize, a: Vec2, b: Vec2) -> String {
    let src = Source::Map {
        map: yaml.into(),
        start: ([a.x, a.y], None),
        goal: ([b.x, b.y], None),
    };
    let o = Overrides {
        agents: Some(agents),
        ..Overrides::default()
    };
    match crate::prepare_shown(&src, &o, Some(flockform::scenario::OVERRIDES_CONTEXT)) {
        Ok(p) => match p.plan.guide(0) {
            Some(g) => format!(
                "the formation's route from A to B: {:.1} m",
                g.route().length()
            ),
            None => "no route planned (guidance off)".into(),
        },
        Err(e) => format!("the route from A to B is refused: {e}"),
    }
}
