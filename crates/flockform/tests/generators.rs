//! The built-in scenario generators: defaults validate, parameters change
//! the geometry they name, seeds drive random content, bad parameters are
//! typed errors.

use flockform::math::{Pose, Vec2, v2};
use flockform::methods::frf::nominal_layout;
use flockform::scenario::{self, ScenarioError, build_world, generators};
use flockform::world::World;

fn p(k: &str, v: &str) -> (String, String) {
    (k.to_string(), v.to_string())
}

fn pose(pos: [f64; 2], deg: f64) -> Pose {
    Pose::new(v2(pos[0], pos[1]), deg.to_radians())
}

/// Free distance from `o` along `d` (to the first obstacle or boundary).
fn free(world: &World, o: Vec2, d: Vec2) -> f64 {
    world
        .ray_cast(o, d.normalize(), 100.0)
        .expect("the world is closed")
}

#[test]
fn every_generator_validates_with_free_start_and_goal() {
    assert_eq!(scenario::DEFAULT_SCENARIO, "tunnel");
    assert_eq!(scenario::catalog()[0].name, "tunnel");
    for g in generators::GENERATORS {
        for seed in [1, 2, 3] {
            let sc =
                scenario::generate(g.name, &[], seed).unwrap_or_else(|e| panic!("{}: {e}", g.name));
            assert!(scenario::validate(&sc).is_empty(), "{}", g.name);
            assert_eq!(sc.seed, seed);
            assert_eq!(sc.agents, 15);
            assert!(sc.time_limit.is_some_and(|t| t.is_finite() && t > 60.0));
            let world = build_world(&sc);
            let layout = nominal_layout(15, sc.groups()[0].size().0, sc.groups()[0].size().1);
            let start = pose(
                sc.groups()[0].start.position,
                sc.groups()[0].start.heading_deg,
            );
            let goal = pose(
                sc.groups()[0].goal.position,
                sc.groups()[0].goal.heading_deg,
            );
            for &q in &layout {
                let s = Pose::new(start.to_world(q), start.theta);
                assert!(
                    !world.ellipse_overlaps(&sc.robot.body(&s)),
                    "{}: start",
                    g.name
                );
                // The whole goal circle and a body-sized margin around it are free.
                let c = goal.to_world(q);
                assert!(!world.inside_obstacle(c), "{}: goal", g.name);
                for k in 0..16 {
                    let a = k as f64 * std::f64::consts::TAU / 16.0;
                    let d = free(&world, c, v2(a.cos(), a.sin()));
                    assert!(
                        d > sc.groups()[0].goal.radius + 0.1,
                        "{}: goal circle at {c} is {d} m from a wall",
                        g.name
                    );
                }
            }
            // A round trip through TOML gives the same scenario.
            let back = scenario::parse(&sc.to_toml(), g.name).unwrap();
            assert_eq!(back, sc, "{}", g.name);
        }
    }
}

/// Rays from inside a tunnel end on a wall band, never at the world's
/// boundary beyond it: the walls are solid.
#[test]
fn tunnel_walls_are_solid() {
    for name in ["tunnel", "u-gap", "zigzag"] {
        let sc = scenario::generate(name, &[], 1).unwrap();
        let world = build_world(&sc);
        let b = world.bounds();
        for o in [sc.groups()[0].start.position, sc.groups()[0].goal.position] {
            let o = v2(o[0], o[1]);
            for k in 0..720 {
                let a = k as f64 * std::f64::consts::TAU / 720.0;
                let d = v2(a.cos(), a.sin());
                let t = free(&world, o, d);
                let beyond = o + d * (t + 0.01);
                assert!(
                    b.contains(beyond) && world.inside_obstacle(beyond),
                    "{name}: ray {a} from {o} leaks ({t} m)"
                );
                assert!(!world.inside_obstacle(o + d * (t - 0.01)), "{name}");
            }
        }
    }
}

