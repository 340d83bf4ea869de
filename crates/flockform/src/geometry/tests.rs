//! Known-answer, degenerate-case and brute-force property tests for the
//! shapes and queries of [`crate::geometry`].

use super::*;
use crate::math::{PI, Real, TAU, Vec2, rotate, unit, v2};
use proptest::prelude::*;

fn close(a: Real, b: Real, tol: Real) -> bool {
    (a - b).abs() <= tol
}

#[track_caller]
fn assert_close(a: Real, b: Real, tol: Real) {
    assert!(close(a, b, tol), "{a} != {b} (tol {tol})");
}

#[track_caller]
fn assert_vclose(a: Vec2, b: Vec2, tol: Real) {
    assert!((a - b).length() <= tol, "{a} != {b} (tol {tol})");
}

#[track_caller]
fn assert_hit(got: Option<Real>, want: Real, tol: Real) {
    match got {
        Some(t) => assert_close(t, want, tol),
        None => panic!("expected a hit at {want}, got None"),
    }
}

fn square(c: Vec2, h: Real) -> Polygon {
    Polygon {
        pts: vec![c + v2(-h, -h), c + v2(h, -h), c + v2(h, h), c + v2(-h, h)],
    }
}

/// A concave "U" (counter-clockwise): 3 × 3 with a 1 × 2 notch cut from the top middle.
fn u_shape() -> Polygon {
    Polygon {
        pts: vec![
            v2(0.0, 0.0),
            v2(3.0, 0.0),
            v2(3.0, 3.0),
            v2(2.0, 3.0),
            v2(2.0, 1.0),
            v2(1.0, 1.0),
            v2(1.0, 3.0),
            v2(0.0, 3.0),
        ],
    }
}

// ---------------------------------------------------------------- shapes

#[test]
fn segment_length_and_aabb() {
    let s = Segment::new(v2(1.0, 2.0), v2(4.0, -2.0));
    assert_close(s.length(), 5.0, 1e-15);
    let b = s.aabb();
    assert_eq!(b.min, v2(1.0, -2.0));
    assert_eq!(b.max, v2(4.0, 2.0));
    let p = Segment::new(v2(1.0, 1.0), v2(1.0, 1.0));
    assert_eq!(p.length(), 0.0);
    assert_eq!(p.aabb().min, p.aabb().max);
}

#[test]
fn ellipse_frames_and_points() {
    let e = Ellipse {
        c: v2(1.0, 2.0),
        a: 3.0,
        b: 1.0,
        rot: PI / 2.0,
    };
    // The a axis points along +y.
    assert_vclose(e.to_unit(v2(1.0, 5.0)), v2(1.0, 0.0), 1e-12);
    assert_vclose(e.to_unit(v2(0.0, 2.0)), v2(0.0, 1.0), 1e-12);
    assert_vclose(e.dir_to_unit(v2(0.0, 3.0)), v2(1.0, 0.0), 1e-12);
    assert_vclose(e.dir_to_unit(v2(-2.0, 0.0)), v2(0.0, 2.0), 1e-12);
    assert_vclose(e.param_point(0.0), v2(1.0, 5.0), 1e-12);
    assert_vclose(e.param_point(PI / 2.0), v2(0.0, 2.0), 1e-12);
    assert_vclose(e.boundary_point(0.0), v2(1.0, 5.0), 1e-12);
    assert_vclose(e.boundary_point(PI), v2(1.0, -1.0), 1e-12);
    assert_vclose(e.boundary_point(PI / 2.0), v2(0.0, 2.0), 1e-12);
    // boundary_point(beta) lies on the boundary, in body direction beta.
    for k in 0..37 {
        let beta = k as Real * 0.17;
        let q = e.boundary_point(beta);
        assert_close(e.to_unit(q).length(), 1.0, 1e-12);
        let local = rotate(q - e.c, -e.rot);
        assert_close(
            crate::math::wrap_angle(local.y.atan2(local.x) - beta),
            0.0,
            1e-9,
        );
    }
    assert!(e.contains(e.c));
    assert!(e.contains(v2(1.0, 4.9)));
    assert!(!e.contains(v2(1.0, 5.1)));
    assert!(!e.contains(v2(2.1, 2.0)));
    assert!(e.contains(v2(1.9, 2.0)));
}

#[test]
fn ellipse_radius_known_values() {
    assert_close(ellipse_radius(3.0, 1.0, 0.0), 3.0, 1e-15);
    assert_close(ellipse_radius(3.0, 1.0, PI / 2.0), 1.0, 1e-15);
    assert_close(ellipse_radius(3.0, 1.0, PI), 3.0, 1e-15);
    assert_close(ellipse_radius(2.0, 2.0, 0.7), 2.0, 1e-15);
    // At 45°: ab / sqrt((a² + b²) / 2).
    assert_close(
        ellipse_radius(3.0, 1.0, PI / 4.0),
        3.0 / (5.0 as Real).sqrt(),
        1e-14,
    );
}

#[test]
fn ellipse_aabb_is_exact() {
    for &(a, b, rot) in &[
        (3.0, 1.0, 0.0),
        (3.0, 1.0, PI / 2.0),
        (0.05, 0.02, 0.3),
        (1.0, 2.0, -1.1),
    ] {
        let e = Ellipse {
            c: v2(0.5, -0.25),
            a,
            b,
            rot,
        };
        let bx = e.aabb();
        let n = 20_000;
        let mut sampled = crate::math::Aabb::EMPTY;
        for k in 0..n {
            let p = e.param_point(k as Real * TAU / n as Real);
            assert!(bx.inflate(1e-12).contains(p));
            sampled = sampled.include(p);
        }
        // Tight: the sampled extremes reach the box within sampling error.
        let tol = 1e-6 * a.max(b);
        assert_vclose(sampled.min, bx.min, tol);
        assert_vclose(sampled.max, bx.max, tol);
    }
    let axis = Ellipse {
        c: Vec2::ZERO,
        a: 3.0,
        b: 1.0,
        rot: 0.0,
    }
    .aabb();
    assert_vclose(axis.min, v2(-3.0, -1.0), 1e-15);
    assert_vclose(axis.max, v2(3.0, 1.0), 1e-15);
}

