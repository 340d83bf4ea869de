//! Built-in scenarios as generators: named parameters with embedded
//! defaults, each producing a [`Scenario`] in world coordinates
//! (ALGORITHM §7).
//!
//! Tunnels are built from a centre line with stations (arc length, half
//! widths left and right); the free outline is walled by two solid polygon
//! bands, so walls are solid and no ray leaks. Random content (the forest)
//! is drawn from the scenario seed, so one seed gives the same obstacles for
//! every method.

use super::{
    FormationSpec, GoalSpec, JitterSpec, MAX_PERTURB, MethodSpec, ObstacleSpec, PointBins,
    PoseSpec, Problem, Scenario, ScenarioError, WorldSpec, displace, displace_obstacles,
    perturbed_description, validate_built,
};
use crate::geometry::polygon_area;
use crate::math::{Vec2, rotate, v2};
use crate::rng::Rng;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// Documentation of one generator parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamDoc {
    /// Name as `--param NAME=VALUE` spells it.
    pub name: &'static str,
    /// What it sets.
    pub doc: &'static str,
    /// Unit ("m", "deg", "1/m²", "count").
    pub unit: &'static str,
    /// Default value as written in the source.
    pub default: &'static str,
    /// Smallest valid value.
    pub lo: f64,
    /// Largest valid value.
    pub hi: f64,
    /// Whole numbers only (drawn among the integers of the range).
    pub integer: bool,
}

/// Whether a parameter type takes whole numbers.
trait ParamKind {
    const INTEGER: bool;
}
impl ParamKind for f64 {
    const INTEGER: bool = false;
}
impl ParamKind for i64 {
    const INTEGER: bool = true;
}
impl ParamKind for u32 {
    const INTEGER: bool = true;
}

/// A rule between two parameters that the ranges alone do not express.
/// Every refusal of a generator names the two parameters of one of its
/// rules; `flockform scenarios` prints the rules under the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rule {
    /// The two parameters the rule ties together.
    pub params: [&'static str; 2],
    /// The rule in words, with the fix.
    pub text: &'static str,
}