#[test]
fn bottleneck_gap_equals_the_parameter() {
    for (gap, off) in [
        (1.1, 0.0),
        (1.2, 0.0),
        (1.7, 0.5),
        (1.0, -1.0),
        (3.0, 2.0),
        (5.5, -2.0),
    ] {
        let sc = scenario::generate(
            "bottleneck",
            &[
                p("gap_width", &gap.to_string()),
                p("gap-offset", &off.to_string()),
            ],
            1,
        )
        .unwrap();
        let world = build_world(&sc);
        let x = 5.0; // wall_distance, the wall's centre line
        let o = v2(x, off);
        let up = free(&world, o, v2(0.0, 1.0));
        let down = free(&world, o, v2(0.0, -1.0));
        assert!((up + down - gap).abs() < 1e-6, "gap {gap}: {up} + {down}");
        assert!((up - down).abs() < 1e-6, "gap centred on {off}");
        // Beside the gap the wall blocks the line x = const.
        assert!(world.inside_obstacle(v2(x, off + gap / 2.0 + 0.05)));
    }
}

#[test]
fn tunnel_parameters_change_the_cross_sections() {
    for w in [1.0, 1.5, 2.2] {
        let sc = scenario::generate("tunnel", &[p("narrow_width", &w.to_string())], 1).unwrap();
        let world = build_world(&sc);
        // The narrow leg before the bend runs from x = 3.0 to 4.5 at the defaults.
        let o = v2(3.75, 0.0);
        let across = free(&world, o, v2(0.0, 1.0)) + free(&world, o, v2(0.0, -1.0));
        assert!((across - w).abs() < 1e-3, "narrow_width {w}: {across}");
    }
    let a = scenario::generate("tunnel", &[], 1).unwrap();
    let b = scenario::generate("tunnel", &[p("bend_deg", "30")], 1).unwrap();
    assert_eq!(b.groups()[0].goal.heading_deg, 30.0);
    assert_ne!(a.world.obstacles, b.world.obstacles);
    // The start chamber is 3.0 m wide.
    let world = build_world(&a);
    let across = free(&world, Vec2::ZERO, v2(0.0, 1.0)) + free(&world, Vec2::ZERO, v2(0.0, -1.0));
    assert!((across - 3.0).abs() < 1e-6, "{across}");
}

#[test]
fn u_gap_cup_sits_on_the_centre_line() {
    let sc = scenario::generate("u-gap", &[], 1).unwrap();
    let world = build_world(&sc);
    // From the start straight ahead: the cup's back wall, inside its mouth
    // (mouth at 4.0 m, outer depth 0.8 m, wall 0.05 m).
    let ahead = free(&world, Vec2::ZERO, v2(1.0, 0.0));
    assert!((ahead - 4.75).abs() < 1e-6, "{ahead}");
    // Inside the cup: 0.7 m between its inner faces.
    let c = v2(4.4, 0.0);
    let across = free(&world, c, v2(0.0, 1.0)) + free(&world, c, v2(0.0, -1.0));
    assert!((across - 0.7).abs() < 1e-6, "{across}");
    // Above the cup, the dead-end side corridor reaches 1.5 m beyond the wall.
    let side = free(&world, v2(4.4, 1.0), v2(0.0, 1.0));
    assert!((side - (0.5 + 1.5)).abs() < 1e-6, "{side}");
    let none = scenario::generate("u-gap", &[p("side_width", "0")], 1).unwrap();
    let world = build_world(&none);
    assert!((free(&world, v2(4.4, 1.0), v2(0.0, 1.0)) - 0.5).abs() < 1e-6);
    // side = 0 is no side corridor too.
    let zero = scenario::generate("u-gap", &[p("side", "0")], 1).unwrap();
    assert_eq!(zero.world.obstacles, none.world.obstacles);
}

