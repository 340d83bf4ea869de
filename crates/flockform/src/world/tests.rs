//! Tests of the world: obstacle lowering, ray casts against each obstacle
//! kind, the boundary, containment, and the uniform-grid index (cost and
//! agreement with brute force).

use super::*;
use crate::geometry::{EPS, point_in_polygon, ray_circle, ray_polygon, ray_segment};
use crate::math::{Aabb, PI, Real, Vec2, rotate, unit, v2};
use proptest::prelude::*;

#[track_caller]
fn assert_hit(got: Option<Real>, want: Real, tol: Real) {
    match got {
        Some(t) => assert!((t - want).abs() <= tol, "hit at {t}, want {want}"),
        None => panic!("expected a hit at {want}, got None"),
    }
}

fn bounds(h: Real) -> Aabb {
    Aabb {
        min: v2(-h, -h),
        max: v2(h, h),
    }
}

fn world(obstacles: &[Obstacle]) -> World {
    World::new(bounds(5.0), obstacles)
}

/// Brute force over every lowered primitive, without the grid.
fn brute_ray(w: &World, o: Vec2, d: Vec2, max: Real) -> Option<Real> {
    if !w.bounds().contains(o) {
        return Some(0.0);
    }
    let b = w.bounds();
    let c = [b.min, v2(b.max.x, b.min.y), b.max, v2(b.min.x, b.max.y)];
    let mut best: Option<Real> = None;
    let mut take = |t: Option<Real>| {
        if let Some(t) = t
            && t <= max
            && best.is_none_or(|b| t < b)
        {
            best = Some(t);
        }
    };
    for i in 0..4 {
        take(ray_segment(o, d, &Segment::new(c[i], c[(i + 1) % 4])));
    }
    for p in w.polygons() {
        take(ray_polygon(o, d, p));
    }
    for c in w.circles() {
        take(ray_circle(o, d, c));
    }
    best
}

fn brute_inside(w: &World, p: Vec2) -> bool {
    !w.bounds().contains(p)
        || w.polygons().iter().any(|q| point_in_polygon(p, q))
        || w.circles().iter().any(|c| (p - c.c).length() <= c.r)
}

// ---------------------------------------------------------------- lowering

#[test]
fn lowering_counts() {
    let w = world(&[
        Obstacle::Polygon(vec![v2(0.0, 0.0), v2(1.0, 0.0), v2(0.0, 1.0)]),
        Obstacle::Wall {
            points: vec![v2(-2.0, 0.0), v2(-2.0, 1.0), v2(-1.0, 1.0)],
            thickness: 0.1,
        },
        Obstacle::Circle {
            center: v2(2.0, 2.0),
            radius: 0.3,
        },
        Obstacle::Rectangle {
            center: v2(-3.0, -3.0),
            size: v2(1.0, 0.5),
            angle: 0.3,
        },
    ]);
    // Triangle, two wall rectangles, one rectangle.
    assert_eq!(w.polygons().len(), 4);
    // Circle and one wall joint.
    assert_eq!(w.circles().len(), 2);
    // 3 + 4 + 4 + 4 polygon edges and the boundary's 4 sides.
    assert_eq!(w.primitive_counts(), (19, 2));
    assert_eq!(w.bounds(), bounds(5.0));
    let joint = w
        .circles()
        .iter()
        .find(|c| c.c == v2(-2.0, 1.0))
        .expect("joint disc");
    assert_eq!(joint.r, 0.05);
}

#[test]
fn degenerate_walls_lower_to_discs() {
    // A single point, or repeated points, is a disc of the wall's thickness.
    let w = world(&[
        Obstacle::Wall {
            points: vec![v2(1.0, 1.0)],
            thickness: 0.2,
        },
        Obstacle::Wall {
            points: vec![v2(2.0, 1.0), v2(2.0, 1.0)],
            thickness: 0.2,
        },
    ]);
    assert!(w.polygons().is_empty());
    assert_eq!(w.circles().len(), 2);
    assert_hit(w.ray_cast(v2(0.0, 1.0), v2(1.0, 0.0), 5.0), 0.9, 1e-12);
    assert_hit(w.ray_cast(v2(2.0, 0.0), v2(0.0, 1.0), 5.0), 0.9, 1e-12);
    // An empty point list lowers to nothing (instead of panicking).
    let e = world(&[Obstacle::Wall {
        points: vec![],
        thickness: 0.2,
    }]);
    assert_eq!(e.primitive_counts(), (4, 0));
}