#[test]
fn polygon_edges_close_the_loop_and_aabb() {
    let p = Polygon {
        pts: vec![v2(0.0, 0.0), v2(2.0, 0.0), v2(1.0, 3.0)],
    };
    let e: Vec<Segment> = p.edges().collect();
    assert_eq!(e.len(), 3);
    assert_eq!(e[0], Segment::new(v2(0.0, 0.0), v2(2.0, 0.0)));
    assert_eq!(e[2], Segment::new(v2(1.0, 3.0), v2(0.0, 0.0)));
    let b = p.aabb();
    assert_eq!((b.min, b.max), (v2(0.0, 0.0), v2(2.0, 3.0)));
    let l = Polyline { pts: p.pts.clone() };
    let s: Vec<Segment> = l.segments().collect();
    assert_eq!(s.len(), 2, "a polyline is open");
    assert_eq!(s[1], Segment::new(v2(2.0, 0.0), v2(1.0, 3.0)));
}

// ---------------------------------------------------------------- ray_segment

#[test]
fn ray_segment_known_answers() {
    let s = Segment::new(v2(2.0, -1.0), v2(2.0, 1.0));
    assert_hit(ray_segment(Vec2::ZERO, v2(1.0, 0.0), &s), 2.0, 1e-15);
    // t is in units of d.
    assert_hit(ray_segment(Vec2::ZERO, v2(4.0, 0.0), &s), 0.5, 1e-15);
    // Oblique hit at (2, 1): the end point counts.
    assert_hit(
        ray_segment(Vec2::ZERO, v2(2.0, 1.0).normalize(), &s),
        (5.0 as Real).sqrt(),
        1e-12,
    );
    // Just past the end point: miss.
    assert_eq!(
        ray_segment(Vec2::ZERO, v2(2.0, 1.001).normalize(), &s),
        None
    );
    // Pointing away.
    assert_eq!(ray_segment(Vec2::ZERO, v2(-1.0, 0.0), &s), None);
    // Segment orientation does not matter.
    let r = Segment::new(s.b, s.a);
    assert_hit(ray_segment(Vec2::ZERO, v2(1.0, 0.0), &r), 2.0, 1e-15);
    // A zero direction sees nothing.
    assert_eq!(ray_segment(Vec2::ZERO, Vec2::ZERO, &s), None);
}

#[test]
fn ray_segment_starting_on_the_segment_is_zero() {
    let s = Segment::new(v2(-1.0, 0.0), v2(1.0, 0.0));
    for d in [v2(0.0, 1.0), v2(0.0, -1.0), v2(1.0, 1.0), v2(-3.0, 0.5)] {
        assert_eq!(ray_segment(v2(0.25, 0.0), d, &s), Some(0.0), "d = {d}");
        assert_eq!(ray_segment(s.a, d, &s), Some(0.0), "from end, d = {d}");
    }
}

#[test]
fn ray_segment_zero_length() {
    let s = Segment::new(v2(3.0, 4.0), v2(3.0, 4.0));
    // Through the point.
    assert_hit(ray_segment(Vec2::ZERO, v2(0.6, 0.8), &s), 5.0, 1e-12);
    // Near miss.
    assert_eq!(ray_segment(Vec2::ZERO, v2(0.8, 0.6), &s), None);
    assert_eq!(ray_segment(Vec2::ZERO, unit(0.9273 + 1e-6), &s), None);
    // Point behind the origin.
    assert_eq!(ray_segment(Vec2::ZERO, v2(-0.6, -0.8), &s), None);
    // Starting on the point.
    assert_eq!(ray_segment(v2(3.0, 4.0), v2(1.0, 0.0), &s), Some(0.0));
}

#[test]
fn ray_segment_parallel_cases() {
    let s = Segment::new(v2(2.0, 0.0), v2(5.0, 0.0));
    let x = v2(1.0, 0.0);
    // Collinear, segment ahead: hits its nearest end.
    assert_hit(ray_segment(Vec2::ZERO, x, &s), 2.0, 1e-15);
    assert_hit(
        ray_segment(Vec2::ZERO, x, &Segment::new(s.b, s.a)),
        2.0,
        1e-15,
    );
    assert_hit(ray_segment(Vec2::ZERO, 2.0 * x, &s), 1.0, 1e-15);
    // Collinear, origin inside the segment (either direction): 0.
    assert_eq!(ray_segment(v2(3.0, 0.0), x, &s), Some(0.0));
    assert_eq!(ray_segment(v2(3.0, 0.0), -x, &s), Some(0.0));
    // Collinear, segment behind.
    assert_eq!(ray_segment(v2(6.0, 0.0), x, &s), None);
    assert_eq!(ray_segment(Vec2::ZERO, -x, &s), None);
    // Collinear from past the far end looking back: hits the far end.
    assert_hit(ray_segment(v2(6.0, 0.0), -x, &s), 1.0, 1e-15);
    // Parallel, offset (either side, either direction): never.
    for o in [v2(0.0, 1e-6), v2(0.0, -0.5), v2(3.0, 1e-3), v2(7.0, 2.0)] {
        assert_eq!(ray_segment(o, x, &s), None, "o = {o}");
        assert_eq!(ray_segment(o, -x, &s), None, "o = {o}");
    }
    // A tilted collinear case.
    let d = v2(1.0, 2.0).normalize();
    let t = Segment::new(d * 3.0, d * 7.0);
    assert_hit(ray_segment(Vec2::ZERO, d, &t), 3.0, 1e-12);
}

// ---------------------------------------------------------------- ray vs solids