#[test]
fn zigzag_has_the_requested_bends() {
    for n in [0u32, 1, 2, 4] {
        let sc = scenario::generate(
            "zigzag",
            &[p("bends", &n.to_string()), p("bend_deg", "30")],
            1,
        )
        .unwrap();
        let expect = if n % 2 == 1 { 30.0 } else { 0.0 };
        assert_eq!(sc.groups()[0].goal.heading_deg, expect, "{n} bends");
    }
    let a = scenario::generate("zigzag", &[p("width", "1.2")], 1).unwrap();
    let world = build_world(&a);
    // First segment: x from 2.5 to 5.0 along heading 0.
    let o = v2(3.5, 0.0);
    let across = free(&world, o, v2(0.0, 1.0)) + free(&world, o, v2(0.0, -1.0));
    assert!((across - 1.2).abs() < 1e-6, "{across}");
}

#[test]
fn forest_obstacles_follow_the_seed() {
    let a1 = scenario::generate("forest", &[], 1).unwrap();
    let a1b = scenario::generate("forest", &[], 1).unwrap();
    let a2 = scenario::generate("forest", &[], 2).unwrap();
    assert_eq!(a1.world.obstacles, a1b.world.obstacles);
    assert_ne!(a1.world.obstacles, a2.world.obstacles);
    assert!(!a1.world.obstacles.is_empty());
    // The same seed gives the same obstacles whatever the method: load_with
    // draws them before overrides.
    let (l, _) = scenario::load_with("forest", &[], Some(2)).unwrap();
    assert_eq!(l.world.obstacles, a2.world.obstacles);
    let dense = scenario::generate("forest", &[p("density", "0.3")], 1).unwrap();
    assert!(dense.world.obstacles.len() > a1.world.obstacles.len());
    let none = scenario::generate("forest", &[p("density", "0")], 1).unwrap();
    assert!(none.world.obstacles.is_empty());
    // Keep-outs hold at every seed, even when dense.
    for seed in 1..20 {
        let sc = scenario::generate("forest", &[p("density", "0.5")], seed).unwrap();
        assert!(scenario::validate(&sc).is_empty());
    }
}

#[test]
fn bad_parameters_are_typed_errors() {
    match scenario::generate("tunnel", &[p("narow_width", "1.2")], 1) {
        Err(ScenarioError::UnknownParam {
            scenario,
            name,
            valid,
        }) => {
            assert_eq!(scenario, "tunnel");
            assert_eq!(name, "narow_width");
            assert!(
                valid.contains("narrow_width") && valid.contains("bend_deg"),
                "{valid}"
            );
        }
        other => panic!("{other:?}"),
    }
    let e = scenario::generate("tunnel", &[p("narow_width", "1.2")], 1).unwrap_err();
    assert!(e.to_string().contains("narow_width"), "{e}");
    for (k, v) in [
        ("gap_width", "wide"),
        ("gap_width", "NaN"),
        ("gap_width", "9"),
        ("gap_width", "-1"),
    ] {
        match scenario::generate("bottleneck", &[p(k, v)], 1) {
            Err(ScenarioError::BadParam { name, value, .. }) => {
                assert_eq!((name.as_str(), value.as_str()), (k, v));
            }
            other => panic!("{k}={v}: {other:?}"),
        }
    }
    assert!(matches!(
        scenario::generate("zigzag", &[p("bends", "2.5")], 1),
        Err(ScenarioError::BadParam { .. })
    ));
    assert!(matches!(
        scenario::generate(
            "forest",
            &[p("radius_min", "0.5"), p("radius_max", "0.2")],
            1
        ),
        Err(ScenarioError::BadParam { .. })
    ));
    assert!(matches!(
        scenario::generate("open-field", &[p("width", "3")], 1),
        Err(ScenarioError::UnknownParam { .. })
    ));
    assert!(matches!(
        scenario::generate("atlantis", &[], 1),
        Err(ScenarioError::UnknownBuiltin { .. })
    ));
    // Parameters valid alone but not together: the error names both and
    // the rule, which the listing documents.
    match scenario::generate("u-gap", &[p("cup_width", "1.8"), p("width", "2.5")], 1) {
        Err(e @ ScenarioError::BadParam { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("`cup_width`") && msg.contains("`width`"),
                "{msg}"
            );
            assert!(msg.contains("cup_width + 1.0 <= width"), "{msg}");
            let ScenarioError::BadParam { name, value, .. } = e else {
                unreachable!()
            };
            assert_eq!((name.as_str(), value.as_str()), ("cup_width", "1.8"));
        }
        other => panic!("{other:?}"),
    }
    let g = generators::generator("u-gap").unwrap();
    assert!(g.rules.iter().any(|r| r.params == ["cup_width", "width"]));
}