#[test]
fn rectangle_corners_follow_rotation() {
    let w = world(&[Obstacle::Rectangle {
        center: v2(1.0, 2.0),
        size: v2(2.0, 0.5),
        angle: PI / 2.0,
    }]);
    let p = &w.polygons()[0];
    // Rotated by 90°: 0.5 wide in x, 2 tall in y.
    let b = p.aabb();
    assert!((b.min - v2(0.75, 1.0)).length() < 1e-12, "{b:?}");
    assert!((b.max - v2(1.25, 3.0)).length() < 1e-12, "{b:?}");
    assert!((crate::geometry::polygon_area(&p.pts).abs() - 1.0).abs() < 1e-12);
}

// ---------------------------------------------------------------- ray casts per obstacle kind

#[test]
fn ray_hits_polygon_obstacle() {
    let w = world(&[Obstacle::Polygon(vec![
        v2(1.0, -1.0),
        v2(2.0, 0.0),
        v2(1.0, 1.0),
    ])]);
    assert_hit(w.ray_cast(Vec2::ZERO, v2(1.0, 0.0), 4.0), 1.0, 1e-12);
    // Along the diagonal towards the apex (2, 0) from (3, 1): hits the edge (2,0)-(1,1)... at the apex.
    assert_hit(
        w.ray_cast(v2(3.0, 1.0), v2(-1.0, -1.0).normalize(), 4.0),
        (2.0 as Real).sqrt(),
        1e-12,
    );
    // Missing above it reaches the boundary instead.
    assert_hit(w.ray_cast(v2(0.0, 1.5), v2(1.0, 0.0), 10.0), 5.0, 1e-12);
    // Out of range.
    assert_eq!(w.ray_cast(Vec2::ZERO, v2(1.0, 0.0), 0.99), None);
    assert_hit(w.ray_cast(Vec2::ZERO, v2(1.0, 0.0), 1.0), 1.0, 1e-12);
}

#[test]
fn ray_hits_thick_wall_faces() {
    let w = world(&[Obstacle::Wall {
        points: vec![v2(-1.0, 1.0), v2(1.0, 1.0)],
        thickness: 0.1,
    }]);
    // Perpendicular onto the near face at y = 0.95.
    assert_hit(w.ray_cast(Vec2::ZERO, v2(0.0, 1.0), 4.0), 0.95, 1e-12);
    assert_hit(w.ray_cast(v2(0.5, 2.0), v2(0.0, -1.0), 4.0), 0.95, 1e-12);
    // Along the axis onto the end face at x = -1 (flat ends, no end caps).
    assert_hit(w.ray_cast(v2(-3.0, 1.0), v2(1.0, 0.0), 4.0), 2.0, 1e-12);
    // Just past the end: the boundary.
    assert_hit(w.ray_cast(v2(1.01, 0.0), v2(0.0, 1.0), 10.0), 5.0, 1e-12);
}

#[test]
fn bent_wall_round_joint_closes_the_outer_corner() {
    // An L: along x to the joint (1, 0), then up. Thickness 0.1 (h = 0.05).
    let h = 0.05;
    let w = world(&[Obstacle::Wall {
        points: vec![v2(-1.0, 0.0), v2(1.0, 0.0), v2(1.0, 2.0)],
        thickness: 2.0 * h,
    }]);
    // A ray from outside the bend aimed at the outer corner (1 + h, −h) and
    // on at the joint: the two rectangles alone leave a notch there, which
    // the joint disc fills; the ray stops on the disc, h before the joint.
    let o = v2(2.0, -1.0);
    let d = (v2(1.0, 0.0) - o).normalize();
    assert!(
        ((v2(1.0 + h, -h) - o).normalize() - d).length() < 1e-12,
        "aimed at the corner"
    );
    assert_hit(w.ray_cast(o, d, 4.0), (2.0 as Real).sqrt() - h, 1e-12);
    // Without the joint disc the ray would have reached the joint itself.
    let bare = World::new(
        bounds(5.0),
        &w.polygons()
            .iter()
            .map(|p| Obstacle::Polygon(p.pts.clone()))
            .collect::<Vec<_>>(),
    );
    assert_hit(bare.ray_cast(o, d, 4.0), (2.0 as Real).sqrt(), 1e-12);
    // Rays fanned around the outer corner all stop within h of the joint.
    for k in 0..=40 {
        let a = -PI / 2.0 + PI / 2.0 * k as Real / 40.0; // from below to the right
        let o = v2(1.0, 0.0) + unit(a) * 1.0;
        let t = w.ray_cast(o, -unit(a), 4.0).expect("hit");
        assert!((t - (1.0 - h)).abs() < 1e-9, "angle {a}: {t}");
    }
    // Inner corner: a ray from inside the L towards the joint hits a face.
    assert_hit(w.ray_cast(v2(0.5, 0.5), v2(1.0, 0.0), 4.0), 0.5 - h, 1e-12);
    assert_hit(w.ray_cast(v2(0.5, 0.5), v2(0.0, -1.0), 4.0), 0.5 - h, 1e-12);
}