/// Declares a parameter struct (serde, `deny_unknown_fields`, defaults), its
/// [`Default`] and its [`ParamDoc`] table from one list.
macro_rules! params {
    ($(#[$meta:meta])* pub struct $name:ident {
        $( #[doc = $d:literal] $field:ident : $ty:ty = $def:expr, $unit:literal, [$lo:expr, $hi:expr]; )*
    }) => {
        $(#[$meta])*
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $name {
            $(
                #[doc = $d]
                #[doc = ""]
                #[doc = concat!("Unit: ", $unit, ". Default ", stringify!($def), "; range [", stringify!($lo), ", ", stringify!($hi), "].")]
                pub $field: $ty,
            )*
        }
        impl Default for $name {
            fn default() -> Self {
                Self { $($field: $def,)* }
            }
        }
        impl $name {
            /// Documentation of every parameter, in declaration order.
            pub const PARAMS: &'static [ParamDoc] = &[
                $( ParamDoc { name: stringify!($field), doc: $d, unit: $unit, default: stringify!($def), lo: $lo as f64, hi: $hi as f64, integer: <$ty as ParamKind>::INTEGER }, )*
            ];
        }
    };
}

params! {
    /// `tunnel`: the paper's tunnel with wide and variable cross-sections
    /// (Figs. 4–6). Start chamber → taper → narrow leg → bend → bay with a
    /// concave notch → constriction → square clearance with the goal.
    pub struct TunnelParams {
        /// Width of the start chamber.
        chamber_width: f64 = 3.0, "m", [2.4, 8.0];
        /// Length of the taper from the chamber to the narrow leg.
        taper_length: f64 = 1.5, "m", [0.2, 5.0];
        /// Width of the narrow leg (the nominal formation is 2.0 m wide; at least 1.0 m: the fully contracted formation's 0.6 m plus the route margin, 0.2 m each side).
        narrow_width: f64 = 1.5, "m", [1.0, 6.0];
        /// Length of the narrow leg before the bend.
        narrow_length: f64 = 1.5, "m", [0.3, 10.0];
        /// Bend angle (positive turns left), which is also the goal heading; where sections before and after a sharp bend overlap, they merge (the wall between them is cut off).
        bend_deg: f64 = 45.0, "deg", [-90.0, 90.0];
        /// Length of the narrow leg after the bend.
        post_bend_length: f64 = 0.8, "m", [0.3, 10.0];
        /// Width of the bay (at least 1.0 m, so a route exists at the default route margin).
        bay_width: f64 = 2.8, "m", [1.0, 8.0];
        /// Length of the bay.
        bay_length: f64 = 2.4, "m", [1.0, 10.0];
        /// Depth (and width) of the concave notch in the bay's outer wall; 0 for none.
        notch: f64 = 0.6, "m", [0.0, 2.0];
        /// Width of the constriction before the clearance (at least 1.0 m, so a route exists at the default route margin).
        constriction_width: f64 = 1.6, "m", [1.0, 6.0];
        /// Length of the constriction.
        constriction_length: f64 = 1.0, "m", [0.2, 10.0];
        /// Side of the square clearance with the goal at its centre (at least 3.4 m: the formation's sensors, reaching 1.65 m, must be free at the goal, or its nodes stay contracted and the agents cannot take their goal layout).
        clearance: f64 = 4.0, "m", [3.4, 20.0];
    }
}

params! {
    /// `u-gap`: a straight corridor with a U-shaped cup on its centre line,
    /// open toward the start, and a dead-end side corridor (Fig. 7).
    pub struct UGapParams {
        /// Corridor width. A route (at the default route margin, `[guidance]`) needs 1.0 m free beside the cup on at least one side, width >= cup_width + 2.0; narrower gaps make a valid scene that `validate` and `run` refuse with "no route" (use `--guidance none`, or a smaller route margin).
        width: f64 = 3.0, "m", [2.4, 8.0];
        /// Distance from the start to the cup's mouth.
        cup_distance: f64 = 4.0, "m", [2.0, 20.0];
        /// Outer width of the cup (across the corridor); with route guidance at most width - 2.0 (see `width`).
        cup_width: f64 = 0.8, "m", [0.2, 2.0];
        /// Outer depth of the cup (along the corridor, mouth to back face).
        cup_depth: f64 = 0.8, "m", [0.2, 2.0];
        /// Thickness of the cup's walls.
        cup_wall: f64 = 0.05, "m", [0.02, 0.3];
        /// Width of the dead-end side corridor; 0 for none.
        side_width: f64 = 1.2, "m", [0.0, 4.0];
        /// Depth of the dead-end side corridor.
        side_depth: f64 = 1.5, "m", [0.2, 5.0];
        /// Centre of the side corridor's mouth along the corridor, relative to the cup's mouth.
        side_offset: f64 = 0.4, "m", [-2.0, 4.0];
        /// Side of the dead end: 1 = left, -1 = right, 0 = none (as side_width = 0).
        side: i64 = 1, "sign", [-1, 1];
        /// Corridor length from the cup's back to the clearance.
        exit_length: f64 = 2.0, "m", [1.0, 20.0];
    }
}

params! {
    /// `zigzag`: a corridor with alternating bends.
    pub struct ZigzagParams {
        /// Corridor width (below 1.0 m no route exists at the default route margin: such draws are refused, naming the gap).
        width: f64 = 1.6, "m", [0.4, 6.0];
        /// Length of each straight segment (there are `bends` + 1).
        segment_length: f64 = 2.5, "m", [1.0, 20.0];
        /// Turn at each bend (alternately left and right); at the inside of a sharp bend the walls meet where they cross.
        bend_deg: f64 = 40.0, "deg", [0.0, 80.0];
        /// Number of bends.
        bends: u32 = 3, "count", [0, 12];
    }
}

params! {
    /// `forest`: an open field with random circular obstacles drawn from the
    /// scenario seed, kept clear of the start and goal layouts.
    pub struct ForestParams {
        /// Distance from the start to the goal.
        length: f64 = 10.0, "m", [3.0, 50.0];
        /// Width of the field.
        width: f64 = 8.0, "m", [4.0, 50.0];
        /// Obstacles per square metre of field (before keep-outs).
        density: f64 = 0.08, "1/m²", [0.0, 1.0];
        /// Smallest obstacle radius (at most radius_max).
        radius_min: f64 = 0.15, "m", [0.02, 0.5];
        /// Largest obstacle radius.
        radius_max: f64 = 0.35, "m", [0.15, 2.0];
        /// No obstacle closer than this to the start or goal centre (the formation spans 1.1 m).
        keep_out: f64 = 1.8, "m", [1.3, 10.0];
        /// Smallest free gap between two obstacles.
        min_gap: f64 = 0.3, "m", [0.0, 5.0];
    }
}

params! {
    /// `bottleneck`: a room split by a wall with one gap. The room is 6 m
    /// wide, wider when the gap needs it (|gap_offset| + gap_width / 2 + 0.1 m
    /// on each side of the centre line), so every gap in range fits.
    pub struct BottleneckParams {
        /// Width of the gap (the nominal formation is 2.0 m wide; at least 1.0 m, so a route exists at the default route margin).
        gap_width: f64 = 1.2, "m", [1.0, 5.5];
        /// Lateral offset of the gap's centre from the start–goal line (the 6 m room widens when the gap would leave it).
        gap_offset: f64 = 0.0, "m", [-2.0, 2.0];
        /// Distance from the start to the wall.
        wall_distance: f64 = 5.0, "m", [2.5, 20.0];
        /// Thickness of the wall.
        wall_thickness: f64 = 0.2, "m", [0.05, 2.0];
        /// Distance from the wall to the goal.
        goal_distance: f64 = 5.0, "m", [2.5, 20.0];
    }
}

params! {
    /// `swarm`: K formations of M agents each in a large field with posts,
    /// in lanes of alternating direction (opposing streams that pass each
    /// other); formations in a lane follow one another. Each formation is
    /// one `[[groups]]` entry, sized by the agent-density rule. Runs the
    /// paper's reactive mode (`[guidance] mode = "none"`): the posts are
    /// small and convex, and a route per formation on a field this large
    /// would cost more than the run.
    pub struct SwarmParams {
        /// Number of formations K (1,000 agents: 67; 10,000: 667; 100,000: 2000 with per_formation = 50).
        formations: u32 = 8, "count", [1, 2000];
        /// Agents per formation M (the formation's size follows it, ALGORITHM's density rule).
        per_formation: u32 = 15, "count", [1, 50];
        /// Free gap between neighbouring formations' nominal ellipses, across and along the lanes.
        spacing: f64 = 1.0, "m", [0.3, 5.0];
        /// Distance each formation travels along its lane.
        travel: f64 = 10.0, "m", [2.0, 100.0];
        /// Posts (radius 0.15–0.3 m) per square metre of field, kept clear of every start and goal.
        density: f64 = 0.02, "1/m²", [0.0, 0.1];
    }
}

/// Rules of `swarm` (none: its ranges keep K × M ≤ 100000).
const SWARM_RULES: &[Rule] = &[];

impl GenParams for SwarmParams {
    const NAME: &'static str = "swarm";
    const PARAMS: &'static [ParamDoc] = SwarmParams::PARAMS;

    fn scenario(&self, seed: u64, pert: Perturb) -> Scenario {
        let mut sc = swarm(self, seed);
        pert.obstacles(&mut sc.world.obstacles);
        sc
    }
}

/// The `swarm` scenario: `formations` formations on a near-square grid of
/// lanes (rows); even lanes travel +x, odd lanes −x, `travel` m each.
pub fn swarm(p: &SwarmParams, seed: u64) -> Scenario {
    let k = p.formations.max(1) as usize;
    let m = p.per_formation.max(1) as usize;
    let (a_f, b_f) = FormationSpec::default().size(m);
    let rows = (k as f64).sqrt().ceil() as usize;
    let cols = k.div_ceil(rows);
    let pitch_x = 2.0 * a_f + p.spacing;
    let pitch_y = 2.0 * b_f + p.spacing;
    let mut groups = Vec::with_capacity(k);
    let mut centres: Vec<Vec2> = Vec::with_capacity(2 * k);
    for i in 0..k {
        let (r, c) = (i / cols, i % cols);
        let y = r as f64 * pitch_y;
        let x0 = c as f64 * pitch_x;
        let (from, to, heading) = if r % 2 == 0 {
            (v2(x0, y), v2(x0 + p.travel, y), 0.0)
        } else {
            (v2(x0 + p.travel, y), v2(x0, y), 180.0)
        };
        centres.push(from);
        centres.push(to);
        groups.push(group_entry(format!("f{i}"), from, to, heading));
    }
    let margin = a_f.max(b_f) + 1.5;
    let min = [round(-a_f - margin), round(-b_f - margin)];
    let max = [
        round((cols - 1) as f64 * pitch_x + p.travel + a_f + margin),
        round((rows - 1) as f64 * pitch_y + b_f + margin),
    ];
    // Posts: uniform in the field, clear of every start and goal ellipse
    // (checked through a coarse grid of the centres) and of each other.
    let area = (max[0] - min[0]) * (max[1] - min[1]);
    let count = (p.density * area).round() as usize;
    let keep = a_f.max(b_f) + 0.4;
    let mut bins: PointBins<()> = PointBins::new(2.0 * keep);
    for &c in &centres {
        bins.insert(c, ());
    }
    let near =
        |bins: &PointBins<()>, q: Vec2, d: f64| bins.any_near(q, |o, _| (o - q).length() < d);
    let mut rng = Rng::stream(seed, 7);
    let mut posts: Vec<(Vec2, f64)> = Vec::with_capacity(count);
    let mut post_bins: PointBins<()> = PointBins::new(2.0 * keep);
    let mut tries = 0;
    while posts.len() < count && tries < 20 * count.max(1) {
        tries += 1;
        let r = round(rng.range(0.15, 0.3));
        let c = v2(
            rng.range(min[0] + r + 0.5, max[0] - r - 0.5),
            rng.range(min[1] + r + 0.5, max[1] - r - 0.5),
        );
        if near(&bins, c, keep + r) || near(&post_bins, c, 2.0 * 0.3 + 0.5) {
            continue;
        }
        post_bins.insert(c, ());
        posts.push((c, r));
    }
    let obstacles = posts
        .iter()
        .map(|&(c, r)| ObstacleSpec::Circle {
            center: pt(c),
            radius: r,
        })
        .collect();
    let mut sc = scenario(
        "swarm",
        format!(
            "swarm: {k} formations x {m} agents in {rows} lanes of alternating direction, {} posts, {:.0} x {:.0} m field",
            posts.len(),
            max[0] - min[0],
            max[1] - min[1]
        ),
        time_limit(p.travel * 1.5),
        min,
        max,
        obstacles,
        Vec2::ZERO,
        0.0,
        Vec2::ZERO,
        0.0,
    );
    sc.start = None;
    sc.goal = None;
    sc.agents = m;
    sc.guidance.mode = crate::guidance::GuidanceMode::None;
    sc.groups = groups;
    sc
}

params! {
    /// `meet`: formations that meet (issue 30). Every formation is one
    /// `[[groups]]` entry of `per_formation` agents with route guidance;
    /// `layout` chooses how their paths meet:
    /// 0 = head-on (two formations face each other along a field `width`
    /// wide), 1 = crossing (two paths cross at `angle_deg` in an open
    /// field), 2 = k-way (`formations` formations evenly around a circle of
    /// radius `travel`, each through the centre to the far side), 3 = merge
    /// (`formations` branches spread over `angle_deg` converge into one
    /// corridor `width` wide and 4 m long, then to goals side by side in a
    /// room).
    pub struct MeetParams {
        /// Layout: 0 = head-on, 1 = crossing, 2 = k-way, 3 = merge.
        layout: u32 = 0, "code", [0, 3];
        /// Number of formations for k-way and merge (head-on and crossing always have 2).
        formations: u32 = 2, "count", [2, 6];
        /// Agents per formation (the formation's size follows it, ALGORITHM's density rule: 1.10 x 1.00 m up to 15 agents).
        per_formation: u32 = 15, "count", [3, 30];
        /// Crossing: the angle between the two paths; merge: the spread of the branches around the corridor's axis (unused by head-on and k-way).
        angle_deg: f64 = 90.0, "deg", [30.0, 150.0];
        /// Head-on: the field's width; merge: the shared corridor's width (unused by crossing and k-way, whose field is the box around every start and goal plus max(a_f, b_f) + 1.5 m).
        width: f64 = 5.0, "m", [2.4, 12.0];
        /// Distance from each start to the meeting point (the field's centre, or the corridor's mouth).
        travel: f64 = 7.0, "m", [5.0, 20.0];
        /// Asymmetry, a fraction: head-on, the second path's sideways shift as a fraction of the room the field leaves beside the formation ((width - 2 b_f - 0.4) / 2); crossing, the second path's crossing point moved along the first by offset x a_f; k-way, every path shifted sideways (the same way round) by offset x b_f / 2; merge: unused.
        offset: f64 = 0.0, "fraction", [-1.0, 1.0];
        /// Radius of a post at the meeting point; 0 for none (merge: unused, the corridor is the obstacle).
        post_radius: f64 = 0.0, "m", [0.0, 1.0];
    }
}

/// Rules of `meet`.
const MEET_RULES: &[Rule] = &[
    Rule {
        params: ["width", "per_formation"],
        text: "head-on: the formation fits the field: width >= 2 * b_f + 0.4, b_f = 1.0 m * sqrt(max(per_formation, 15) / 15) (a wider field or fewer agents)",
    },
    Rule {
        params: ["angle_deg", "travel"],
        text: "crossing: the two starts (and goals) are apart: 2 * travel * sin(angle_deg / 2) >= 2 * max(a_f, b_f) + 0.5 (a wider angle or a longer travel)",
    },
    Rule {
        params: ["formations", "angle_deg"],
        text: "merge: neighbouring starts are apart: 2 * travel * sin(angle_deg / (2 * (formations - 1))) >= 2 * max(a_f, b_f) + 0.5 (fewer formations, a wider spread or a longer travel)",
    },
    Rule {
        params: ["travel", "angle_deg"],
        text: "merge: every start lies before the corridor's mouth: travel * cos(angle_deg / 2) >= max(a_f, b_f) + 0.4 (a longer travel or a narrower spread)",
    },
];

/// Length of `meet`'s merge corridor, m.
const MEET_CORRIDOR: f64 = 4.0;

impl GenParams for MeetParams {
    const NAME: &'static str = "meet";
    const PARAMS: &'static [ParamDoc] = MeetParams::PARAMS;

    fn check(&self) -> Result<(), (&'static str, String)> {
        let (a_f, b_f) = FormationSpec::default().size(self.per_formation as usize);
        let reach = a_f.max(b_f);
        let half = (self.angle_deg / 2.0).to_radians();
        let rule = |i: usize, detail: String| Err(broken(&MEET_RULES[i], detail));
        match self.layout {
            0 if self.width < 2.0 * b_f + 0.4 => rule(
                0,
                format!("width {} m < {:.2} m", self.width, 2.0 * b_f + 0.4),
            ),
            1 if 2.0 * self.travel * half.sin() < 2.0 * reach + 0.5 => {
                rule(1, "the starts overlap".into())
            }
            3 if 2.0 * self.travel * (half / (self.formations - 1) as f64).sin()
                < 2.0 * reach + 0.5 =>
            {
                rule(2, "neighbouring starts overlap".into())
            }
            3 if self.travel * half.cos() < reach + 0.4 => {
                rule(3, "the outer starts reach the corridor's walls".into())
            }
            _ => Ok(()),
        }
    }

    fn scenario(&self, _seed: u64, pert: Perturb) -> Scenario {
        let mut sc = meet(self);
        pert.obstacles(&mut sc.world.obstacles);
        sc
    }
}

/// One `[[groups]]` entry: `name` from `from` to `to`, both headed along
/// `heading_deg`, every table inherited from the top level.
fn group_entry(name: String, from: Vec2, to: Vec2, heading_deg: f64) -> super::GroupSpec {
    super::GroupSpec {
        name,
        agents: None,
        start: PoseSpec {
            position: pt(from),
            heading_deg: round(heading_deg),
        },
        goal: GoalSpec {
            position: pt(to),
            heading_deg: round(heading_deg),
            radius: 0.05,
        },
        formation: None,
        jitter: None,
        robot: None,
        planner: None,
        method: None,
        guidance: None,
    }
}

/// The `meet` scenario (see [`MeetParams`]): the meeting point at the
/// origin, every group's start `travel` m from it.
pub fn meet(p: &MeetParams) -> Scenario {
    let m = p.per_formation.max(1) as usize;
    let (a_f, b_f) = FormationSpec::default().size(m);
    let reach = a_f.max(b_f);
    let t = p.travel;
    let dir = |deg: f64| v2(deg.to_radians().cos(), deg.to_radians().sin());
    let heading = |d: Vec2| d.y.atan2(d.x).to_degrees();
    let mut groups = Vec::new();
    let mut obstacles = Vec::new();
    let mut path = 2.0 * t;
    let post = p.post_radius > 0.0 && p.layout != 3;
    let (what, bounds) = match p.layout {
        0 => {
            let room = (p.width - 2.0 * b_f - 0.4).max(0.0) / 2.0;
            let y = round(p.offset * room);
            groups.push(group_entry("west".into(), v2(-t, 0.0), v2(t, 0.0), 0.0));
            groups.push(group_entry("east".into(), v2(t, y), v2(-t, y), 180.0));
            let x = t + a_f + 1.5;
            (
                format!("head-on in a {} m wide field", p.width),
                Some(([-x, -p.width / 2.0], [x, p.width / 2.0])),
            )
        }
        1 => {
            let d = dir(p.angle_deg);
            let c = v2(p.offset * a_f, 0.0);
            groups.push(group_entry("a".into(), v2(-t, 0.0), v2(t, 0.0), 0.0));
            groups.push(group_entry("b".into(), c - d * t, c + d * t, heading(d)));
            (format!("two paths crossing at {}°", p.angle_deg), None)
        }
        2 => {
            let k = p.formations as usize;
            for i in 0..k {
                let d = dir(360.0 * i as f64 / k as f64);
                let side = v2(-d.y, d.x) * (p.offset * b_f / 2.0);
                groups.push(group_entry(
                    format!("w{i}"),
                    side - d * t,
                    side + d * t,
                    heading(d),
                ));
            }
            (format!("{k}-way meeting"), None)
        }
        _ => {
            let k = p.formations as usize;
            let half = p.angle_deg / 2.0;
            let pitch = 2.0 * b_f + 1.7;
            let goal_x = MEET_CORRIDOR + a_f + 1.5;
            for i in 0..k {
                let psi = 180.0 - half + p.angle_deg * i as f64 / (k - 1) as f64;
                let from = dir(psi) * t;
                let to = v2(goal_x, (i as f64 - (k - 1) as f64 / 2.0) * pitch);
                groups.push(group_entry(format!("m{i}"), from, to, 0.0));
                // Start headed at the mouth.
                groups[i].start.heading_deg = round(heading(-from));
            }
            path = t + goal_x;
            let room_y = (k as f64 * pitch) / 2.0 + 0.5;
            let start_y = t * half.to_radians().sin() + reach + 1.5;
            // The field's half-height, rounded up to 0.1 m (so the walls' edges
            // sit exactly `width` apart).
            let y = (room_y.max(start_y).max(p.width / 2.0 + 1.0) * 10.0).ceil() / 10.0;
            let x0 = -(t + reach + 1.5);
            let x1 = goal_x + a_f + 1.5;
            let block = y - p.width / 2.0;
            for s in [1.0, -1.0] {
                obstacles.push(ObstacleSpec::Rectangle {
                    center: [
                        round(MEET_CORRIDOR / 2.0),
                        round(s * (p.width / 2.0 + block / 2.0)),
                    ],
                    size: [MEET_CORRIDOR, round(block)],
                    angle_deg: 0.0,
                });
            }
            (
                format!("{k} branches merging into a {} m corridor", p.width),
                Some(([x0, -y], [x1, y])),
            )
        }
    };
    if post {
        obstacles.push(ObstacleSpec::Circle {
            center: [0.0, 0.0],
            radius: p.post_radius,
        });
    }
    // Open fields: the box around every start and goal, rounded outwards
    // to 0.1 m.
    let out = |x: f64, s: f64| s * (s * x * 10.0).ceil() / 10.0;
    let (min, max) = bounds.unwrap_or_else(|| {
        let ends: Vec<[f64; 2]> = groups
            .iter()
            .flat_map(|g| [g.start.position, g.goal.position])
            .collect();
        let (lo, hi) = bounds_of(&ends, reach + 1.5);
        (
            [out(lo[0], -1.0), out(lo[1], -1.0)],
            [out(hi[0], 1.0), out(hi[1], 1.0)],
        )
    });
    let mut sc = scenario(
        "meet",
        format!(
            "meet: {what}, {} formations x {m} agents, {t} m to the meeting point{}",
            groups.len(),
            if post {
                format!(", a post of radius {} m there", p.post_radius)
            } else {
                String::new()
            }
        ),
        time_limit(1.5 * path),
        [round(min[0]), round(min[1])],
        [round(max[0]), round(max[1])],
        obstacles,
        Vec2::ZERO,
        0.0,
        Vec2::ZERO,
        0.0,
    );
    sc.start = None;
    sc.goal = None;
    sc.agents = m;
    sc.groups = groups;
    sc
}

/// A generator function: (NAME, VALUE) pairs, the seed and the vertex
/// perturbation to a scenario.
type BuildFn = fn(&[(String, String)], u64, Perturb) -> Result<Scenario, ScenarioError>;

/// Displacement of obstacle vertices: up to `s` m, drawn from `seed`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Perturb {
    s: f64,
    seed: u64,
}