/// The scenes the issue tracker reported as "the polygon crosses itself",
/// and gaps that used to leave the bottleneck's room, now validate.
#[test]
fn sharp_bends_and_wide_gaps_validate() {
    for (name, params) in [
        ("tunnel", vec![p("bend_deg", "90")]),
        ("tunnel", vec![p("bend_deg", "-90")]),
        (
            "zigzag",
            vec![
                p("width", "3"),
                p("bend_deg", "80"),
                p("segment_length", "1"),
            ],
        ),
        (
            "tunnel",
            vec![
                p("bend_deg", "90"),
                p("narrow_width", "6"),
                p("narrow_length", "0.3"),
                p("post_bend_length", "0.3"),
            ],
        ),
        (
            "bottleneck",
            vec![p("gap_width", "5.5"), p("gap_offset", "2")],
        ),
    ] {
        let sc = scenario::generate(name, &params, 1)
            .unwrap_or_else(|e| panic!("{name} {params:?}: {e}"));
        assert!(scenario::validate(&sc).is_empty());
        if name == "bottleneck" {
            continue; // a room: the world's boundary is its wall
        }
        // Tunnel walls stay solid: no ray from the start or goal reaches
        // the world's boundary.
        let world = build_world(&sc);
        let b = world.bounds();
        for o in [sc.groups()[0].start.position, sc.groups()[0].goal.position] {
            let o = v2(o[0], o[1]);
            for k in 0..360 {
                let a = k as f64 * std::f64::consts::TAU / 360.0;
                let hit = o + v2(a.cos(), a.sin()) * free(&world, o, v2(a.cos(), a.sin()));
                let on_edge = [
                    hit.x - b.min.x,
                    hit.x - b.max.x,
                    hit.y - b.min.y,
                    hit.y - b.max.y,
                ]
                .iter()
                .any(|d| d.abs() < 1e-6);
                assert!(!on_edge, "{name} {params:?}: ray {a} from {o} leaks");
            }
        }
    }
}

#[test]
fn files_and_names_still_load() {
    for name in ["open-field", "corridor", "tunnel", "u-gap"] {
        let (sc, label) = scenario::load(name).unwrap();
        assert_eq!(label, format!("builtin:{name}"));
        assert_eq!(sc.name, name);
    }
    let dir = env!("CARGO_MANIFEST_DIR");
    let (sc, _) = scenario::load(&format!("{dir}/../../scenarios/corridor.toml")).unwrap();
    assert_eq!(sc.name, "corridor");
}

/// Draws per generator in the random-parameter test.
const DRAWS: u64 = 200;