#[test]
fn ray_circle_cases() {
    let c = Circle {
        c: v2(5.0, 0.0),
        r: 1.0,
    };
    assert_hit(ray_circle(Vec2::ZERO, v2(1.0, 0.0), &c), 4.0, 1e-14);
    assert_hit(ray_circle(Vec2::ZERO, v2(0.5, 0.0), &c), 8.0, 1e-13);
    // Inside and on the surface: 0, whatever the direction.
    for d in [v2(1.0, 0.0), v2(-1.0, 0.0), v2(0.0, 1.0)] {
        assert_eq!(ray_circle(v2(5.2, 0.3), d, &c), Some(0.0));
        assert_eq!(ray_circle(v2(4.0, 0.0), d, &c), Some(0.0));
        assert_eq!(ray_circle(v2(5.0, 1.0), d, &c), Some(0.0));
    }
    // Pointing away.
    assert_eq!(ray_circle(Vec2::ZERO, v2(-1.0, 0.0), &c), None);
    assert_eq!(ray_circle(Vec2::ZERO, v2(0.0, 1.0), &c), None);
    // Tangent: touches (5, 1) at distance 5; just outside misses.
    assert_hit(ray_circle(v2(0.0, 1.0), v2(1.0, 0.0), &c), 5.0, 1e-6);
    assert_eq!(ray_circle(v2(0.0, 1.0 + 1e-9), v2(1.0, 0.0), &c), None);
    // Oblique: from (5, -3) towards the centre.
    assert_hit(ray_circle(v2(5.0, -3.0), v2(0.0, 1.0), &c), 2.0, 1e-14);
    // Zero direction outside: nothing.
    assert_eq!(ray_circle(Vec2::ZERO, Vec2::ZERO, &c), None);
}

#[test]
fn ray_ellipse_cases() {
    let e = Ellipse {
        c: Vec2::ZERO,
        a: 2.0,
        b: 1.0,
        rot: 0.0,
    };
    assert_hit(ray_ellipse(v2(-5.0, 0.0), v2(1.0, 0.0), &e), 3.0, 1e-14);
    assert_hit(ray_ellipse(v2(0.0, -5.0), v2(0.0, 1.0), &e), 4.0, 1e-14);
    assert_hit(ray_ellipse(v2(0.0, -5.0), v2(0.0, 2.0), &e), 2.0, 1e-14);
    let r = Ellipse { rot: PI / 2.0, ..e };
    assert_hit(ray_ellipse(v2(-5.0, 0.0), v2(1.0, 0.0), &r), 4.0, 1e-12);
    assert_hit(ray_ellipse(v2(0.0, -5.0), v2(0.0, 1.0), &r), 3.0, 1e-12);
    // Inside / on: 0.
    assert_eq!(ray_ellipse(v2(1.0, 0.2), v2(1.0, 0.0), &e), Some(0.0));
    assert_eq!(ray_ellipse(v2(2.0, 0.0), v2(1.0, 0.0), &e), Some(0.0));
    assert_eq!(ray_ellipse(v2(0.0, -1.0), v2(0.0, -1.0), &e), Some(0.0));
    // Away.
    assert_eq!(ray_ellipse(v2(-5.0, 0.0), v2(-1.0, 0.0), &e), None);
    // Tangent along y = 1 touches (0, 1) at distance 5; y = 1 + 1e-9 misses.
    assert_hit(ray_ellipse(v2(-5.0, 1.0), v2(1.0, 0.0), &e), 5.0, 1e-6);
    assert_eq!(ray_ellipse(v2(-5.0, 1.0 + 1e-9), v2(1.0, 0.0), &e), None);
}

#[test]
fn ray_polygon_cases() {
    let sq = square(v2(3.0, 0.0), 1.0);
    assert_hit(ray_polygon(Vec2::ZERO, v2(1.0, 0.0), &sq), 2.0, 1e-15);
    assert_eq!(ray_polygon(Vec2::ZERO, v2(-1.0, 0.0), &sq), None);
    // Inside, on an edge, on a vertex: 0.
    assert_eq!(ray_polygon(v2(3.5, 0.5), v2(1.0, 0.0), &sq), Some(0.0));
    assert_eq!(ray_polygon(v2(2.0, 0.3), v2(-1.0, 0.0), &sq), Some(0.0));
    assert_eq!(ray_polygon(v2(4.0, 1.0), v2(1.0, 1.0), &sq), Some(0.0));
    // Grazing a vertex: hits (2, 1) at distance sqrt(5).
    assert_hit(
        ray_polygon(Vec2::ZERO, v2(2.0, 1.0).normalize(), &sq),
        (5.0 as Real).sqrt(),
        1e-12,
    );
    // Running along the top edge: hits its near end.
    assert_hit(ray_polygon(v2(0.0, 1.0), v2(1.0, 0.0), &sq), 2.0, 1e-15);
    // Concave: a ray down the notch of the U hits the notch floor, not the rim.
    let u = u_shape();
    assert_hit(ray_polygon(v2(1.5, 5.0), v2(0.0, -1.0), &u), 4.0, 1e-15);
    // A ray across the notch opening from the side hits the left arm.
    assert_hit(ray_polygon(v2(-1.0, 2.0), v2(1.0, 0.0), &u), 1.0, 1e-15);
    // From inside the notch (outside the solid) sideways: the arm's inner wall.
    assert_hit(ray_polygon(v2(1.5, 2.0), v2(1.0, 0.0), &u), 0.5, 1e-15);
}

#[test]
fn ray_polyline_cases() {
    let l = Polyline {
        pts: vec![v2(0.0, 0.0), v2(2.0, 0.0), v2(2.0, 2.0)],
    };
    assert_hit(ray_polyline(v2(1.0, -1.0), v2(0.0, 1.0), &l), 1.0, 1e-15);
    assert_hit(ray_polyline(v2(1.0, 1.0), v2(1.0, 0.0), &l), 1.0, 1e-15);
    // Open side: no closing edge from (2, 2) to (0, 0).
    assert_eq!(ray_polyline(v2(1.0, 1.0), v2(-1.0, 0.0), &l), None);
    assert_eq!(ray_polyline(v2(1.0, 1.0), v2(-1.0, 1.0), &l), None);
    // Inside the open chain there is no "solid": from on a segment, 0.
    assert_eq!(ray_polyline(v2(2.0, 1.0), v2(1.0, 0.0), &l), Some(0.0));
}