#[test]
fn ray_hits_rotated_rectangle() {
    let w = world(&[Obstacle::Rectangle {
        center: v2(2.0, 0.0),
        size: v2(1.0, 1.0),
        angle: PI / 4.0,
    }]);
    // A diamond: its left vertex is at 2 − √2/2.
    let half_diag = (0.5 as Real).sqrt();
    assert_hit(
        w.ray_cast(Vec2::ZERO, v2(1.0, 0.0), 4.0),
        2.0 - half_diag,
        1e-12,
    );
    // From above onto the top vertex.
    assert_hit(
        w.ray_cast(v2(2.0, 2.0), v2(0.0, -1.0), 4.0),
        2.0 - half_diag,
        1e-12,
    );
    // Perpendicular onto a face: the face's distance from the centre is 0.5.
    let n = unit(PI / 4.0 + PI); // outward normal of the face towards (-1,-1)
    assert_hit(w.ray_cast(v2(2.0, 0.0) + n * 1.5, -n, 4.0), 1.0, 1e-12);
    // Non-square, rotated 30°: its long axis.
    let r = world(&[Obstacle::Rectangle {
        center: Vec2::ZERO,
        size: v2(2.0, 0.4),
        angle: PI / 6.0,
    }]);
    let along = unit(PI / 6.0);
    assert_hit(r.ray_cast(along * 3.0, -along, 4.0), 2.0, 1e-12);
    let across = rotate(along, PI / 2.0);
    assert_hit(r.ray_cast(across * 3.0, -across, 4.0), 2.8, 1e-12);
}

#[test]
fn ray_hits_circle_obstacle() {
    let w = world(&[Obstacle::Circle {
        center: v2(0.0, 2.0),
        radius: 0.5,
    }]);
    assert_hit(w.ray_cast(Vec2::ZERO, v2(0.0, 1.0), 4.0), 1.5, 1e-12);
    // Tangent-ish miss goes on to the boundary.
    assert_hit(w.ray_cast(v2(0.51, 0.0), v2(0.0, 1.0), 10.0), 5.0, 1e-12);
    // Off-centre hit: chord geometry, x = 0.3 → y = 2 − 0.4.
    assert_hit(w.ray_cast(v2(0.3, 0.0), v2(0.0, 1.0), 4.0), 1.6, 1e-12);
}

#[test]
fn ray_hits_boundary() {
    let w = World::new(
        Aabb {
            min: v2(-1.0, -2.0),
            max: v2(3.0, 4.0),
        },
        &[],
    );
    let o = v2(0.5, 0.5);
    assert_hit(w.ray_cast(o, v2(1.0, 0.0), 10.0), 2.5, 1e-12);
    assert_hit(w.ray_cast(o, v2(-1.0, 0.0), 10.0), 1.5, 1e-12);
    assert_hit(w.ray_cast(o, v2(0.0, 1.0), 10.0), 3.5, 1e-12);
    assert_hit(w.ray_cast(o, v2(0.0, -1.0), 10.0), 2.5, 1e-12);
    // Diagonal to the corner region: x reaches 3 at t = 2.5√2 before y reaches 4.
    assert_hit(
        w.ray_cast(o, v2(1.0, 1.0).normalize(), 10.0),
        2.5 * (2.0 as Real).sqrt(),
        1e-12,
    );
    assert_eq!(w.ray_cast(o, v2(1.0, 0.0), 2.4), None);
    // From outside the boundary: inside an obstacle.
    assert_eq!(w.ray_cast(v2(5.0, 0.0), v2(1.0, 0.0), 1.0), Some(0.0));
    assert_eq!(w.ray_cast(v2(5.0, 0.0), v2(-1.0, 0.0), 10.0), Some(0.0));
}