/// Every draw of parameters inside the documented ranges either gives a
/// valid scene or is refused with a message naming both parameters of one
/// of the generator's documented rules; at most a quarter are refused.
#[test]
fn random_parameters_in_range_validate_or_name_a_rule() {
    let mut report = Vec::new();
    let mut failures = Vec::new();
    for g in generators::GENERATORS {
        let mut refused = 0;
        for seed in 1..=DRAWS {
            let params = g.random_params(seed);
            for (d, (k, v)) in g.params.iter().zip(&params) {
                assert_eq!(d.name, k);
                let x: f64 = v.parse().unwrap();
                assert!((d.lo..=d.hi).contains(&x), "{}: {k}={v}", g.name);
                if d.integer {
                    assert_eq!(x.fract(), 0.0, "{}: {k}={v}", g.name);
                }
            }
            match scenario::generate(g.name, &params, seed) {
                Ok(sc) => assert!(scenario::validate(&sc).is_empty()),
                Err(e) => {
                    refused += 1;
                    let msg = e.to_string();
                    let named = g
                        .rules
                        .iter()
                        .any(|r| r.params.iter().all(|p| msg.contains(&format!("`{p}`"))));
                    if !named {
                        let args: Vec<String> =
                            params.iter().map(|(k, v)| format!("{k}={v}")).collect();
                        failures.push(format!("{} {}: {msg}", g.name, args.join(" ")));
                    }
                }
            }
        }
        report.push(format!("{}: {refused}/{DRAWS} refused", g.name));
        assert!(
            refused * 4 <= DRAWS,
            "{}: {refused} of {DRAWS} draws refused",
            g.name
        );
    }
    eprintln!("{}", report.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `perturb`: generated scenes move their widths and obstacle vertices by
/// up to S from the seed; the same seed gives the same scene bit for bit,
/// another seed another scene.
#[test]
fn perturbed_scenes_follow_the_seed() {
    let s = 0.1;
    for g in generators::GENERATORS {
        let plain = g.generate(&[], 1).unwrap();
        let a = g
            .generate_perturbed(&[], 1, s)
            .unwrap_or_else(|e| panic!("{}: {e}", g.name));
        let again = g.generate_perturbed(&[], 1, s).unwrap();
        let b = g
            .generate_perturbed(&[], 2, s)
            .unwrap_or_else(|e| panic!("{}: {e}", g.name));
        assert_eq!(a, again, "{}", g.name);
        assert_eq!(a.to_toml(), again.to_toml(), "{}", g.name);
        // (`meet`'s default head-on field has no obstacle: only its width moves.)
        if !plain.world.obstacles.is_empty() {
            assert_ne!(a.world.obstacles, plain.world.obstacles, "{}", g.name);
            let b1 = g.generate(&[], 2).unwrap();
            assert_ne!(a.world.obstacles, b.world.obstacles, "{}", g.name);
            assert_ne!(b.world.obstacles, b1.world.obstacles, "{}", g.name);
        } else {
            assert_ne!(a.world, b.world, "{}: the width follows the seed", g.name);
        }
        assert!(
            a.description.contains("perturbed by up to 0.1 m"),
            "{}",
            g.name
        );
        assert_eq!(a.perturb, 0.0, "applied, not pending");
        assert!(scenario::validate(&a).is_empty());
        // Widths move by at most S, other parameters not at all.
        let moved = g.perturbed_params(&[], s, 1);
        for (d, (k, v)) in g.params.iter().zip(&moved) {
            assert_eq!(d.name, k);
            let (x, x0): (f64, f64) = (v.parse().unwrap(), d.default.parse().unwrap());
            if generators::is_width(k) && x0 != 0.0 {
                assert!((x - x0).abs() <= s + 1e-9, "{}: {k}", g.name);
            } else {
                assert_eq!(x, x0, "{}: {k}", g.name);
            }
        }
    }
    // A zero perturbation is the plain scene.
    let g = generators::generator("tunnel").unwrap();
    assert_eq!(
        g.generate_perturbed(&[], 1, 0.0).unwrap(),
        g.generate(&[], 1).unwrap()
    );
    assert!(g.generate_perturbed(&[], 1, 0.6).is_err());
}

/// A file's `perturb` moves every obstacle vertex by at most S (in a
/// disc), shared corners together, from the scenario's seed.
#[test]
fn perturb_field_of_a_file() {
    let (mut sc, _) = scenario::load("corridor").unwrap();
    assert_eq!(sc.perturb, 0.0);
    assert_eq!(sc.perturbed(), sc);
    sc.perturb = 0.2;
    assert!(
        scenario::validate(&sc).is_empty(),
        "{:?}",
        scenario::validate(&sc)
    );
    let a = sc.perturbed();
    assert_eq!(a, sc.perturbed());
    assert_ne!(a.world.obstacles, sc.world.obstacles);
    let mut other = sc.clone();
    other.seed += 1;
    assert_ne!(other.perturbed().world.obstacles, a.world.obstacles);
    let pts = |o: &scenario::ObstacleSpec| match o {
        scenario::ObstacleSpec::Polygon { points }
        | scenario::ObstacleSpec::Wall { points, .. } => points.clone(),
        scenario::ObstacleSpec::Circle { center, .. }
        | scenario::ObstacleSpec::Rectangle { center, .. } => vec![*center],
    };
    for (o, q) in sc.world.obstacles.iter().zip(&a.world.obstacles) {
        for (p0, p1) in pts(o).iter().zip(pts(q)) {
            let d = ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1]).powi(2)).sqrt();
            assert!(d <= 0.2 + 1e-3, "{p0:?} moved {d} m");
        }
    }
    // The same point moves the same way wherever it appears.
    assert_eq!(
        scenario::displace([1.0, 2.0], 0.3, 5),
        scenario::displace([1.0, 2.0], 0.3, 5)
    );
    // build_world applies a pending perturbation; the field survives TOML.
    assert_eq!(build_world(&sc).bounds(), build_world(&a).bounds());
    let back = scenario::parse(&sc.to_toml(), "perturbed").unwrap();
    assert_eq!(back, sc);
    assert!(
        !a.to_toml().contains("perturb ="),
        "applied scenes do not write it"
    );
    sc.perturb = 0.7;
    let problems = scenario::validate(&sc);
    assert!(problems.iter().any(|p| p.path == "perturb"), "{problems:?}");
}