// ---------------------------------------------------------------- closest points, distances

#[test]
fn closest_point_and_distance_segment() {
    let s = Segment::new(v2(0.0, 0.0), v2(4.0, 0.0));
    assert_vclose(closest_point_segment(v2(1.0, 3.0), &s), v2(1.0, 0.0), 1e-15);
    assert_vclose(
        closest_point_segment(v2(-2.0, 1.0), &s),
        v2(0.0, 0.0),
        1e-15,
    );
    assert_vclose(
        closest_point_segment(v2(7.0, -4.0), &s),
        v2(4.0, 0.0),
        1e-15,
    );
    assert_close(distance_segment(v2(1.0, 3.0), &s), 3.0, 1e-15);
    assert_close(distance_segment(v2(7.0, -4.0), &s), 5.0, 1e-15);
    assert_eq!(distance_segment(v2(2.0, 0.0), &s), 0.0);
    let p = Segment::new(v2(1.0, 1.0), v2(1.0, 1.0));
    assert_eq!(closest_point_segment(v2(4.0, 5.0), &p), v2(1.0, 1.0));
    assert_close(distance_segment(v2(4.0, 5.0), &p), 5.0, 1e-15);
}

#[test]
fn closest_point_and_distance_circle() {
    let c = Circle {
        c: v2(1.0, 1.0),
        r: 2.0,
    };
    assert_vclose(
        closest_point_circle(v2(4.0, 5.0), &c),
        v2(1.0 + 1.2, 1.0 + 1.6),
        1e-14,
    );
    assert_vclose(closest_point_circle(v2(1.5, 1.0), &c), v2(3.0, 1.0), 1e-14);
    // At the centre, some boundary point.
    assert_close((closest_point_circle(c.c, &c) - c.c).length(), 2.0, 1e-15);
    assert_close(distance_circle(v2(4.0, 5.0), &c), 3.0, 1e-14);
    assert_eq!(distance_circle(v2(1.5, 1.0), &c), 0.0);
    assert_eq!(distance_circle(v2(3.0, 1.0), &c), 0.0);
}

#[test]
fn closest_point_and_distances_polygon() {
    let sq = square(Vec2::ZERO, 1.0);
    assert_vclose(
        closest_point_polygon(v2(3.0, 0.5), &sq),
        v2(1.0, 0.5),
        1e-15,
    );
    assert_vclose(
        closest_point_polygon(v2(3.0, 4.0), &sq),
        v2(1.0, 1.0),
        1e-15,
    );
    // From inside: the nearest edge.
    assert_vclose(
        closest_point_polygon(v2(0.2, 0.7), &sq),
        v2(0.2, 1.0),
        1e-15,
    );
    assert_close(distance_polygon(v2(3.0, 0.5), &sq), 2.0, 1e-15);
    assert_close(distance_polygon(v2(4.0, 5.0), &sq), 5.0, 1e-14);
    assert_eq!(distance_polygon(v2(0.2, 0.7), &sq), 0.0);
    assert_eq!(distance_polygon(v2(1.0, 0.0), &sq), 0.0);
    assert_close(signed_distance_polygon(v2(0.2, 0.7), &sq), -0.3, 1e-15);
    assert_close(signed_distance_polygon(v2(3.0, 0.5), &sq), 2.0, 1e-15);
    assert_close(signed_distance_polygon(Vec2::ZERO, &sq), -1.0, 1e-15);
    assert_eq!(signed_distance_polygon(v2(1.0, 0.0), &sq), 0.0);
    // Concave: a point in the notch is outside, its nearest boundary an arm.
    let u = u_shape();
    assert_close(distance_polygon(v2(1.4, 2.0), &u), 0.4, 1e-15);
    assert_close(signed_distance_polygon(v2(1.5, 1.2), &u), 0.2, 1e-15);
    assert_close(signed_distance_polygon(v2(0.5, 2.0), &u), -0.5, 1e-15);
}

#[test]
fn distance_polyline_cases() {
    let l = Polyline {
        pts: vec![v2(0.0, 0.0), v2(2.0, 0.0), v2(2.0, 2.0)],
    };
    assert_close(distance_polyline(v2(1.0, 1.0), &l), 1.0, 1e-15);
    assert_close(distance_polyline(v2(1.0, 0.5), &l), 0.5, 1e-15);
    assert_close(distance_polyline(v2(-3.0, 4.0), &l), 5.0, 1e-15);
    // No closing edge: (0.5, 1.6) is 1.5 from (2, 1.6) and 1.6 from (0.5, 0).
    assert_close(distance_polyline(v2(0.5, 1.6), &l), 1.5, 1e-15);
}

// ---------------------------------------------------------------- containment, area