#[test]
fn rays_from_inside_obstacles_report_zero() {
    // A polygon much larger than a grid cell and than the ray's range.
    let big = Obstacle::Polygon(vec![
        v2(-2.0, -2.0),
        v2(2.0, -2.0),
        v2(2.0, 2.0),
        v2(-2.0, 2.0),
    ]);
    let w = world(&[
        big,
        Obstacle::Circle {
            center: v2(3.5, 3.5),
            radius: 0.5,
        },
    ]);
    let d = v2(1.0, 0.0);
    assert!(w.inside_obstacle(v2(0.1, 0.1)), "deep inside a big polygon");
    assert_eq!(w.ray_cast(v2(0.1, 0.1), d, 0.3), Some(0.0));
    assert_eq!(w.ray_cast(v2(0.1, 0.1), d, 4.0), Some(0.0));
    assert_eq!(w.ray_cast(v2(1.9, 0.0), d, 4.0), Some(0.0));
    assert_eq!(w.ray_cast(v2(2.0, 0.0), d, 4.0), Some(0.0), "on the edge");
    assert_eq!(
        w.ray_cast(v2(3.5, 3.2), d, 4.0),
        Some(0.0),
        "inside the disc"
    );
    // The same through query + ray_cast_in.
    let mut c = Candidates::default();
    w.query(&Aabb::around(v2(0.1, 0.1), 0.3), &mut c);
    assert_eq!(w.ray_cast_in(&c, v2(0.1, 0.1), d, 0.3), Some(0.0));
    // Just outside: a real distance.
    assert_hit(w.ray_cast(v2(2.1, 0.0), -d, 4.0), 0.1, 1e-12);
}

#[test]
fn inside_obstacle_cases() {
    let w = world(&[
        Obstacle::Polygon(vec![
            v2(-3.0, -3.0),
            v2(3.0, -3.0),
            v2(3.0, -2.0),
            v2(-3.0, -2.0),
        ]),
        Obstacle::Wall {
            points: vec![v2(-1.0, 1.0), v2(1.0, 1.0), v2(1.0, 3.0)],
            thickness: 0.1,
        },
        Obstacle::Circle {
            center: v2(-3.0, 3.0),
            radius: 0.5,
        },
    ]);
    for p in [
        v2(0.0, -2.5),
        v2(2.9, -2.9),
        v2(0.0, 1.04),
        v2(1.0, 2.0),
        v2(1.03, 0.97),
        v2(-3.0, 3.4),
    ] {
        assert!(w.inside_obstacle(p), "{p}");
    }
    for p in [
        Vec2::ZERO,
        v2(0.0, 1.06),
        v2(1.04, 0.96),
        v2(-3.0, 3.6),
        v2(4.9, 4.9),
    ] {
        assert!(!w.inside_obstacle(p), "{p}");
    }
    assert!(
        w.inside_obstacle(v2(5.1, 0.0)) && w.inside_obstacle(v2(0.0, -7.0)),
        "outside the boundary"
    );
}

#[test]
fn ellipse_overlaps_world() {
    let big = Obstacle::Polygon(vec![
        v2(-4.0, -4.0),
        v2(0.0, -4.0),
        v2(0.0, 0.0),
        v2(-4.0, 0.0),
    ]);
    let w = world(&[
        big,
        Obstacle::Circle {
            center: v2(2.0, 2.0),
            radius: 0.2,
        },
    ]);
    let body = |x: Real, y: Real| Ellipse {
        c: v2(x, y),
        a: 0.05,
        b: 0.03,
        rot: 0.2,
    };
    assert!(!w.ellipse_overlaps(&body(1.0, 1.0)), "free space");
    assert!(w.ellipse_overlaps(&body(0.02, -1.0)), "straddling an edge");
    assert!(
        w.ellipse_overlaps(&body(-2.0, -2.0)),
        "wholly inside a big polygon"
    );
    assert!(
        w.ellipse_overlaps(&body(2.0, 2.22)),
        "touching into the disc"
    );
    assert!(!w.ellipse_overlaps(&body(2.0, 2.3)), "near the disc");
    assert!(w.ellipse_overlaps(&body(4.98, 1.0)), "through the boundary");
    assert!(w.ellipse_overlaps(&body(6.0, 1.0)), "outside the boundary");
}