impl Perturb {
    const NONE: Perturb = Perturb { s: 0.0, seed: 0 };
    fn point(self, p: Vec2) -> Vec2 {
        if self.s > 0.0 {
            let q = displace([p.x, p.y], self.s, self.seed);
            v2(q[0], q[1])
        } else {
            p
        }
    }
    fn obstacles(self, obs: &mut [ObstacleSpec]) {
        if self.s > 0.0 {
            displace_obstacles(obs, self.s, self.seed);
        }
    }
}

/// RNG stream of the width perturbation of [`Generator::perturbed_params`].
pub const PERTURB_PARAMS_STREAM: u64 = 14;

/// Whether a parameter is a width that `--perturb` varies: its name has
/// "width" in it, or it is the tunnel's `clearance` (the side of the goal's
/// square clearance).
pub fn is_width(name: &str) -> bool {
    name.contains("width") || name == "clearance"
}

/// One generator: name, description, parameters and its function.
pub struct Generator {
    /// Name as the CLI spells it.
    pub name: &'static str,
    /// One-line description.
    pub description: &'static str,
    /// The parameters.
    pub params: &'static [ParamDoc],
    /// Rules between parameters (empty when every combination in range works).
    pub rules: &'static [Rule],
    build: BuildFn,
}

/// RNG stream of [`Generator::random_params`] (the start jitter uses
/// stream 1, the forest's obstacles stream 7).
pub const RANDOMIZE_STREAM: u64 = 11;