#[test]
fn point_in_polygon_cases() {
    let sq = square(Vec2::ZERO, 1.0);
    assert!(point_in_polygon(Vec2::ZERO, &sq));
    assert!(!point_in_polygon(v2(1.5, 0.0), &sq));
    assert!(!point_in_polygon(v2(0.0, -1.0 - 1e-9), &sq));
    // Every vertex and edge midpoint counts as inside.
    for (i, s) in sq.edges().enumerate() {
        assert!(point_in_polygon(s.a, &sq), "vertex {i}");
        assert!(point_in_polygon(0.5 * (s.a + s.b), &sq), "edge {i}");
        assert!(point_in_polygon(s.a + 0.3 * (s.b - s.a), &sq), "edge {i}");
    }
    // Same answers clockwise.
    let cw = Polygon {
        pts: sq.pts.iter().rev().copied().collect(),
    };
    for p in [
        Vec2::ZERO,
        v2(1.0, 0.3),
        v2(-1.0, -1.0),
        v2(1.5, 0.0),
        v2(0.0, 1.2),
    ] {
        assert_eq!(point_in_polygon(p, &cw), point_in_polygon(p, &sq), "{p}");
    }
    // Points level with a vertex or a horizontal edge (the even-odd ray's
    // awkward cases).
    let diamond = Polygon {
        pts: vec![v2(0.0, -1.0), v2(1.0, 0.0), v2(0.0, 1.0), v2(-1.0, 0.0)],
    };
    assert!(point_in_polygon(v2(0.5, 0.0), &diamond));
    assert!(!point_in_polygon(v2(-1.5, 0.0), &diamond));
    assert!(!point_in_polygon(v2(1.5, 0.0), &diamond));
    assert!(!point_in_polygon(v2(-2.0, 1.0), &diamond));
    // Concave.
    let u = u_shape();
    assert!(point_in_polygon(v2(0.5, 2.5), &u));
    assert!(point_in_polygon(v2(2.5, 2.5), &u));
    assert!(point_in_polygon(v2(1.5, 0.5), &u));
    assert!(!point_in_polygon(v2(1.5, 2.0), &u), "inside the notch");
    assert!(
        !point_in_polygon(v2(1.5, 3.0), &u),
        "level with the arms' tops"
    );
    assert!(
        !point_in_polygon(v2(-0.5, 1.0), &u),
        "level with the notch floor"
    );
    assert!(point_in_polygon(v2(1.5, 1.0), &u), "on the notch floor");
    assert!(point_in_polygon(v2(1.0, 2.0), &u), "on an inner wall");
    assert!(point_in_polygon(v2(2.0, 1.0), &u), "on an inner corner");
    // Fewer than 3 vertices is no polygon.
    assert!(!point_in_polygon(
        Vec2::ZERO,
        &Polygon {
            pts: vec![v2(-1.0, 0.0), v2(1.0, 0.0)]
        }
    ));
}

#[test]
fn polygon_area_orientation() {
    let sq = square(v2(10.0, -3.0), 1.0);
    assert_close(polygon_area(&sq.pts), 4.0, 1e-12);
    let cw: Vec<Vec2> = sq.pts.iter().rev().copied().collect();
    assert_close(polygon_area(&cw), -4.0, 1e-12);
    assert_close(polygon_area(&u_shape().pts), 9.0 - 2.0, 1e-12);
    let tri = [v2(0.0, 0.0), v2(4.0, 0.0), v2(0.0, 3.0)];
    assert_close(polygon_area(&tri), 6.0, 1e-15);
    assert_close(polygon_area(&[tri[0], tri[2], tri[1]]), -6.0, 1e-15);
    // Degenerate: collinear points and too few points have no area.
    assert_eq!(
        polygon_area(&[v2(0.0, 0.0), v2(1.0, 1.0), v2(2.0, 2.0)]),
        0.0
    );
    assert_eq!(polygon_area(&[]), 0.0);
}

// ---------------------------------------------------------------- ellipse closest point, overlaps

#[test]
fn closest_point_ellipse_known_answers() {
    let e = Ellipse {
        c: v2(1.0, -1.0),
        a: 2.0,
        b: 1.0,
        rot: 0.0,
    };
    assert_vclose(
        closest_point_ellipse(v2(5.0, -1.0), &e),
        v2(3.0, -1.0),
        1e-12,
    );
    assert_vclose(
        closest_point_ellipse(v2(-5.0, -1.0), &e),
        v2(-1.0, -1.0),
        1e-12,
    );
    assert_vclose(closest_point_ellipse(v2(1.0, 3.0), &e), v2(1.0, 0.0), 1e-12);
    assert_vclose(
        closest_point_ellipse(v2(1.0, -1.5), &e),
        v2(1.0, -2.0),
        1e-12,
    );
    // At the centre: an end of the minor axis.
    let q = closest_point_ellipse(e.c, &e);
    assert_vclose(q - e.c, v2(0.0, q.y - e.c.y), 1e-12);
    assert_close((q.y - e.c.y).abs(), 1.0, 1e-12);
    // Inside on the major axis, near the end: the vertex (evolute case
    // x <= (a² − b²)/a = 1.5 is off-axis).
    assert_vclose(
        closest_point_ellipse(v2(1.0 + 1.8, -1.0), &e),
        v2(3.0, -1.0),
        1e-12,
    );
    let off = closest_point_ellipse(v2(1.0 + 0.75, -1.0), &e);
    // x0 = a² y0 / (a² − b²) = 4·0.75/3 = 1 → (1, ±√(1 − 1/4)).
    assert_close(off.x - 1.0, 1.0, 1e-12);
    assert_close((off.y + 1.0).abs(), (0.75 as Real).sqrt(), 1e-12);
    // b > a and rotated: the same ellipse described the other way round.
    let f = Ellipse {
        c: e.c,
        a: 1.0,
        b: 2.0,
        rot: PI / 2.0,
    };
    for p in [
        v2(5.0, -1.0),
        v2(1.0, 3.0),
        v2(2.5, 0.5),
        v2(-4.0, -7.0),
        v2(1.3, -0.8),
    ] {
        assert_vclose(
            closest_point_ellipse(p, &f),
            closest_point_ellipse(p, &e),
            1e-9,
        );
    }
    // On the boundary: itself.
    let b = e.param_point(0.7);
    assert_vclose(closest_point_ellipse(b, &e), b, 1e-12);
    assert_close(distance_ellipse(v2(5.0, -1.0), &e), 2.0, 1e-12);
    assert_eq!(distance_ellipse(v2(1.5, -0.8), &e), 0.0);
}