// ---------------------------------------------------------------- grid

#[test]
fn grid_cells() {
    let g = Grid::new(
        Aabb {
            min: v2(0.0, 0.0),
            max: v2(1.0, 0.5),
        },
        0.25,
    );
    assert_eq!(g.len(), 8);
    assert!(!g.is_empty());
    assert_eq!(g.cell(), 0.25);
    assert_eq!(g.cell_of(0.1, 0.1), 0);
    assert_eq!(g.cell_of(0.3, 0.1), 1);
    assert_eq!(g.cell_of(0.1, 0.3), 4);
    assert_eq!(g.cell_of(0.99, 0.49), 7);
    // Clamped outside.
    assert_eq!(g.cell_of(-5.0, -5.0), 0);
    assert_eq!(g.cell_of(5.0, 5.0), 7);
    assert_eq!(g.cell_of(Real::NAN, 0.3), 4);
    let mut seen = Vec::new();
    g.for_cells(
        &Aabb {
            min: v2(0.3, 0.1),
            max: v2(0.6, 0.3),
        },
        |c| seen.push(c),
    );
    assert_eq!(seen, vec![1, 2, 5, 6]);
    seen.clear();
    g.for_cells(
        &Aabb {
            min: v2(-9.0, -9.0),
            max: v2(9.0, 9.0),
        },
        |c| seen.push(c),
    );
    assert_eq!(seen, (0..8).collect::<Vec<_>>());
    // A huge area caps the number of cells by coarsening them.
    let huge = Grid::new(
        Aabb {
            min: v2(0.0, 0.0),
            max: v2(1.0e4, 1.0e4),
        },
        0.25,
    );
    assert!(huge.len() <= 4_000_000 && huge.cell() > 0.25);
}

#[test]
fn query_is_sorted_deduplicated_and_local() {
    let w = world(&[
        Obstacle::Polygon(vec![
            v2(-0.1, -0.1),
            v2(0.1, -0.1),
            v2(0.1, 0.1),
            v2(-0.1, 0.1),
        ]),
        Obstacle::Circle {
            center: v2(3.0, 3.0),
            radius: 0.1,
        },
    ]);
    let mut c = Candidates::default();
    // A query spanning several cells sees the square's edges once each.
    w.query(&Aabb::around(Vec2::ZERO, 0.6), &mut c);
    assert_eq!(c.edges, vec![0, 1, 2, 3]);
    assert!(c.discs.is_empty());
    assert_eq!(c.len(), 4);
    // Far from everything: nothing.
    w.query(&Aabb::around(v2(-2.0, 2.0), 0.1), &mut c);
    assert!(c.is_empty(), "{c:?}");
    // Near the disc only, and `out` is cleared first.
    w.query(&Aabb::around(v2(3.0, 3.2), 0.05), &mut c);
    assert_eq!((c.edges.len(), c.discs.clone()), (0, vec![0]));
}

fn far_obstacles(n: usize) -> Vec<Obstacle> {
    // Spread over the ring 20–45 m from the origin, all kinds.
    (0..n)
        .map(|i| {
            let a = i as Real * 2.399_963; // golden angle
            let c = unit(a) * (20.0 + 25.0 * (i as Real / n as Real));
            match i % 4 {
                0 => Obstacle::Circle {
                    center: c,
                    radius: 0.3,
                },
                1 => Obstacle::Rectangle {
                    center: c,
                    size: v2(0.5, 0.2),
                    angle: a,
                },
                2 => Obstacle::Wall {
                    points: vec![c, c + v2(0.4, 0.0), c + v2(0.4, 0.4)],
                    thickness: 0.02,
                },
                _ => Obstacle::Polygon(vec![c, c + v2(0.3, 0.0), c + v2(0.0, 0.3)]),
            }
        })
        .collect()
}