/// Rounds a drawn value to 0.1 mm (or 0.0001 of the unit) inside `[lo, hi]`,
/// so drawn parameters print short and parse back to the same number.
fn round_in(x: f64, lo: f64, hi: f64) -> f64 {
    ((x * 1e4).round() / 1e4).clamp(lo, hi) + 0.0
}

impl Generator {
    /// Every parameter drawn uniformly within its documented range from
    /// `seed` (RNG stream [`RANDOMIZE_STREAM`]); whole-number parameters
    /// uniformly among the integers of their range. Returned in the order
    /// of [`Generator::params`], as (NAME, VALUE) for [`Generator::generate`].
    pub fn random_params(&self, seed: u64) -> Vec<(String, String)> {
        self.random_params_fixing(seed, &[])
    }

    /// [`Generator::random_params`] with the parameters in `fixed` (NAME,
    /// VALUE; `-` for `_` allowed, the last of a name wins) kept as given.
    /// Every parameter is drawn either way, so fixing one leaves the draws
    /// of the others unchanged. Names that are not parameters are passed
    /// through at the end (so that generating reports them).
    pub fn random_params_fixing(
        &self,
        seed: u64,
        fixed: &[(String, String)],
    ) -> Vec<(String, String)> {
        let mut rng = Rng::stream(seed, RANDOMIZE_STREAM);
        let key = |k: &str| k.trim().replace('-', "_");
        let mut out: Vec<(String, String)> = self
            .params
            .iter()
            .map(|d| {
                let drawn = if d.integer {
                    let (lo, hi) = (d.lo.ceil() as i64, d.hi.floor() as i64);
                    let n = (hi - lo + 1).max(1) as f64;
                    let k = ((rng.unit() * n).floor() as i64).min(hi - lo);
                    (lo + k).to_string()
                } else {
                    round_in(rng.range(d.lo, d.hi), d.lo, d.hi).to_string()
                };
                let value = fixed
                    .iter()
                    .rev()
                    .find(|(k, _)| key(k) == d.name)
                    .map_or(drawn, |(_, v)| v.clone());
                (d.name.to_string(), value)
            })
            .collect();
        for (k, v) in fixed {
            if !self.params.iter().any(|d| d.name == key(k)) {
                out.push((k.clone(), v.clone()));
            }
        }
        out
    }

    /// Generates the scenario with `params` (NAME, VALUE) applied to the
    /// defaults, random content from `seed`, and validates it.
    pub fn generate(
        &self,
        params: &[(String, String)],
        seed: u64,
    ) -> Result<Scenario, ScenarioError> {
        self.generate_perturbed(params, seed, 0.0)
    }