#[test]
fn ellipse_overlaps_segment_known() {
    let e = Ellipse {
        c: Vec2::ZERO,
        a: 2.0,
        b: 1.0,
        rot: 0.0,
    };
    assert!(ellipse_overlaps_segment(
        &e,
        &Segment::new(v2(-5.0, 0.5), v2(5.0, 0.5))
    ));
    assert!(!ellipse_overlaps_segment(
        &e,
        &Segment::new(v2(-5.0, 1.1), v2(5.0, 1.1))
    ));
    // Wholly inside.
    assert!(ellipse_overlaps_segment(
        &e,
        &Segment::new(v2(-0.5, 0.0), v2(0.5, 0.1))
    ));
    // A zero-length segment is a point.
    assert!(ellipse_overlaps_segment(
        &e,
        &Segment::new(v2(1.9, 0.0), v2(1.9, 0.0))
    ));
    assert!(!ellipse_overlaps_segment(
        &e,
        &Segment::new(v2(2.1, 0.0), v2(2.1, 0.0))
    ));
    // Stops short of the ellipse.
    assert!(!ellipse_overlaps_segment(
        &e,
        &Segment::new(v2(5.0, 0.0), v2(2.01, 0.0))
    ));
    // Merely touching (tangent line y = 1, or an end on the boundary) is not overlap.
    assert!(!ellipse_overlaps_segment(
        &e,
        &Segment::new(v2(-5.0, 1.0), v2(5.0, 1.0))
    ));
    assert!(!ellipse_overlaps_segment(
        &e,
        &Segment::new(v2(5.0, 0.0), v2(2.0, 0.0))
    ));
    // Rotated: the long axis along y.
    let r = Ellipse { rot: PI / 2.0, ..e };
    assert!(ellipse_overlaps_segment(
        &r,
        &Segment::new(v2(-5.0, 1.5), v2(5.0, 1.5))
    ));
    assert!(!ellipse_overlaps_segment(
        &r,
        &Segment::new(v2(1.5, -5.0), v2(1.5, 5.0))
    ));
}

#[test]
fn ellipse_overlaps_circle_known() {
    let e = Ellipse {
        c: Vec2::ZERO,
        a: 2.0,
        b: 1.0,
        rot: 0.0,
    };
    assert!(ellipse_overlaps_circle(
        &e,
        &Circle {
            c: v2(2.5, 0.0),
            r: 0.6
        }
    ));
    assert!(!ellipse_overlaps_circle(
        &e,
        &Circle {
            c: v2(2.5, 0.0),
            r: 0.4
        }
    ));
    assert!(ellipse_overlaps_circle(
        &e,
        &Circle {
            c: v2(0.0, 1.5),
            r: 0.6
        }
    ));
    assert!(!ellipse_overlaps_circle(
        &e,
        &Circle {
            c: v2(0.0, 1.5),
            r: 0.4
        }
    ));
    // Centre inside / circle containing the ellipse.
    assert!(ellipse_overlaps_circle(
        &e,
        &Circle {
            c: v2(0.3, 0.1),
            r: 0.01
        }
    ));
    assert!(ellipse_overlaps_circle(
        &e,
        &Circle {
            c: v2(0.0, 5.0),
            r: 10.0
        }
    ));
}

#[test]
fn ellipses_overlap_known() {
    let unit_at = |x: Real, y: Real| Ellipse {
        c: v2(x, y),
        a: 1.0,
        b: 1.0,
        rot: 0.0,
    };
    assert!(ellipses_overlap(&unit_at(0.0, 0.0), &unit_at(1.999, 0.0)));
    assert!(!ellipses_overlap(&unit_at(0.0, 0.0), &unit_at(2.001, 0.0)));
    assert!(!ellipses_overlap(
        &unit_at(0.0, 0.0),
        &unit_at(1.415, 1.415)
    ));
    assert!(ellipses_overlap(&unit_at(0.0, 0.0), &unit_at(1.414, 1.414)));
    // Crossed ellipses: centres outside each other, still overlapping.
    let h = Ellipse {
        c: Vec2::ZERO,
        a: 3.0,
        b: 0.2,
        rot: 0.0,
    };
    let v = Ellipse {
        c: v2(2.0, 1.5),
        a: 3.0,
        b: 0.2,
        rot: PI / 2.0,
    };
    assert!(!h.contains(v.c) && !v.contains(h.c));
    assert!(ellipses_overlap(&h, &v) && ellipses_overlap(&v, &h));
    let v_far = Ellipse {
        c: v2(3.3, 1.5),
        ..v
    };
    assert!(!ellipses_overlap(&h, &v_far) && !ellipses_overlap(&v_far, &h));
    // Nested.
    let small = Ellipse {
        c: v2(0.5, 0.0),
        a: 0.1,
        b: 0.05,
        rot: 1.0,
    };
    assert!(ellipses_overlap(&h, &small) && ellipses_overlap(&small, &h));
    // Parallel, side by side: gap of 0.01 vs overlap of 0.01.
    let above = |y: Real| Ellipse { c: v2(0.0, y), ..h };
    assert!(!ellipses_overlap(&h, &above(0.41)));
    assert!(ellipses_overlap(&h, &above(0.39)));
}

#[test]
fn ellipses_overlap_thin_crossing_regression() {
    // Two thin ellipses crossing near their ends (found by the sampling
    // property test): the old 64-sample search of A's boundary refined the
    // wrong basin and reported no overlap.
    let ea = Ellipse {
        c: Vec2::ZERO,
        a: 0.095_166_318_677_856_66,
        b: 0.001_866_247_545_706_032,
        rot: -1.097_708_158_605_610_6,
    };
    let eb = Ellipse {
        c: v2(0.025_082_583_495_934_77, 0.046_346_883_573_662_26),
        a: 0.056_055_894_314_362_35,
        b: 0.001,
        rot: 1.196_316_964_441_505,
    };
    assert!(!ea.contains(eb.c) && !eb.contains(ea.c));
    // A witness point inside both, from a dense search of A's boundary.
    let n = 100_000;
    let witness = (0..n)
        .map(|k| ea.param_point(k as Real * TAU / n as Real))
        .find(|&p| eb.to_unit(p).length() < 0.99);
    assert!(witness.is_some(), "the bodies really overlap");
    assert!(ellipses_overlap(&ea, &eb));
    assert!(ellipses_overlap(&eb, &ea));
    // Moved apart along B's long axis by 5 cm they do not.
    let eb_far = Ellipse {
        c: eb.c + unit(eb.rot) * 0.05,
        ..eb
    };
    assert!(!ellipses_overlap(&ea, &eb_far) && !ellipses_overlap(&eb_far, &ea));
}