#[test]
fn candidate_count_is_independent_of_far_obstacles() {
    let near = Obstacle::Rectangle {
        center: v2(0.3, 0.0),
        size: v2(0.2, 0.2),
        angle: 0.4,
    };
    let b = bounds(50.0);
    let mut one = vec![near.clone()];
    one.extend(far_obstacles(1));
    let mut many = vec![near];
    many.extend(far_obstacles(1000));
    let (w1, w1000) = (World::new(b, &one), World::new(b, &many));
    assert!(
        w1000.primitive_counts().0 > 2000,
        "the big world really is big"
    );
    let area = Aabb::around(Vec2::ZERO, 0.5);
    let (mut c1, mut c1000) = (Candidates::default(), Candidates::default());
    w1.query(&area, &mut c1);
    w1000.query(&area, &mut c1000);
    assert_eq!(c1.len(), 4, "the near rectangle's edges");
    assert_eq!(c1.len(), c1000.len());
    assert_eq!(c1.edges, c1000.edges);
    // And the answers agree.
    for k in 0..16 {
        let d = unit(k as Real * PI / 8.0);
        assert_eq!(
            w1.ray_cast_in(&c1, Vec2::ZERO, d, 0.5),
            w1000.ray_cast_in(&c1000, Vec2::ZERO, d, 0.5)
        );
    }
}

// ---------------------------------------------------------------- properties

/// A random cluttered world in a 4 m × 4 m box, every obstacle kind.
fn cluttered_world() -> impl Strategy<Value = World> {
    let obstacle = (
        0usize..4,
        -2.0..2.0,
        -2.0..2.0,
        0.02..0.6,
        0.005..0.3,
        -PI..PI,
        -PI..PI,
    )
        .prop_map(|(kind, x, y, s, t, a1, a2)| {
            let c = v2(x, y);
            match kind {
                0 => Obstacle::Circle {
                    center: c,
                    radius: t,
                },
                1 => Obstacle::Rectangle {
                    center: c,
                    size: v2(s, t),
                    angle: a1,
                },
                2 => Obstacle::Wall {
                    points: vec![c, c + unit(a1) * s, c + unit(a1) * s + unit(a2) * s],
                    thickness: 0.02 + t * 0.1,
                },
                _ => Obstacle::Polygon(vec![c, c + unit(a1) * s, c + unit(a2) * s]),
            }
        });
    proptest::collection::vec(obstacle, 0..40).prop_map(|obs| World::new(bounds(2.0), &obs))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn prop_indexed_ray_cast_matches_brute_force(
        w in cluttered_world(),
        rays in proptest::collection::vec((-2.2..2.2, -2.2..2.2, -PI..PI, 0.0..3.0), 32),
    ) {
        let mut c = Candidates::default();
        for (x, y, a, max) in rays {
            let (o, d) = (v2(x, y), unit(a));
            let got = w.ray_cast(o, d, max);
            let want = brute_ray(&w, o, d, max);
            prop_assert_eq!(got, want, "o = {:?}, d = {:?}, max = {}", o, d, max);
            // The explicit query + cast path agrees, for a larger query area too.
            w.query(&Aabb::from_corners(o, o + d * max).inflate(0.3), &mut c);
            prop_assert_eq!(w.ray_cast_in(&c, o, d, max), want);
            prop_assert_eq!(w.inside_obstacle(o), brute_inside(&w, o), "o = {:?}", o);
        }
    }
}

proptest! {
    #[test]
    fn prop_rays_never_pass_through_a_thin_wall(
        p0 in (-1.5f64..1.5, -1.5f64..1.5), turn in -2.5f64..2.5, heading in -PI..PI, len in 0.2f64..1.5,
        along in 0.0f64..1.0, seg in 0usize..2, back in 0.02f64..2.0, tilt in -1.5f64..1.5,
    ) {
        // A bent wall, 2 cm thick, and a ray aimed at a point of its centre
        // line from somewhere off the wall.
        let h: Real = 0.01;
        let a = v2(p0.0, p0.1);
        let b = a + unit(heading) * len;
        let c = b + unit(heading + turn) * len;
        let w = World::new(bounds(5.0), &[Obstacle::Wall { points: vec![a, b, c], thickness: 2.0 * h }]);
        let (s0, s1) = if seg == 0 { (a, b) } else { (b, c) };
        let target = s0 + (s1 - s0) * along;
        let normal = crate::math::perp((s1 - s0).normalize());
        let d = rotate(normal, tilt); // within ±86° of the normal
        let o = target - d * (back + h / tilt.cos().abs() + EPS);
        prop_assume!(w.bounds().contains(o) && !w.inside_obstacle(o));
        let t = w.ray_cast(o, d, 10.0);
        let dist: Real = (target - o).length();
        prop_assert!(t.is_some_and(|t| t <= dist + 1e-12), "t = {:?}, centre line at {}", t, dist);
        // From the other side too.
        let o2 = target + d * (back + h / tilt.cos().abs() + EPS);
        if w.bounds().contains(o2) && !w.inside_obstacle(o2) {
            let t2 = w.ray_cast(o2, -d, 10.0);
            prop_assert!(t2.is_some_and(|t| t <= dist + 1e-12), "t = {:?}, centre line at {}", t2, dist);
        }
    }
}