    /// Checks `params` (NAME, VALUE) one by one: known names, numbers of
    /// the right kind, inside their ranges (not the rules between them).
    pub fn check_params(&self, params: &[(String, String)]) -> Result<(), ScenarioError> {
        for (k, v) in params {
            let key = k.trim().replace('-', "_");
            let Some(d) = self.params.iter().find(|d| d.name == key) else {
                return Err(ScenarioError::UnknownParam {
                    scenario: self.name.into(),
                    name: k.clone(),
                    valid: self
                        .params
                        .iter()
                        .map(|d| d.name)
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            };
            let bad = |reason: String| ScenarioError::BadParam {
                scenario: self.name.into(),
                name: key.clone(),
                value: v.clone(),
                reason,
            };
            let x = if d.integer {
                v.trim()
                    .parse::<i64>()
                    .map(|n| n as f64)
                    .map_err(|_| bad(format!("expected a whole number ({})", d.unit)))?
            } else {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| bad(format!("expected a finite number ({})", d.unit)))?
            };
            if !(d.lo..=d.hi).contains(&x) {
                return Err(bad(format!(
                    "out of range; valid range is [{}, {}] {}",
                    d.lo, d.hi, d.unit
                )));
            }
        }
        Ok(())
    }

    /// Every parameter's value (`params` applied to the defaults) with
    /// each width ([`is_width`]) moved by up to ±`s` m, uniformly, drawn
    /// from `seed` (stream [`PERTURB_PARAMS_STREAM`]) and kept in its
    /// range; a width of 0 (none) stays 0. Values that do not parse and
    /// unknown names are passed through for [`Generator::generate`] to report.
    pub fn perturbed_params(
        &self,
        params: &[(String, String)],
        s: f64,
        seed: u64,
    ) -> Vec<(String, String)> {
        let mut rng = Rng::stream(seed, PERTURB_PARAMS_STREAM);
        let key = |k: &str| k.trim().replace('-', "_");
        let mut out: Vec<(String, String)> = self
            .params
            .iter()
            .map(|d| {
                let u = rng.unit();
                let given = params.iter().rev().find(|(k, _)| key(k) == d.name);
                let text = given.map_or(d.default, |(_, v)| v.as_str());
                let value = match text.trim().parse::<f64>() {
                    Ok(x) if is_width(d.name) && x != 0.0 && !d.integer && s > 0.0 => {
                        round_in(x + s * (2.0 * u - 1.0), d.lo, d.hi).to_string()
                    }
                    _ => text.to_string(),
                };
                (d.name.to_string(), value)
            })
            .collect();
        for (k, v) in params {
            if !self.params.iter().any(|d| d.name == key(k)) {
                out.push((k.clone(), v.clone()));
            }
        }
        out
    }

    /// [`Generator::generate`] on a perturbed scene: the widths moved by
    /// [`Generator::perturbed_params`], then every obstacle vertex displaced
    /// by up to `s` m ([`super::displace`]; for tunnels, the free outline's
    /// corners, with the wall bands built around the displaced outline so
    /// they stay solid). `s` is in [0, 0.5] m; 0 is [`Generator::generate`].
    /// The same seed gives the same scene bit for bit. A perturbed scene
    /// that fails validation is an error that says it was perturbed (there
    /// is no redraw).
    pub fn generate_perturbed(
        &self,
        params: &[(String, String)],
        seed: u64,
        s: f64,
    ) -> Result<Scenario, ScenarioError> {
        self.generate_built(params, seed, s).map(|(sc, _)| sc)
    }

    /// [`Generator::generate_perturbed`], keeping the world its
    /// validation built.
    pub(crate) fn generate_built(
        &self,
        params: &[(String, String)],
        seed: u64,
        s: f64,
    ) -> Result<(Scenario, crate::world::World), ScenarioError> {
        if !(0.0..=MAX_PERTURB).contains(&s) {
            return Err(ScenarioError::Invalid {
                file: format!("builtin:{}", self.name),
                problems: vec![Problem {
                    path: "perturb".into(),
                    line: None,
                    message: format!("{s} is out of range"),
                    hint: format!("valid range is [0, {MAX_PERTURB}] m"),
                }],
            });
        }
        let (params, pert) = if s > 0.0 {
            (self.perturbed_params(params, s, seed), Perturb { s, seed })
        } else {
            (params.to_vec(), Perturb::NONE)
        };
        let mut sc = (self.build)(&params, seed, pert)?;
        if s > 0.0 {
            sc.description = perturbed_description(&sc.description, s, seed);
        }
        let (problems, world) = validate_built(&sc);
        let Some(world) = world.filter(|_| problems.is_empty()) else {
            let how = if s > 0.0 {
                format!(
                    ", perturbed by up to {s} m from seed {seed}: lower --perturb or use another seed"
                )
            } else {
                String::new()
            };
            return Err(ScenarioError::Invalid {
                file: format!(
                    "builtin:{} (generated with {}{how})",
                    self.name,
                    describe(&params)
                ),
                problems,
            });
        };
        Ok((sc, world))
    }
}

fn describe(params: &[(String, String)]) -> String {
    if params.is_empty() {
        "default parameters".into()
    } else {
        params
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// A parameter struct a generator consumes.
trait GenParams: Serialize + DeserializeOwned + Default {
    const NAME: &'static str;
    const PARAMS: &'static [ParamDoc];
    /// Checks between parameters: Err((parameter, reason)).
    fn check(&self) -> Result<(), (&'static str, String)> {
        Ok(())
    }
    fn scenario(&self, seed: u64, pert: Perturb) -> Scenario;
}

fn run<P: GenParams>(
    params: &[(String, String)],
    seed: u64,
    pert: Perturb,
) -> Result<Scenario, ScenarioError> {
    let p: P = apply(P::NAME, P::PARAMS, params)?;
    if let Err((name, reason)) = p.check() {
        let value = params
            .iter()
            .rev()
            .find(|(k, _)| k.replace('-', "_") == name)
            .map(|(_, v)| v.clone())
            .unwrap_or_else(|| "(default)".into());
        return Err(ScenarioError::BadParam {
            scenario: P::NAME.into(),
            name: name.into(),
            value,
            reason,
        });
    }
    let mut sc = p.scenario(seed, pert);
    sc.seed = seed;
    Ok(sc)
}

/// Rules of `tunnel`.
const TUNNEL_RULES: &[Rule] = &[Rule {
    params: ["notch", "bay_length"],
    text: "the notch fits in the bay: notch <= bay_length (a smaller notch or a longer bay)",
}];
/// Rules of `u-gap`.
const UGAP_RULES: &[Rule] = &[
    Rule {
        params: ["cup_wall", "cup_width"],
        text: "the cup has an inside: 2 * cup_wall < cup_width (thinner walls or a wider cup)",
    },
    Rule {
        params: ["cup_wall", "cup_depth"],
        text: "the cup has an inside: cup_wall < cup_depth (thinner walls or a deeper cup)",
    },
    Rule {
        params: ["cup_width", "width"],
        text: "the cup leaves 0.5 m free on each side: cup_width + 1.0 <= width (a narrower cup or a wider corridor)",
    },
    Rule {
        params: ["side_offset", "exit_length"],
        text: "the side corridor opens before the clearance: side_offset - side_width / 2 <= cup_depth + exit_length - 0.3 (a smaller side_offset or a longer exit); it is cut off where it would reach behind the start chamber or into the clearance",
    },
];
/// Rules of `zigzag`.
const ZIGZAG_RULES: &[Rule] = &[];
/// Rules of `forest`.
const FOREST_RULES: &[Rule] = &[Rule {
    params: ["radius_min", "radius_max"],
    text: "radius_min <= radius_max",
}];
/// Rules of `bottleneck`.
const BOTTLENECK_RULES: &[Rule] = &[];

/// A refusal under `rule`: (first parameter, reason naming both and the fix).
fn broken(rule: &Rule, detail: String) -> (&'static str, String) {
    let [a, b] = rule.params;
    (
        a,
        format!("{detail}: `{a}` and `{b}` break the rule \"{}\"", rule.text),
    )
}

/// The generators, in listing order (the first is the default scenario).
pub const GENERATORS: &[Generator] = &[
    Generator {
        name: "tunnel",
        description: "the paper's ≈10 m tunnel: 3 m chamber, taper to 1.5 m, 45° bend, 2.8 m bay with a notch, 1.6 m constriction, 4 x 4 m clearance",
        params: TunnelParams::PARAMS,
        rules: TUNNEL_RULES,
        build: run::<TunnelParams>,
    },
    Generator {
        name: "u-gap",
        description: "a 3 m corridor with a 0.8 x 0.8 m U-shaped cup on its centre line and a 1.2 x 1.5 m dead-end side corridor",
        params: UGapParams::PARAMS,
        rules: UGAP_RULES,
        build: run::<UGapParams>,
    },
    Generator {
        name: "zigzag",
        description: "a 1.6 m corridor with alternating 40° bends between a start chamber and a clearance",
        params: ZigzagParams::PARAMS,
        rules: ZIGZAG_RULES,
        build: run::<ZigzagParams>,
    },
    Generator {
        name: "forest",
        description: "an 8 m wide field with random circular obstacles drawn from the seed",
        params: ForestParams::PARAMS,
        rules: FOREST_RULES,
        build: run::<ForestParams>,
    },
    Generator {
        name: "bottleneck",
        description: "a room split by a wall with a 1.2 m gap, narrower than the formation",
        params: BottleneckParams::PARAMS,
        rules: BOTTLENECK_RULES,
        build: run::<BottleneckParams>,
    },
    Generator {
        name: "swarm",
        description: "K formations x M agents in lanes of alternating direction through a field of posts (formations, per_formation, spacing, travel, density)",
        params: SwarmParams::PARAMS,
        rules: SWARM_RULES,
        build: run::<SwarmParams>,
    },
    Generator {
        name: "meet",
        description: "formations that meet: head-on in a 5 m field, crossing, k-way or merging into a corridor (layout, formations, per_formation, angle_deg, width, travel, offset, post_radius)",
        params: MeetParams::PARAMS,
        rules: MEET_RULES,
        build: run::<MeetParams>,
    },
];

/// Looks up a generator by name.
pub fn generator(name: &str) -> Option<&'static Generator> {
    GENERATORS.iter().find(|g| g.name == name)
}

/// Applies `NAME=VALUE` pairs to the defaults of `P`. Names may use `-` for
/// `_`; a later pair overrides an earlier one.
fn apply<P: Serialize + DeserializeOwned + Default>(
    scenario: &str,
    docs: &[ParamDoc],
    params: &[(String, String)],
) -> Result<P, ScenarioError> {
    let mut table = match toml::Value::try_from(P::default()) {
        Ok(toml::Value::Table(t)) => t,
        _ => unreachable!("parameter structs serialise to tables"),
    };
    for (k, v) in params {
        let key = k.trim().replace('-', "_");
        let Some(doc) = docs.iter().find(|d| d.name == key) else {
            return Err(ScenarioError::UnknownParam {
                scenario: scenario.into(),
                name: k.clone(),
                valid: docs.iter().map(|d| d.name).collect::<Vec<_>>().join(", "),
            });
        };
        let bad = |reason: String| ScenarioError::BadParam {
            scenario: scenario.into(),
            name: key.clone(),
            value: v.clone(),
            reason,
        };
        let text = v.trim();
        let (value, x) = match table.get(&key) {
            Some(toml::Value::Integer(_)) => {
                let n: i64 = text
                    .parse()
                    .map_err(|_| bad(format!("expected a whole number ({})", doc.unit)))?;
                (toml::Value::Integer(n), n as f64)
            }
            _ => {
                let x: f64 = text
                    .parse()
                    .map_err(|_| bad(format!("expected a number ({})", doc.unit)))?;
                if !x.is_finite() {
                    return Err(bad("expected a finite number".into()));
                }
                (toml::Value::Float(x), x)
            }
        };
        if !(doc.lo..=doc.hi).contains(&x) {
            return Err(bad(format!(
                "out of range; valid range is [{}, {}] {}",
                doc.lo, doc.hi, doc.unit
            )));
        }
        table.insert(key, value);
    }
    toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| ScenarioError::BadParam {
            scenario: scenario.into(),
            name: String::new(),
            value: String::new(),
            reason: e.to_string(),
        })
}

// ---------------------------------------------------------------- geometry

/// Thickness of tunnel wall bands, m.
const WALL: f64 = 0.2;
/// Nominal formation speed used for time limits, m/s (the slower methods').
const NOMINAL_SPEED: f64 = 0.07;

/// A time limit ≈ 2.5 × the nominal travel time over `path` m, rounded up to 10 s.
fn time_limit(path: f64) -> f64 {
    (2.5 * path / NOMINAL_SPEED / 10.0).ceil() * 10.0
}

/// A centre line (polyline with arc lengths) and stations along it.
struct Tube {
    /// Vertices of the centre line.
    verts: Vec<Vec2>,
    /// Arc length at each vertex.
    arc: Vec<f64>,
    /// Stations: (arc length, half width left, half width right).
    stations: Vec<(f64, f64, f64)>,
    /// Displacement of the outline's corners.
    pert: Perturb,
}

impl Tube {
    /// A centre line from `start` heading `heading` (rad) with legs
    /// (length, turn at its end in rad); the last turn is ignored.
    fn new(start: Vec2, heading: f64, legs: &[(f64, f64)]) -> Self {
        let mut verts = vec![start];
        let mut arc = vec![0.0];
        let mut h = heading;
        let mut p = start;
        let mut s = 0.0;
        for &(len, turn) in legs {
            p += rotate(v2(len, 0.0), h);
            s += len;
            verts.push(p);
            arc.push(s);
            h += turn;
        }
        Self {
            verts,
            arc,
            stations: Vec::new(),
            pert: Perturb::NONE,
        }
    }