#[test]
fn ellipse_in_unit_frame_maps_the_boundary() {
    let e = Ellipse {
        c: v2(0.3, -0.2),
        a: 0.5,
        b: 0.1,
        rot: 0.4,
    };
    let f = Ellipse {
        c: v2(-0.1, 0.2),
        a: 0.2,
        b: 0.7,
        rot: -1.3,
    };
    let img = ellipse_in_unit_frame(&e, &f);
    assert!(img.a >= img.b && img.b > 0.0);
    assert_vclose(img.c, f.to_unit(e.c), 1e-15);
    // Area scales by det = (a_e b_e) / (a_f b_f).
    assert_close(img.a * img.b, (0.5 * 0.1) / (0.2 * 0.7), 1e-12);
    for k in 0..64 {
        let q = f.to_unit(e.param_point(k as Real * TAU / 64.0));
        assert_close(img.to_unit(q).length(), 1.0, 1e-12);
    }
    // Into its own frame: the unit disc.
    let own = ellipse_in_unit_frame(&e, &e);
    assert_close(own.a, 1.0, 1e-12);
    assert_close(own.b, 1.0, 1e-12);
    assert_vclose(own.c, Vec2::ZERO, 1e-15);
}

// ---------------------------------------------------------------- property tests

fn vec_in(r: Real) -> impl Strategy<Value = Vec2> {
    (-r..r, -r..r).prop_map(|(x, y)| v2(x, y))
}

/// Robot-sized ellipses: semi-axes 5 mm – 10 cm, any rotation, near the origin.
fn small_ellipse() -> impl Strategy<Value = Ellipse> {
    (vec_in(0.1), 0.005..0.1, 0.005..0.1, -PI..PI).prop_map(|(c, a, b, rot)| Ellipse {
        c,
        a,
        b,
        rot,
    })
}

/// Minimum of `f` over `[0, 2π)` by dense sampling and golden refinement of
/// every sampled local minimum.
fn brute_min(f: impl Fn(Real) -> Real, n: usize) -> (Real, Real) {
    let step = TAU / n as Real;
    let vals: Vec<Real> = (0..n).map(|k| f(k as Real * step)).collect();
    let mut best = (Real::INFINITY, 0.0);
    for k in 0..n {
        let (l, r) = (vals[(k + n - 1) % n], vals[(k + 1) % n]);
        if vals[k] <= l && vals[k] <= r {
            let (mut lo, mut hi) = ((k as Real - 1.0) * step, (k as Real + 1.0) * step);
            for _ in 0..60 {
                let m1 = hi - 0.618_033_988_749_895 * (hi - lo);
                let m2 = lo + 0.618_033_988_749_895 * (hi - lo);
                if f(m1) < f(m2) { hi = m2 } else { lo = m1 }
            }
            let t = 0.5 * (lo + hi);
            for (v, t) in [(f(t), t), (vals[k], k as Real * step)] {
                if v < best.0 {
                    best = (v, t);
                }
            }
        }
    }
    best
}