/// The distance from `p` to the nearest edge or disc of `w` by brute
/// force (0 inside an obstacle): what the ring search must find.
fn brute_distance(w: &World, p: Vec2) -> Real {
    if w.inside_obstacle(p) {
        0.0
    } else {
        w.edges
            .iter()
            .map(|e| distance_segment(p, e))
            .chain(w.circles.iter().map(|c| distance_circle(p, c)))
            .fold(Real::INFINITY, Real::min)
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The ring search finds exactly the nearest primitive: the same value
    /// as the minimum over every edge and disc.
    #[test]
    fn prop_ring_distance_matches_brute_force(
        w in cluttered_world(),
        points in proptest::collection::vec((-2.2..2.2, -2.2..2.2, 0.0..3.0), 24),
    ) {
        for (x, y, cap) in points {
            let p = v2(x, y);
            let want = brute_distance(&w, p);
            prop_assert_eq!(w.distance(p), want, "p = {:?}", p);
            prop_assert_eq!(w.distance_capped(p, cap), want.min(cap), "p = {:?}", p);
        }
    }
}

/// A world 200 km across with nothing but two posts far apart: the search
/// starts at the first ring holding a primitive, so it visits a few rings,
/// not the whole grid (issue 11: this took 0.3 s per step).
#[test]
fn distance_search_in_a_huge_sparse_world_is_exact_and_local() {
    let posts = [
        Obstacle::Circle {
            center: v2(500.0, 0.0),
            radius: 1.0,
        },
        Obstacle::Circle {
            center: v2(-90_000.0, 90_000.0),
            radius: 1.0,
        },
    ];
    let w = World::new(Aabb::from_corners(v2(-1e5, -1e5), v2(1e5, 1e5)), &posts);
    assert!((w.distance(v2(0.0, 0.0)) - 499.0).abs() < 1e-9);
    assert!((w.distance(v2(99_990.0, 0.0)) - 10.0).abs() < 1e-9);
    assert_eq!(w.distance_capped(v2(0.0, 0.0), 3.0), 3.0);
    // The ring of the nearest primitive: the post's cell, at about 499 m.
    let cell = w.grid.cell();
    let (nx, _) = w.grid.dims();
    let c = w.grid.cell_of(0.0, 0.0);
    let k0 = w.empty_rings[c] as Real;
    assert!((k0 - 499.0 / cell).abs() <= 2.0, "k0 = {k0}, cell = {cell}");
    assert!(k0 < nx as Real / 10.0);
}

#[test]
fn capped_distance_is_exact_below_the_cap_and_the_cap_above() {
    // A 40 × 40 m box with one post: far from everything at the centre.
    let post = Obstacle::Circle {
        center: v2(10.0, 0.0),
        radius: 0.5,
    };
    let w = World::new(
        Aabb::from_corners(v2(-20.0, -20.0), v2(20.0, 20.0)),
        &[post],
    );
    for p in [v2(0.0, 0.0), v2(9.0, 0.0), v2(-19.0, 3.0), v2(5.0, 5.0)] {
        let d = w.distance(p);
        assert_eq!(w.distance_capped(p, d + 0.1), d, "{p}");
        assert_eq!(w.distance_capped(p, Real::INFINITY), d, "{p}");
        if d > 0.5 {
            assert_eq!(w.distance_capped(p, 0.5), 0.5, "{p}");
        }
    }
    assert!((w.distance(v2(0.0, 0.0)) - 9.5).abs() < 1e-12);
}

#[test]
fn big_concave_polygons_bin_by_perimeter_and_contain_exactly() {
    // A 40 m long diagonal thin wall and a large concave comb polygon.
    let mut comb = vec![v2(-9.0, -9.0), v2(9.0, -9.0), v2(9.0, 9.0)];
    for k in 0..12 {
        let x = 9.0 - 1.5 * k as Real;
        comb.push(v2(x - 0.5, -7.0));
        comb.push(v2(x - 1.0, 9.0));
    }
    comb.push(v2(-9.0, 9.0));
    let obstacles = [
        Obstacle::Wall {
            points: vec![v2(-9.5, -9.5), v2(9.5, 9.5)],
            thickness: 0.05,
        },
        Obstacle::Polygon(comb),
    ];
    let w = World::new(bounds(10.0), &obstacles);
    // Bounding-box binning would put the wall alone in ~6,000 cells.
    let cells_per_m = 1.0 / CELL;
    let perimeter = 2.0 * 27.0 + 4.0 * 18.0 + 24.0 * 16.0 + 4.0 * 20.0;
    assert!(
        (w.binned_entries() as Real) < 12.0 * perimeter * cells_per_m,
        "{} entries",
        w.binned_entries()
    );
    let mut rng = crate::rng::Rng::new(7);
    for _ in 0..20_000 {
        let p = v2(rng.range(-10.2, 10.2), rng.range(-10.2, 10.2));
        assert_eq!(w.inside_obstacle(p), brute_inside(&w, p), "{p:?}");
    }
    // Points on cell borders and on edges.
    for k in 0..400 {
        let p = v2(
            -9.0 + 0.25 * (k % 20) as Real,
            -9.0 + 0.25 * (k / 20) as Real,
        );
        assert_eq!(w.inside_obstacle(p), brute_inside(&w, p), "{p:?}");
    }
}

/// The distance search visits a bounded number of cells whatever the
/// world's size: an empty square box from 10 m to 2.56 km a side, searched
/// from its centre and from points between the centre and a wall (the
/// boundary is the only thing to find: up to 1.28 km away). Exact against
/// brute force over every edge.
#[test]
fn distance_search_visits_a_bounded_number_of_cells_at_any_world_size() {
    let mut most = 0;
    for half in [5.0, 20.0, 80.0, 320.0, 1280.0] {
        let w = World::new(bounds(half), &[]);
        for f in [0.0, 0.1, 0.37, 0.5, 0.71, 0.9, 0.99] {
            for p in [
                v2(f * half, 0.0),
                v2(f * half, 0.6 * f * half),
                v2(-0.3 * half, f * half),
            ] {
                let want = w
                    .edges
                    .iter()
                    .map(|e| distance_segment(p, e))
                    .fold(Real::INFINITY, Real::min);
                let (d, visited) = w.distance_search(p, Real::INFINITY);
                assert_eq!(d, want, "half {half}, p {p}");
                most = most.max(visited);
            }
        }
    }
    // A search on the base grid alone visits about 8 k² cells k rings out
    // (thousands here: the largest box's centre is 640 rings out).
    assert!(most <= 64, "visited up to {most} cells");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Far from everything the search runs on a coarse level: in a 120 m
    /// box with obstacles scattered or crowded into a cluster 5 m across
    /// (coarse cells too full to compare directly, searched through their
    /// children) it still finds exactly the nearest primitive, capped or
    /// not.
    #[test]
    fn prop_coarse_distance_search_matches_brute_force(
        obstacles in proptest::collection::vec(
            (0usize..4, -55.0..55.0, -55.0..55.0, 0.05..3.0, 0.05..2.0, -PI..PI), 0..30),
        points in proptest::collection::vec((-59.9..59.9, -59.9..59.9, 0.0..80.0), 24),
    ) {
        let obs: Vec<Obstacle> = obstacles
            .iter()
            .map(|&(kind, x, y, s, t, a)| {
                // Kinds 2 and 3: the cluster near (30, -20), smaller.
                let (c, s, t) = if kind >= 2 {
                    (v2(30.0 + x / 22.0, -20.0 + y / 22.0), s / 4.0, t / 4.0)
                } else {
                    (v2(x, y), s, t)
                };
                if kind % 2 == 0 {
                    Obstacle::Circle { center: c, radius: t }
                } else {
                    Obstacle::Rectangle { center: c, size: v2(s, t), angle: a }
                }
            })
            .collect();
        let w = World::new(bounds(60.0), &obs);
        for (x, y, cap) in points {
            let p = v2(x, y);
            let want = brute_distance(&w, p);
            prop_assert_eq!(w.distance(p), want, "p = {:?}", p);
            prop_assert_eq!(w.distance_capped(p, cap), want.min(cap), "p = {:?}", p);
        }
    }
}