/// A group's start and goal as points.
fn ends(g: &flockform::scenario::ResolvedGroup) -> (Vec2, Vec2) {
    let [sx, sy] = g.start.position;
    let [gx, gy] = g.goal.position;
    (v2(sx, sy), v2(gx, gy))
}

/// `meet` head-on: two formations face each other along a field exactly
/// `width` wide, the second path shifted by `offset` of the room left
/// beside the formation.
#[test]
fn meet_head_on_faces_two_formations_in_a_field_of_the_width() {
    for (width, offset) in [(5.0, 0.0), (3.0, 1.0), (8.0, -0.5)] {
        let sc = scenario::generate(
            "meet",
            &[
                p("layout", "0"),
                p("width", &width.to_string()),
                p("offset", &offset.to_string()),
            ],
            1,
        )
        .unwrap();
        let groups = sc.groups();
        assert_eq!(groups.len(), 2);
        let ((s0, g0), (s1, g1)) = (ends(&groups[0]), ends(&groups[1]));
        assert_eq!((s0.y, g0.y), (0.0, 0.0));
        assert_eq!(s1.y, g1.y);
        let shift = offset * (width - 2.0 - 0.4) / 2.0;
        assert!((s1.y - shift).abs() < 1e-4, "{} vs {shift}", s1.y);
        assert_eq!((s0.x, g0.x, s1.x, g1.x), (-7.0, 7.0, 7.0, -7.0));
        assert_eq!(groups[0].start.heading_deg, 0.0);
        assert_eq!(groups[1].start.heading_deg, 180.0);
        let world = build_world(&sc);
        let across =
            free(&world, Vec2::ZERO, v2(0.0, 1.0)) + free(&world, Vec2::ZERO, v2(0.0, -1.0));
        assert!((across - width).abs() < 1e-9, "{across} vs {width}");
    }
}