proptest! {
    #[test]
    fn prop_ray_circle_from_its_surface_is_zero(
        c in vec_in(10.0), r in 0.01..2.0, th in -PI..PI, dth in -PI..PI,
    ) {
        let circle = Circle { c, r };
        let o = c + unit(th) * r;
        prop_assert_eq!(ray_circle(o, unit(dth), &circle), Some(0.0));
    }

    #[test]
    fn prop_ray_ellipse_from_its_surface_is_zero(e in small_ellipse(), t in -PI..PI, dth in -PI..PI) {
        let o = e.param_point(t);
        prop_assert_eq!(ray_ellipse(o, unit(dth), &e), Some(0.0));
    }

    #[test]
    fn prop_ray_polygon_from_an_edge_is_zero(
        c in vec_in(5.0), h in 0.01..1.0, edge in 0usize..4, u in 0.0..1.0, dth in -PI..PI,
    ) {
        let sq = Polygon { pts: square(Vec2::ZERO, h).pts.iter().map(|&p| c + rotate(p, 0.3)).collect() };
        let s = sq.edges().nth(edge).unwrap();
        let o = s.a + (s.b - s.a) * u;
        prop_assert_eq!(ray_polygon(o, unit(dth), &sq), Some(0.0));
    }

    #[test]
    fn prop_ray_segment_from_the_segment_is_zero(
        a in vec_in(5.0), b in vec_in(5.0), u in 0.0..1.0, dth in -PI..PI,
    ) {
        let s = Segment::new(a, b);
        let o = a + (b - a) * u;
        prop_assert_eq!(ray_segment(o, unit(dth), &s), Some(0.0));
    }

    #[test]
    fn prop_ray_ellipse_hit_is_first_boundary_point(
        e in small_ellipse(), o in vec_in(0.4), dth in -PI..PI,
    ) {
        let d = unit(dth);
        let inside = e.contains(o);
        match ray_ellipse(o, d, &e) {
            Some(t) if inside => prop_assert_eq!(t, 0.0),
            Some(t) => {
                prop_assert!(t > 0.0);
                // The hit is on the boundary, and no earlier sampled point is inside.
                prop_assert!((e.to_unit(o + d * t).length() - 1.0).abs() < 1e-9);
                for k in 0..200 {
                    prop_assert!(!e.contains(o + d * (t * k as Real / 200.0)));
                }
            }
            None => {
                prop_assert!(!inside);
                // The whole line ahead stays outside.
                let reach = (o - e.c).length() + e.a.max(e.b);
                for k in 0..2000 {
                    let p = o + d * (reach * k as Real / 2000.0);
                    prop_assert!(e.to_unit(p).length_squared() > 1.0 - 1e-9);
                }
            }
        }
    }

    #[test]
    fn prop_closest_point_ellipse_beats_brute_force(e in small_ellipse(), p in vec_in(0.3)) {
        let q = closest_point_ellipse(p, &e);
        prop_assert!((e.to_unit(q).length() - 1.0).abs() < 1e-9, "not on the boundary: {:?}", q);
        let d = (q - p).length();
        let (bd2, _) = brute_min(|t| (e.param_point(t) - p).length_squared(), 2048);
        let bd = bd2.sqrt();
        prop_assert!(d <= bd + 1e-10, "closest {} > brute force {}", d, bd);
        prop_assert!(d >= bd - 1e-9, "closest {} < brute force {} (not closest?)", d, bd);
        let de = distance_ellipse(p, &e);
        if e.contains(p) { prop_assert_eq!(de, 0.0) } else { prop_assert!((de - d).abs() < 1e-15) }
    }

    #[test]
    fn prop_ellipses_overlap_matches_sampling(ea in small_ellipse(), eb in small_ellipse()) {
        let got = ellipses_overlap(&ea, &eb);
        prop_assert_eq!(got, ellipses_overlap(&eb, &ea), "not symmetric");
        if ea.contains(eb.c) || eb.contains(ea.c) {
            prop_assert!(got);
        } else {
            // Outside each other's centres they overlap iff A's boundary enters B.
            let (m, _) = brute_min(|t| eb.to_unit(ea.param_point(t)).length_squared(), 4096);
            if m < 1.0 - 1e-6 {
                prop_assert!(got, "boundary of A enters B by {}", 1.0 - m);
            } else if m > 1.0 + 1e-6 {
                prop_assert!(!got, "min |B-unit|² on A = {}", m);
            }
        }
    }

    #[test]
    fn prop_thin_ellipses_overlap_matches_sampling(
        ca in vec_in(0.05), a1 in 0.001..0.1, b1 in 0.001..0.1, r1 in -PI..PI,
        cb in vec_in(0.05), a2 in 0.001..0.1, b2 in 0.001..0.1, r2 in -PI..PI,
    ) {
        // Aspect ratios up to 100: where a sparse boundary search goes wrong.
        let ea = Ellipse { c: ca, a: a1, b: b1, rot: r1 };
        let eb = Ellipse { c: cb, a: a2, b: b2, rot: r2 };
        let got = ellipses_overlap(&ea, &eb);
        if !(ea.contains(eb.c) || eb.contains(ea.c)) {
            let (m, _) = brute_min(|t| eb.to_unit(ea.param_point(t)).length_squared(), 8192);
            if m < 1.0 - 1e-6 {
                prop_assert!(got, "boundary of A enters B by {}", 1.0 - m);
            } else if m > 1.0 + 1e-6 {
                prop_assert!(!got, "min |B-unit|² on A = {}", m);
            }
        }
    }

    #[test]
    fn prop_ellipse_overlaps_segment_matches_sampling(
        e in small_ellipse(), a in vec_in(0.25), b in vec_in(0.25),
    ) {
        let s = Segment::new(a, b);
        let got = ellipse_overlaps_segment(&e, &s);
        let n = 4000;
        let f = |u: Real| e.to_unit(a + (b - a) * u).length_squared();
        let m = (0..=n).map(|k| f(k as Real / n as Real)).fold(Real::INFINITY, Real::min);
        // The sampled minimum overestimates the true one by at most the
        // quadratic's curvature × (half step)², bounded here by 1e-3.
        if m < 1.0 {
            prop_assert!(got, "a sample of the segment is inside (|u|² = {})", m);
        } else if m > 1.0 + 1e-3 {
            prop_assert!(!got, "sampled min |u|² = {}", m);
        }
    }

    #[test]
    fn prop_ellipse_overlaps_circle_matches_sampling(e in small_ellipse(), c in vec_in(0.25), r in 0.005..0.1) {
        let circle = Circle { c, r };
        let got = ellipse_overlaps_circle(&e, &circle);
        let (m, _) = brute_min(|t| (e.param_point(t) - c).length_squared(), 2048);
        if e.contains(c) || m.sqrt() < r - 1e-9 {
            prop_assert!(got);
        } else if m.sqrt() > r + 1e-9 {
            prop_assert!(!got);
        }
    }

    #[test]
    fn prop_point_in_convex_polygon_matches_half_planes(
        c in vec_in(1.0), h in 0.1..1.0, rot in -PI..PI, p in vec_in(2.0),
    ) {
        let poly = Polygon { pts: square(Vec2::ZERO, h).pts.iter().map(|&q| c + rotate(q, rot)).collect() };
        let l = rotate(p - c, -rot);
        let margin = l.x.abs().max(l.y.abs()) - h;
        if margin < -1e-9 {
            prop_assert!(point_in_polygon(p, &poly));
        } else if margin > 1e-9 {
            prop_assert!(!point_in_polygon(p, &poly));
        }
        prop_assert!((polygon_area(&poly.pts) - 4.0 * h * h).abs() < 1e-12);
    }

    #[test]
    fn prop_convex_hull_holds_every_point_counter_clockwise(
        pts in proptest::collection::vec(vec_in(1.0), 0..40),
    ) {
        let mut hull = Vec::new();
        convex_hull(&pts, &mut hull);
        if hull.len() >= 3 {
            for k in 0..hull.len() {
                let (a, b, c) = (hull[k], hull[(k + 1) % hull.len()], hull[(k + 2) % hull.len()]);
                prop_assert!((b - a).perp_dot(c - b) > 0.0, "a strict left turn at every corner");
                for &p in &pts {
                    prop_assert!((b - a).perp_dot(p - a) >= -1e-12, "{p} left of every edge");
                }
            }
            prop_assert!(hull.iter().all(|h| pts.contains(h)));
        } else {
            prop_assert!(hull.is_empty());
        }
    }
}

#[test]
fn convex_hull_of_a_square_with_inner_and_edge_points() {
    let pts = [
        v2(0.0, 0.0),
        v2(1.0, 0.0),
        v2(0.5, 0.0),
        v2(1.0, 1.0),
        v2(0.5, 0.5),
        v2(0.0, 1.0),
        v2(0.0, 1.0),
    ];
    let mut hull = vec![v2(9.0, 9.0)];
    convex_hull(&pts, &mut hull);
    assert_eq!(
        hull,
        vec![v2(0.0, 0.0), v2(1.0, 0.0), v2(1.0, 1.0), v2(0.0, 1.0)]
    );
    convex_hull(&[v2(0.0, 0.0), v2(1.0, 1.0), v2(2.0, 2.0)], &mut hull);
    assert!(hull.is_empty(), "collinear points have no area");
}