    fn station(&mut self, s: f64, left: f64, right: f64) -> &mut Self {
        self.stations.push((s, left, right));
        self
    }

    /// The point at arc length `s` and the (in, out) directions there.
    fn at(&self, s: f64) -> (Vec2, Vec2, Vec2) {
        let n = self.verts.len();
        let dir = |i: usize| (self.verts[i + 1] - self.verts[i]).normalize();
        for i in 0..n - 1 {
            let (s0, s1) = (self.arc[i], self.arc[i + 1]);
            if s <= s1 + 1e-9 || i == n - 2 {
                let d = dir(i);
                let p = self.verts[i] + d * (s - s0);
                if (s - s1).abs() < 1e-9 && i + 1 < n - 1 {
                    return (self.verts[i + 1], d, dir(i + 1));
                }
                return (p, d, d);
            }
        }
        unreachable!("a tube has at least one leg")
    }

    /// Offset of the centre line at `s` by `h` to the left (negative: right),
    /// mitred at bends.
    fn offset(&self, s: f64, h: f64) -> Vec2 {
        let (p, din, dout) = self.at(s);
        let n1 = v2(-din.y, din.x);
        let n2 = v2(-dout.y, dout.x);
        p + (n1 + n2) * (h / (1.0 + n1.dot(n2)).max(0.1))
    }

    /// The free outline, counter-clockwise (right wall forward, then the
    /// left wall back), and the index of the right wall's last point.
    ///
    /// Each wall is the polyline through its stations' offsets, mitred at
    /// bends, with its loops cut off ([`untangle`]): at the inside of a
    /// sharp bend the offsets of stations closer to the bend than the
    /// mitre's setback would run backwards; the wall there is where the
    /// two legs' walls meet.
    fn outline(&self) -> (Vec<Vec2>, usize) {
        let right = untangle(dedup(
            self.stations
                .iter()
                .map(|&(s, _, r)| self.pert.point(self.offset(s, -r)))
                .collect(),
        ));
        let left = untangle(dedup(
            self.stations
                .iter()
                .rev()
                .map(|&(s, l, _)| self.pert.point(self.offset(s, l)))
                .collect(),
        ));
        let cut = right.len() - 1;
        (right.into_iter().chain(left).collect(), cut)
    }