/// `meet` crossing and k-way: every path passes the meeting point (or its
/// documented shift), crossing at `angle_deg`; k-way has `formations`
/// formations evenly around the circle; a post sits at the centre.
#[test]
fn meet_paths_cross_at_the_angle_and_pass_the_centre() {
    let sc = scenario::generate(
        "meet",
        &[
            p("layout", "1"),
            p("angle_deg", "60"),
            p("post_radius", "0.5"),
        ],
        1,
    )
    .unwrap();
    let groups = sc.groups();
    let ((s0, g0), (s1, g1)) = (ends(&groups[0]), ends(&groups[1]));
    let (d0, d1) = ((g0 - s0).normalize(), (g1 - s1).normalize());
    assert!((d0.dot(d1) - 60f64.to_radians().cos()).abs() < 1e-4);
    assert!(((s1 + g1) / 2.0).length() < 1e-4);
    assert!(build_world(&sc).inside_obstacle(v2(0.45, 0.0)));
    for k in [2, 3, 4, 6] {
        let sc = scenario::generate(
            "meet",
            &[p("layout", "2"), p("formations", &k.to_string())],
            1,
        )
        .unwrap();
        let groups = sc.groups();
        assert_eq!(groups.len(), k);
        for (i, g) in groups.iter().enumerate() {
            let (s, e) = ends(g);
            assert!(((s + e) / 2.0).length() < 1e-4, "way {i} passes the centre");
            assert!((s.length() - 7.0).abs() < 1e-3);
            let bearing = (-s).y.atan2((-s).x).to_degrees().rem_euclid(360.0);
            assert!(
                (bearing - 360.0 * i as f64 / k as f64).abs() < 0.01,
                "{bearing}"
            );
        }
        assert!(
            !build_world(&sc).inside_obstacle(Vec2::ZERO),
            "no post by default"
        );
    }
}

/// `meet` merge: the branches converge on the mouth of a corridor exactly
/// `width` wide, and the goals lie beyond it side by side.
#[test]
fn meet_merge_branches_into_a_corridor_of_the_width() {
    for (k, width) in [(2, 2.4), (3, 3.0)] {
        let sc = scenario::generate(
            "meet",
            &[
                p("layout", "3"),
                p("formations", &k.to_string()),
                p("width", &width.to_string()),
            ],
            1,
        )
        .unwrap();
        let groups = sc.groups();
        assert_eq!(groups.len(), k);
        let world = build_world(&sc);
        let mid = v2(2.0, 0.0);
        let across = free(&world, mid, v2(0.0, 1.0)) + free(&world, mid, v2(0.0, -1.0));
        assert!((across - width).abs() < 1e-9, "{across} vs {width}");
        assert!(world.inside_obstacle(v2(2.0, width / 2.0 + 0.1)));
        for g in &groups {
            let (s, e) = ends(g);
            assert!(s.x < 0.0 && (s.length() - 7.0).abs() < 1e-3, "start {s}");
            assert!(e.x > 4.0, "goal {e} beyond the corridor");
            // Headed at the mouth.
            let h = g.start.heading_deg.to_radians();
            assert!(v2(h.cos(), h.sin()).dot(-s.normalize()) > 0.9999);
        }
    }
}

/// `meet`'s rules refuse what would not fit, naming both parameters.
#[test]
fn meet_refuses_layouts_that_do_not_fit() {
    for params in [
        vec![
            p("layout", "0"),
            p("width", "2.4"),
            p("per_formation", "30"),
        ],
        vec![p("layout", "1"), p("angle_deg", "30"), p("travel", "5")],
        vec![p("layout", "3"), p("formations", "6"), p("angle_deg", "30")],
        vec![p("layout", "3"), p("travel", "5"), p("angle_deg", "150")],
    ] {
        match scenario::generate("meet", &params, 1) {
            Err(ScenarioError::BadParam { reason, .. }) => {
                assert!(reason.contains("break the rule"), "{reason}")
            }
            other => panic!("{params:?}: {other:?}"),
        }
    }
}