    /// Walls around the outline: two solid bands cut at the start and end caps.
    fn walls(&self) -> Vec<ObstacleSpec> {
        let (pts, cut) = self.outline();
        ring_bands(&pts, cut, WALL)
    }
}

/// Removes consecutive (and wrap-around) duplicate points.
fn dedup(pts: Vec<Vec2>) -> Vec<Vec2> {
    let mut out: Vec<Vec2> = Vec::with_capacity(pts.len());
    for p in pts {
        if out.last().is_none_or(|q| (*q - p).length() > 1e-9) {
            out.push(p);
        }
    }
    while out.len() > 1 && (out[0] - out[out.len() - 1]).length() <= 1e-9 {
        out.pop();
    }
    out
}

/// Where the segments `a–b` and `c–d` cross (strictly inside both).
fn crossing(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> Option<Vec2> {
    let orient = |p: Vec2, q: Vec2, r: Vec2| crate::math::cross(q - p, r - p);
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    (d1 * d2 < 0.0 && d3 * d4 < 0.0).then(|| a + (b - a) * (d1 / (d1 - d2)))
}

/// Cuts the loops off an open polyline: whenever a segment crosses a later,
/// non-adjacent one, the points between are replaced by the crossing. An
/// offset polyline loops where its offset is larger than the segments it
/// offsets (the inside of a sharp bend, a short edge at a concave corner);
/// without its loops it is the true offset curve. A polyline without
/// crossings is returned unchanged. Crossings are rounded as printed
/// ([`round`]), so printing does not bring a loop back.
fn untangle(mut pts: Vec<Vec2>) -> Vec<Vec2> {
    let mut i = 0;
    while i + 3 < pts.len() {
        let hit = (i + 2..pts.len() - 1)
            .find_map(|j| crossing(pts[i], pts[i + 1], pts[j], pts[j + 1]).map(|x| (j, x)));
        match hit {
            Some((j, x)) => {
                pts.splice(i + 1..=j, [v2(round(x.x), round(x.y))]);
            }
            None => i += 1,
        }
    }
    pts
}

/// Offsets an open polyline by `d` to its right, mitred.
fn offset_right(pts: &[Vec2], d: f64) -> Vec<Vec2> {
    let n = pts.len();
    let normal = |i: usize| {
        let u = (pts[i + 1] - pts[i]).normalize();
        v2(u.y, -u.x)
    };
    (0..n)
        .map(|i| {
            let n1 = normal(i.saturating_sub(1).min(n - 2));
            let n2 = normal(i.min(n - 2));
            pts[i] + (n1 + n2) * (d / (1.0 + n1.dot(n2)).max(0.1))
        })
        .collect()
}

/// Solid bands of thickness `t` outside a closed counter-clockwise
/// outline, in two pieces cut at the midpoints of the edge `cut → cut + 1`
/// and of the closing edge; the pieces share their cut edges.
fn ring_bands(pts: &[Vec2], cut: usize, t: f64) -> Vec<ObstacleSpec> {
    debug_assert!(
        polygon_area(pts) > 0.0,
        "tube outlines run counter-clockwise"
    );
    let n = pts.len();
    let mid_end = (pts[cut] + pts[cut + 1]) * 0.5;
    let mid_start = (pts[n - 1] + pts[0]) * 0.5;
    let mut a = vec![mid_start];
    a.extend_from_slice(&pts[..=cut]);
    a.push(mid_end);
    let mut b = vec![mid_end];
    b.extend_from_slice(&pts[cut + 1..]);
    b.push(mid_start);
    [a, b].into_iter().map(|side| band(&side, t)).collect()
}

/// A solid polygon: the polyline and its offset by `t` to the right, both
/// rounded as printed and without loops.
fn band(inner: &[Vec2], t: f64) -> ObstacleSpec {
    let rounded = |pts: Vec<Vec2>| {
        pts.into_iter()
            .map(|p| v2(round(p.x), round(p.y)))
            .collect()
    };
    let mut outer = untangle(rounded(offset_right(inner, t)));
    outer.reverse();
    let inner = untangle(rounded(inner.to_vec()));
    ObstacleSpec::Polygon {
        points: inner.into_iter().chain(outer).map(|p| [p.x, p.y]).collect(),
    }
}

/// Rounds to 0.1 mm so printed scenarios stay readable.
fn round(x: f64) -> f64 {
    (x * 1e4).round() / 1e4 + 0.0
}

fn pt(p: Vec2) -> [f64; 2] {
    [round(p.x), round(p.y)]
}

/// World bounds around points, with a margin.
fn bounds_of(pts: &[[f64; 2]], margin: f64) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in pts {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (
        [round(lo[0] - margin), round(lo[1] - margin)],
        [round(hi[0] + margin), round(hi[1] + margin)],
    )
}

fn obstacle_points(obs: &[ObstacleSpec]) -> Vec<[f64; 2]> {
    let mut v = Vec::new();
    for o in obs {
        match o {
            ObstacleSpec::Polygon { points } | ObstacleSpec::Wall { points, .. } => {
                v.extend_from_slice(points)
            }
            ObstacleSpec::Circle { center, .. } | ObstacleSpec::Rectangle { center, .. } => {
                v.push(*center)
            }
        }
    }
    v
}

/// A scenario with the library defaults for everything but geometry.
#[allow(clippy::too_many_arguments)]
fn scenario(
    name: &str,
    description: String,
    time_limit: f64,
    min: [f64; 2],
    max: [f64; 2],
    obstacles: Vec<ObstacleSpec>,
    start: Vec2,
    start_heading_deg: f64,
    goal: Vec2,
    goal_heading_deg: f64,
) -> Scenario {
    Scenario {
        name: name.into(),
        description,
        seed: 1,
        dt: 0.05,
        time_limit: Some(time_limit),
        stall_time: 600.0,
        agents: 15,
        perturb: 0.0,
        world: WorldSpec::rect(min, max, obstacles),
        start: Some(PoseSpec {
            position: pt(start),
            heading_deg: start_heading_deg,
        }),
        goal: Some(GoalSpec {
            position: pt(goal),
            heading_deg: round(goal_heading_deg),
            radius: 0.05,
        }),
        formation: FormationSpec::default(),
        jitter: JitterSpec::default(),
        robot: Default::default(),
        planner: Default::default(),
        method: MethodSpec::default(),
        guidance: Default::default(),
        groups: Vec::new(),
    }
}

/// A tunnel scenario from a tube: walls, bounds and poses.
fn tube_scenario(
    name: &str,
    description: String,
    tube: &Tube,
    start_s: f64,
    goal_s: f64,
    obstacles: Vec<ObstacleSpec>,
) -> Scenario {
    let mut obs = tube.walls();
    let mut obstacles = obstacles;
    tube.pert.obstacles(&mut obstacles);
    obs.extend(obstacles);
    let (min, max) = bounds_of(&obstacle_points(&obs), 0.1);
    let (start, d0, _) = tube.at(start_s);
    let (goal, _, d1) = tube.at(goal_s);
    scenario(
        name,
        description,
        time_limit(goal_s - start_s),
        min,
        max,
        obs,
        start,
        d0.y.atan2(d0.x).to_degrees(),
        goal,
        d1.y.atan2(d1.x).to_degrees(),
    )
}

// ------------------------------------------------------------- generators

/// Start chamber: it begins this far behind the start (a_f = 1.1 plus room).
const BEHIND: f64 = 1.5;
/// Chamber length ahead of the start.
const AHEAD: f64 = 1.5;

impl GenParams for TunnelParams {
    const NAME: &'static str = "tunnel";
    const PARAMS: &'static [ParamDoc] = TunnelParams::PARAMS;

    fn check(&self) -> Result<(), (&'static str, String)> {
        if self.notch > self.bay_length {
            return Err(broken(
                &TUNNEL_RULES[0],
                format!(
                    "a {} m notch does not fit in a {} m bay",
                    self.notch, self.bay_length
                ),
            ));
        }
        Ok(())
    }

    fn scenario(&self, _seed: u64, pert: Perturb) -> Scenario {
        tunnel_in(self, pert)
    }
}

/// The `tunnel` scenario.
pub fn tunnel(p: &TunnelParams) -> Scenario {
    tunnel_in(p, Perturb::NONE)
}

fn tunnel_in(p: &TunnelParams, pert: Perturb) -> Scenario {
    let bend = p.bend_deg.to_radians();
    // Transition lengths between sections.
    let tr = 0.6;
    let s_bend = BEHIND + AHEAD + p.taper_length + p.narrow_length;
    let s_bay = s_bend + p.post_bend_length + tr;
    let s_bay_end = s_bay + p.bay_length;
    let s_con = s_bay_end + tr;
    let s_out = s_con + p.constriction_length;
    let s_end = s_out + p.clearance;
    let mut t = Tube::new(
        v2(-BEHIND, 0.0),
        0.0,
        &[(s_bend, bend), (s_end - s_bend, 0.0)],
    );
    t.pert = pert;
    let (hc, hn, hb, hk, hx) = (
        p.chamber_width / 2.0,
        p.narrow_width / 2.0,
        p.bay_width / 2.0,
        p.constriction_width / 2.0,
        p.clearance / 2.0,
    );
    t.station(0.0, hc, hc)
        .station(BEHIND + AHEAD, hc, hc)
        .station(BEHIND + AHEAD + p.taper_length, hn, hn)
        .station(s_bend, hn, hn)
        .station(s_bend + p.post_bend_length, hn, hn)
        .station(s_bay, hb, hb);
    // The notch sits in the outer wall of the bend (right for a left turn).
    if p.notch > 0.0 {
        let n0 = s_bay + (p.bay_length - p.notch) / 2.0;
        let (dl, dr) = if p.bend_deg >= 0.0 {
            (0.0, p.notch)
        } else {
            (p.notch, 0.0)
        };
        t.station(n0, hb, hb)
            .station(n0, hb + dl, hb + dr)
            .station(n0 + p.notch, hb + dl, hb + dr)
            .station(n0 + p.notch, hb, hb);
    }
    t.station(s_bay_end, hb, hb)
        .station(s_con, hk, hk)
        .station(s_out, hk, hk)
        .station(s_out, hx, hx)
        .station(s_end, hx, hx);
    tube_scenario(
        "tunnel",
        format!(
            "tunnel: {} m chamber, taper to {} m, {}° bend, {} m bay with a {} m notch, {} m constriction, {} m clearance",
            p.chamber_width,
            p.narrow_width,
            p.bend_deg,
            p.bay_width,
            p.notch,
            p.constriction_width,
            p.clearance
        ),
        &t,
        BEHIND,
        s_out + p.clearance / 2.0,
        Vec::new(),
    )
}

impl GenParams for UGapParams {
    const NAME: &'static str = "u-gap";
    const PARAMS: &'static [ParamDoc] = UGapParams::PARAMS;

    fn check(&self) -> Result<(), (&'static str, String)> {
        let r = UGAP_RULES;
        if 2.0 * self.cup_wall >= self.cup_width {
            return Err(broken(
                &r[0],
                format!(
                    "cup walls {} m thick leave no inside in a {} m wide cup",
                    self.cup_wall, self.cup_width
                ),
            ));
        }
        if self.cup_wall >= self.cup_depth {
            return Err(broken(
                &r[1],
                format!(
                    "cup walls {} m thick leave no inside in a {} m deep cup",
                    self.cup_wall, self.cup_depth
                ),
            ));
        }
        if self.cup_width + 2.0 * 0.5 > self.width {
            return Err(broken(
                &r[2],
                format!(
                    "a {} m cup leaves less than 0.5 m on each side of a {} m corridor",
                    self.cup_width, self.width
                ),
            ));
        }
        if self.side != 0
            && self.side_width > 0.0
            && self.side_offset - self.side_width / 2.0 > self.cup_depth + self.exit_length - 0.3
        {
            return Err(broken(
                &r[3],
                format!(
                    "the side corridor would open {} m past the cup's mouth, beyond the corridor's end at {} m",
                    round(self.side_offset - self.side_width / 2.0),
                    round(self.cup_depth + self.exit_length)
                ),
            ));
        }
        Ok(())
    }

    fn scenario(&self, _seed: u64, pert: Perturb) -> Scenario {
        u_gap_in(self, pert)
    }
}

/// The `u-gap` scenario.
pub fn u_gap(p: &UGapParams) -> Scenario {
    u_gap_in(p, Perturb::NONE)
}

fn u_gap_in(p: &UGapParams, pert: Perturb) -> Scenario {
    let h = p.width / 2.0;
    let s_cup = BEHIND + p.cup_distance;
    let s_back = s_cup + p.cup_depth;
    let s_out = s_back + p.exit_length;
    let clearance = 4.0_f64.max(p.width + 1.0);
    let s_end = s_out + clearance;
    let mut t = Tube::new(v2(-BEHIND, 0.0), 0.0, &[(s_end, 0.0)]);
    t.pert = pert;
    t.station(0.0, h, h);
    if p.side_width > 0.0 && p.side != 0 {
        let s0 = (s_cup + p.side_offset - p.side_width / 2.0).max(BEHIND + AHEAD);
        let s1 = (s0 + p.side_width).min(s_out - 0.2);
        let (dl, dr) = if p.side > 0 {
            (p.side_depth, 0.0)
        } else {
            (0.0, p.side_depth)
        };
        t.station(s0, h, h)
            .station(s0, h + dl, h + dr)
            .station(s1, h + dl, h + dr)
            .station(s1, h, h);
    }
    t.station(s_out, h, h)
        .station(s_out, clearance / 2.0, clearance / 2.0)
        .station(s_end, clearance / 2.0, clearance / 2.0);
    // The cup: a thick U polyline whose outer faces are cup_width apart and
    // cup_depth from the mouth, open toward the start.
    let tw = p.cup_wall;
    let x0 = s_cup - BEHIND;
    let (yi, xb) = (p.cup_width / 2.0 - tw / 2.0, x0 + p.cup_depth - tw / 2.0);
    let (yi, x0, xb) = (round(yi), round(x0), round(xb));
    let cup = ObstacleSpec::Wall {
        points: vec![[x0, yi], [xb, yi], [xb, -yi], [x0, -yi]],
        thickness: tw,
    };
    tube_scenario(
        "u-gap",
        format!(
            "u-gap: a {} m corridor with a {} x {} m cup on its centre line and a {} x {} m dead-end side corridor",
            p.width, p.cup_width, p.cup_depth, p.side_width, p.side_depth
        ),
        &t,
        BEHIND,
        s_out + clearance / 2.0,
        vec![cup],
    )
}

impl GenParams for ZigzagParams {
    const NAME: &'static str = "zigzag";
    const PARAMS: &'static [ParamDoc] = ZigzagParams::PARAMS;

    fn scenario(&self, _seed: u64, pert: Perturb) -> Scenario {
        zigzag_in(self, pert)
    }
}

/// The `zigzag` scenario.
pub fn zigzag(p: &ZigzagParams) -> Scenario {
    zigzag_in(p, Perturb::NONE)
}

fn zigzag_in(p: &ZigzagParams, pert: Perturb) -> Scenario {
    let h = p.width / 2.0;
    let hc = 1.5;
    let taper = 1.0;
    let bend = p.bend_deg.to_radians();
    let s0 = BEHIND + AHEAD + taper;
    let n = p.bends as usize;
    let clearance = 4.0;
    // Legs: chamber + taper + first segment, then the other segments, then
    // the clearance along the last heading.
    let mut legs = vec![(s0 + p.segment_length, if n > 0 { bend } else { 0.0 })];
    for k in 1..=n {
        let turn = if k < n {
            if k % 2 == 0 { bend } else { -bend }
        } else {
            0.0
        };
        legs.push((p.segment_length, turn));
    }
    legs.push((clearance, 0.0));
    let mut t = Tube::new(v2(-BEHIND, 0.0), 0.0, &legs);
    t.pert = pert;
    let s_out = s0 + (n as f64 + 1.0) * p.segment_length;
    t.station(0.0, hc, hc)
        .station(BEHIND + AHEAD, hc, hc)
        .station(s0, h, h);
    for k in 1..=n {
        t.station(s0 + k as f64 * p.segment_length, h, h);
    }
    t.station(s_out, h, h)
        .station(s_out, clearance / 2.0, clearance / 2.0)
        .station(s_out + clearance, clearance / 2.0, clearance / 2.0);
    tube_scenario(
        "zigzag",
        format!(
            "zigzag: a {} m corridor with {} alternating {}° bends, {} m segments",
            p.width, p.bends, p.bend_deg, p.segment_length
        ),
        &t,
        BEHIND,
        s_out + clearance / 2.0,
        Vec::new(),
    )
}

impl GenParams for ForestParams {
    const NAME: &'static str = "forest";
    const PARAMS: &'static [ParamDoc] = ForestParams::PARAMS;

    fn check(&self) -> Result<(), (&'static str, String)> {
        if self.radius_min > self.radius_max {
            return Err(broken(
                &FOREST_RULES[0],
                format!(
                    "radius_min = {} exceeds radius_max = {}",
                    self.radius_min, self.radius_max
                ),
            ));
        }
        Ok(())
    }

    fn scenario(&self, seed: u64, pert: Perturb) -> Scenario {
        let mut sc = forest(self, seed);
        pert.obstacles(&mut sc.world.obstacles);
        sc
    }
}

/// The `forest` scenario; obstacles are drawn from `seed` (stream 7).
pub fn forest(p: &ForestParams, seed: u64) -> Scenario {
    let margin = 2.5;
    let min = [-margin, -p.width / 2.0];
    let max = [p.length + margin, p.width / 2.0];
    let start = v2(0.0, 0.0);
    let goal = v2(p.length, 0.0);
    let area = (max[0] - min[0]) * (max[1] - min[1]);
    let count = (p.density * area).round() as usize;
    let mut rng = Rng::stream(seed, 7);
    let mut discs: Vec<(Vec2, f64)> = Vec::with_capacity(count);
    let mut tries = 0;
    while discs.len() < count && tries < 100 * count.max(1) {
        tries += 1;
        let r = rng.range(p.radius_min, p.radius_max);
        let c = v2(
            rng.range(min[0] + r, max[0] - r),
            rng.range(min[1] + r, max[1] - r),
        );
        let clear_of = |q: Vec2| (c - q).length() >= p.keep_out + r;
        if !clear_of(start) || !clear_of(goal) {
            continue;
        }
        if discs
            .iter()
            .any(|&(d, rd)| (c - d).length() < r + rd + p.min_gap)
        {
            continue;
        }
        discs.push((c, r));
    }
    let obstacles = discs
        .iter()
        .map(|&(c, r)| ObstacleSpec::Circle {
            center: pt(c),
            radius: round(r),
        })
        .collect();
    scenario(
        "forest",
        format!(
            "forest: {} circular obstacles (r {}–{} m) in a {} x {} m field, seed {seed}",
            discs.len(),
            p.radius_min,
            p.radius_max,
            max[0] - min[0],
            p.width
        ),
        time_limit(p.length * 1.2),
        min,
        max,
        obstacles,
        start,
        0.0,
        goal,
        0.0,
    )
}

impl GenParams for BottleneckParams {
    const NAME: &'static str = "bottleneck";
    const PARAMS: &'static [ParamDoc] = BottleneckParams::PARAMS;

    fn scenario(&self, _seed: u64, pert: Perturb) -> Scenario {
        let mut sc = bottleneck(self);
        pert.obstacles(&mut sc.world.obstacles);
        sc
    }
}

/// The `bottleneck` scenario: a 6 m wide room, the wall across it at
/// `wall_distance` with a gap of exactly `gap_width`. The room widens
/// (symmetrically) when the gap with its offset would leave less than
/// 0.1 m of wall on one side.
pub fn bottleneck(p: &BottleneckParams) -> Scenario {
    let half = 3.0_f64.max(round(p.gap_offset.abs() + p.gap_width / 2.0 + 0.1));
    let x = p.wall_distance;
    let len = x + p.goal_distance;
    let (g0, g1) = (
        p.gap_offset - p.gap_width / 2.0,
        p.gap_offset + p.gap_width / 2.0,
    );
    let rect = |y0: f64, y1: f64| ObstacleSpec::Rectangle {
        center: [round(x), round((y0 + y1) / 2.0)],
        size: [p.wall_thickness, round(y1 - y0)],
        angle_deg: 0.0,
    };
    let obstacles = vec![rect(-half, g0), rect(g1, half)];
    scenario(
        "bottleneck",
        format!(
            "bottleneck: a wall {} m ahead with a {} m gap, {} the 2.0 m formation{}",
            p.wall_distance,
            p.gap_width,
            if p.gap_width < 2.0 {
                "narrower than"
            } else {
                "at least as wide as"
            },
            if half > 3.0 {
                format!(", in a room widened to {} m", round(2.0 * half))
            } else {
                String::new()
            }
        ),
        time_limit(len),
        [-2.0, -half],
        [len + 2.0, half],
        obstacles,
        v2(0.0, 0.0),
        0.0,
        v2(len, 0.0),
        0.0,
    )
}
