//! Mobile sensor network and morphing of the control nodes (paper §IV-A,
//! eqs. 1–4; ALGORITHM.md §3).
//!
//! Eight sensors sit at parametric angles `β_i = (i − 1)·45°` of the nominal
//! formation ellipse, counter-clockwise from the heading (here 0-based:
//! node 0 = front, 2 = left, 4 = rear, 6 = right). Each has a control node
//! on its own ray from `p_cm`; morphing changes only the nodes' radii
//! (body frame, so the nodes travel and turn with the formation):
//!
//! - **contraction**, eq. (1), of the obstructed nodes until they clear the
//!   sensed obstacle by the margin `m_c` (with a floor against collapse);
//! - **expansion**, eq. (2) read as a rate (ALGORITHM.md §3: as printed it
//!   collapses the free nodes), of the free nodes with the weights of
//!   eqs. (3)–(4), while the control polygon's area is below nominal;
//! - **relaxation** (choice) of the free nodes back to nominal, rate-limited.
//!
//! The per-step coefficients (`k_C`, `k_E`, `k_R`) are per simulation step
//! at the simulation's `Δt` (default 0.05 s, ALGORITHM.md §7); only the
//! relaxation's rate limit is expressed per second.

use crate::geometry::polygon_area;
use crate::math::{Real, Vec2, normalize_or, unit, v2};

/// Sensor weights `w_sens_i` of eq. (4), node 0 (front) first,
/// counter-clockwise: the front is weighted most, the rear not at all.
pub const W_SENS: [Real; 8] = [4.0, 3.0, 2.0, 1.0, 0.0, 1.0, 2.0, 3.0];

/// Nominal control nodes = nominal sensor range points `p_si` (body frame),
/// ALGORITHM.md §3: node `i` (0-based) at parametric angle `β_i = i·45°`,
/// `[a_f cos β_i, b_f sin β_i]`, counter-clockwise, node 0 the front.
///
/// - `a_f`: nominal semi-axis along the heading, m; default 1.10; > 0.
/// - `b_f`: nominal semi-axis across, m; default 1.00; > 0.
pub fn nominal_nodes(a_f: Real, b_f: Real) -> [Vec2; 8] {
    std::array::from_fn(|i| {
        let u = unit(i as Real * std::f64::consts::FRAC_PI_4);
        v2(a_f * u.x, b_f * u.y)
    })
}

/// Reach of each sensor ray from `p_cm`, m: `r_i^max = reach_frac·r_i^nom`
/// (ALGORITHM.md §3, choice).
///
/// - `nominal`: nominal nodes, body frame, m (from [`nominal_nodes`]).
/// - `reach_frac`: dimensionless; default 1.5; > 1 (1.2 loses area: see
///   ALGORITHM.md §3).
pub fn sensor_reach(nominal: &[Vec2; 8], reach_frac: Real) -> [Real; 8] {
    std::array::from_fn(|i| reach_frac * nominal[i].length())
}

/// One contraction step, eq. (1), body frame (`p_cm` = origin):
/// `p_ci ← p_cm + k_C (p_ci − p_cm)`.
///
/// - `node`: control node, m.
/// - `k_c`: contraction coefficient per step, dimensionless; default 0.98;
///   valid `(0, 1)`.
#[inline]
pub fn contract(node: Vec2, k_c: Real) -> Vec2 {
    k_c * node
}

/// Expansion coefficient of eq. (2) read as a rate (ALGORITHM.md §3):
/// `k_E = e·n·(1 − k_C)/(8 − n)`, so that the free nodes make up the
/// fraction `e` of the area the `n` contracting nodes lose per step.
/// (Eq. (2) as printed, `k_E = e·n·k_C/(8 − n)` used as a multiplier,
/// collapses the free nodes.) Returns 0 for `n = 0` and `n ≥ 8`.
///
/// - `e`: expansion ratio, dimensionless; default 0.9; valid `[0, 1]`.
/// - `n`: number of obstructed sensors, 0..=8.
/// - `k_c`: contraction coefficient, as in [`contract`].
pub fn expansion_coefficient(e: Real, n: usize, k_c: Real) -> Real {
    if n == 0 || n >= 8 {
        return 0.0;
    }
    e * n as Real * (1.0 - k_c) / (8 - n) as Real
}

/// Expansion weights of eqs. (3)–(4), normalised (ALGORITHM.md §3):
/// for free `i`, `w_Ei = 1 + w_sens_i / w_FT` with `w_FT = Σ_{j free}
/// w_sens_j` (`w_Ei = 1` when `w_FT = 0`), then `w̃_i = (8 − n)·w_Ei / Σ w_E`
/// so the free weights average 1. Obstructed nodes get 0; all-obstructed
/// gives all zeros.
///
/// - `obstructed`: which sensors are obstructed, node 0 (front) first.
/// - `w_sens`: the sensor weights of eq. (4) ([`W_SENS`] in the paper).
pub fn expansion_weights(obstructed: &[bool; 8], w_sens: &[Real; 8]) -> [Real; 8] {
    let w_ft: Real = (0..8).filter(|&i| !obstructed[i]).map(|i| w_sens[i]).sum();
    let mut w = [0.0; 8];
    for i in 0..8 {
        if !obstructed[i] {
            w[i] = if w_ft > 0.0 {
                1.0 + w_sens[i] / w_ft
            } else {
                1.0
            };
        }
    }
    let free = obstructed.iter().filter(|&&o| !o).count();
    let sum: Real = w.iter().sum();
    if sum > 0.0 {
        for wi in &mut w {
            *wi *= free as Real / sum;
        }
    }
    w
}

/// Area of the control polygon through the 8 nodes, m² (positive for the
/// counter-clockwise order). Nominal: `2√2·a_f·b_f` = 3.111 m² for the
/// default ellipse (ALGORITHM.md §3: the reference for area tests, not the
/// ellipse's `π·a_f·b_f`).
pub fn control_polygon_area(nodes: &[Vec2; 8]) -> Real {
    polygon_area(nodes)
}

crate::declare_params! {
    /// Morphing parameters (ALGORITHM.md §3). Plain fields with `Default`.
    #[derive(Copy)]
    #[serde(default, deny_unknown_fields)]
    pub struct MorphParams {
        /// Contraction coefficient `k_C` of eq. (1), per step; below 1 (at 1
        /// an obstructed node would never contract).
        k_c: Real = 0.98, unit "1", gt 0, lt 1;
        /// Expansion ratio `e` of eq. (2) (fraction of the contraction's area
        /// loss that expansion makes up).
        e: Real = 0.9, unit "1", ge 0, le 1;
        /// Clearance margin `m_c` kept between an obstructed node and the
        /// sensed obstacle.
        m_c: Real = 0.10, unit "m", ge 0, le 10;
        /// Floor of a contracting node as a fraction of its nominal radius.
        floor_frac: Real = 0.2, unit "1", gt 0, lt 1;
        /// Sensor reach `r_max` as a fraction of the nominal radius; a reading
        /// below it obstructs the sensor. Above 1, so a node at its nominal
        /// radius senses beyond itself.
        reach_frac: Real = 1.5, unit "1", gt 1, le 10;
        /// Largest radius a free node may expand to, as a fraction of its
        /// nominal radius.
        cap_frac: Real = 1.5, unit "1", ge 1, le 10;
        /// Relaxation gain `k_R` toward the nominal node, per step.
        k_r: Real = 0.05, unit "1", gt 0, le 1;
        /// Largest radius change of a relaxing node (keep it well below the
        /// agents' speed margin `v_a − v_f`).
        relax_rate: Real = 0.01, unit "m/s", gt 0, le 10;
        /// Area hold during relaxation (our refinement of ALGORITHM.md §3's
        /// relaxation): while the area is below nominal, a relaxing node above
        /// its nominal radius holds instead of shrinking, so the nodes that were
        /// contracted recover first. Default `true`. Measured (block by a wall at
        /// 0.6 m → partial unblock → free): with it the area ratio stays in
        /// [0.998, 1.017]; without it (the literal rule, `false`) it dips to
        /// 0.939, because an expanded node shrinks back in ~27 s while a node
        /// contracted to half its radius needs ~50 s to recover at 0.01 m/s.
        area_hold: bool = true;
        /// Sensor weights `w_sens_i` of eq. (4), node 0 (front) first,
        /// counter-clockwise (a larger weight makes that node expand more);
        /// the range holds for each.
        w_sens: [Real; 8] = W_SENS => "W_SENS = [4, 3, 2, 1, 0, 1, 2, 3]", unit "1", ge 0, le 100;
    }
}

/// What one [`morph_step`] saw and did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MorphStatus {
    /// Sensors whose reading was below their reach `r_max` (the set `O`).
    pub obstructed: [bool; 8],
    /// Some obstructed node sits at its floor with `d_i − m_c < r_floor`:
    /// the formation must slow down and steer away (ALGORITHM.md §3).
    pub pinched: bool,
    /// Control polygon area after the step over the nominal polygon's area.
    pub area_ratio: Real,
}

/// One morphing step of the control nodes (paper §IV-A, eqs. 1–4;
/// ALGORITHM.md §3), body frame, in place, no allocation.
///
/// - `nodes`: current control nodes, m; kept on their own sensor rays
///   (the direction of `nominal[i]`): only their radii change.
/// - `nominal`: nominal nodes `p_si`, m (from [`nominal_nodes`]).
/// - `readings`: per sensor, the hit distance from `p_cm` along its ray, m
///   (`None` = free within reach). A reading `≥ r_max` also counts as free.
/// - `p`: parameters.
/// - `dt`: step, s; > 0; only the relaxation's rate limit uses it.
///
/// Order within the step:
/// 1. **Contraction**, eq. (1), for `i ∈ O`: while `r_i > d_i − m_c`,
///    `r_i ← max(k_C r_i, r_floor)` (one step of overshoot below
///    `d_i − m_c` at most). The clearance rule has priority: obstructed
///    nodes never expand or relax. Held at the floor with
///    `d_i − m_c < r_floor` ⇒ `pinched`.
/// 2. **Expansion**, eq. (2) as a rate, for `i ∈ F`, only while the polygon
///    area `A < A_nom` (measured after step 1):
///    `r_i ← min(r_i (1 + k_E w̃_i), cap_i)`,
///    `cap_i = min(d_i − m_c, cap_frac·r_i^nom)` with `d_i = r_max` for
///    free sensors. A node already at or above its cap is left alone.
/// 3. **Relaxation** (choice) of the free nodes when they do not expand
///    (`A ≥ A_nom` or `n = 0`): `r_i ← r_i + k_R (r_i^nom − r_i)`, the
///    change clipped to `±relax_rate·dt`. With [`MorphParams::area_hold`]
///    (default), nodes above nominal hold while `A < A_nom`.
pub fn morph_step(
    nodes: &mut [Vec2; 8],
    nominal: &[Vec2; 8],
    readings: &[Option<Real>; 8],
    p: &MorphParams,
    dt: Real,
) -> MorphStatus {
    let mut dir = [Vec2::X; 8];
    let mut r_nom = [0.0; 8];
    let mut r = [0.0; 8];
    let mut obstructed = [false; 8];
    let mut free_range = [0.0; 8];
    for i in 0..8 {
        r_nom[i] = nominal[i].length();
        dir[i] = normalize_or(nominal[i], unit(i as Real * std::f64::consts::FRAC_PI_4));
        // Signed projection keeps an off-ray node's radial part; never < 0.
        r[i] = nodes[i].dot(dir[i]).max(0.0);
        let r_max = p.reach_frac * r_nom[i];
        free_range[i] = r_max;
        if let Some(d) = readings[i]
            && d.is_finite()
            && d < r_max
        {
            obstructed[i] = true;
            free_range[i] = d.max(0.0);
        }
    }
    let n = obstructed.iter().filter(|&&o| o).count();

    // 1. Contraction, eq. (1).
    let mut pinched = false;
    for i in (0..8).filter(|&i| obstructed[i]) {
        let clear = free_range[i] - p.m_c;
        let floor = p.floor_frac * r_nom[i];
        if r[i] > clear && r[i] > floor {
            r[i] = contract(Vec2::new(r[i], 0.0), p.k_c).x.max(floor);
        }
        if r[i] <= floor * (1.0 + 1e-9) && clear < floor {
            pinched = true;
        }
    }

    let polygon = |r: &[Real; 8]| -> [Vec2; 8] { std::array::from_fn(|i| r[i] * dir[i]) };
    let a_nom = control_polygon_area(nominal);
    let area = control_polygon_area(&polygon(&r));

    if n > 0 && area < a_nom {
        // 2. Expansion, eqs. (2)–(4).
        let k_e = expansion_coefficient(p.e, n, p.k_c);
        let w = expansion_weights(&obstructed, &p.w_sens);
        for i in (0..8).filter(|&i| !obstructed[i]) {
            let cap = (free_range[i] - p.m_c).min(p.cap_frac * r_nom[i]);
            if r[i] < cap {
                r[i] = (r[i] * (1.0 + k_e * w[i])).min(cap);
            }
        }
    } else {
        // 3. Relaxation (choice), rate-limited.
        let lim = p.relax_rate * dt;
        let hold = p.area_hold && area < a_nom;
        for i in (0..8).filter(|&i| !obstructed[i]) {
            if hold && r[i] > r_nom[i] {
                continue;
            }
            r[i] += (p.k_r * (r_nom[i] - r[i])).clamp(-lim, lim);
        }
    }

    *nodes = polygon(&r);
    let area_ratio = if a_nom > 0.0 {
        control_polygon_area(nodes) / a_nom
    } else {
        1.0
    };
    MorphStatus {
        obstructed,
        pinched,
        area_ratio,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A_F: Real = 1.10;
    const B_F: Real = 1.00;
    const DT: Real = 0.05;

    fn radii(nodes: &[Vec2; 8]) -> [Real; 8] {
        std::array::from_fn(|i| nodes[i].length())
    }

    /// Readings of walls `y = +left` and/or `y = −right` (body frame).
    fn wall_readings(
        nodes_nom: &[Vec2; 8],
        left: Option<Real>,
        right: Option<Real>,
    ) -> [Option<Real>; 8] {
        let reach = sensor_reach(nodes_nom, 1.5);
        std::array::from_fn(|i| {
            let u = nodes_nom[i].normalize();
            let t = if u.y > 1e-9 {
                left.map(|w| w / u.y)
            } else if u.y < -1e-9 {
                right.map(|w| w / -u.y)
            } else {
                None
            };
            t.filter(|&t| t < reach[i])
        })
    }

    #[test]
    fn nominal_geometry() {
        let nom = nominal_nodes(A_F, B_F);
        assert!((nom[0] - v2(A_F, 0.0)).length() < 1e-12);
        assert!((nom[2] - v2(0.0, B_F)).length() < 1e-12);
        assert!((nom[4] - v2(-A_F, 0.0)).length() < 1e-12);
        assert!((nom[6] - v2(0.0, -B_F)).length() < 1e-12);
        let a = control_polygon_area(&nom);
        assert!((a - 2.0 * 2f64.sqrt() * A_F * B_F).abs() < 1e-12, "{a}");
        assert!((a - 3.111).abs() < 1e-3);
        let reach = sensor_reach(&nom, 1.5);
        assert!((reach[0] - 1.65).abs() < 1e-12 && (reach[2] - 1.5).abs() < 1e-12);
    }

    #[test]
    fn coefficients_and_weights() {
        assert_eq!(expansion_coefficient(0.9, 0, 0.98), 0.0);
        assert_eq!(expansion_coefficient(0.9, 8, 0.98), 0.0);
        assert!((expansion_coefficient(0.9, 1, 0.98) - 0.9 * 0.02 / 7.0).abs() < 1e-15);
        assert!((expansion_coefficient(0.9, 3, 0.98) - 0.9 * 3.0 * 0.02 / 5.0).abs() < 1e-15);
        assert!((contract(v2(1.0, 2.0), 0.98) - v2(0.98, 1.96)).length() < 1e-15);
        // Right side (nodes 5, 6, 7) blocked: free 0..=4, w_FT = 4+3+2+1+0 = 10.
        let mut o = [false; 8];
        o[5] = true;
        o[6] = true;
        o[7] = true;
        let w = expansion_weights(&o, &W_SENS);
        let sum: Real = w.iter().sum();
        assert!((sum - 5.0).abs() < 1e-12);
        assert!(
            w[0] > w[1] && w[1] > w[2] && w[2] > w[3] && w[3] > w[4] && w[4] > 0.0,
            "{w:?}"
        );
        // Raw 1.4, 1.3, 1.2, 1.1, 1.0 over 6.0, times 5.
        assert!((w[0] - 5.0 * 1.4 / 6.0).abs() < 1e-12 && (w[4] - 5.0 / 6.0).abs() < 1e-12);
        assert_eq!(&w[5..], &[0.0; 3]);
        // Only the rear free: w_FT = 0, weight 1.
        let w = expansion_weights(&[true, true, true, true, false, true, true, true], &W_SENS);
        assert_eq!(w[4], 1.0);
        assert_eq!(expansion_weights(&[true; 8], &W_SENS), [0.0; 8]);
    }

    #[test]
    fn contraction_scales_by_k_c_and_stops_at_margin() {
        let p = MorphParams::default();
        let nom = nominal_nodes(A_F, B_F);
        let mut nodes = nom;
        let d = 0.7; // obstacle on sensor 2 (left), 0.7 m from p_cm
        let mut readings = [None; 8];
        readings[2] = Some(d);
        let mut prev = radii(&nodes)[2];
        let mut steps = 0;
        loop {
            let st = morph_step(&mut nodes, &nom, &readings, &p, DT);
            assert!(st.obstructed[2] && st.obstructed.iter().filter(|&&o| o).count() == 1);
            assert!(!st.pinched);
            let r = radii(&nodes)[2];
            if prev > d - p.m_c {
                assert!(
                    (r / prev - p.k_c).abs() < 1e-12,
                    "step {steps}: {prev} -> {r}"
                );
            } else {
                assert!(
                    (r - prev).abs() < 1e-15,
                    "moved after clearing: {prev} -> {r}"
                );
            }
            // Stays on its ray.
            assert!(nodes[2].x.abs() < 1e-12);
            steps += 1;
            if steps > 60 {
                break;
            }
            prev = r;
        }
        let r = radii(&nodes)[2];
        let clear = d - p.m_c;
        // At most one step of overshoot below the clearance.
        assert!(
            r <= clear && r >= clear - (1.0 - p.k_c) * (clear / p.k_c),
            "r {r} clear {clear}"
        );
        // ln(0.6/1.0)/ln(0.98) = 25.3 → 26 contraction steps.
        let expect = ((clear / B_F).ln() / p.k_c.ln()).ceil();
        assert!((r - B_F * p.k_c.powf(expect)).abs() < 1e-12, "{r}");
    }

    #[test]
    fn floor_stops_collapse_and_marks_pinch() {
        let p = MorphParams::default();
        let nom = nominal_nodes(A_F, B_F);
        let mut nodes = nom;
        let mut readings = [None; 8];
        readings[0] = Some(0.15); // obstacle almost at p_cm, dead ahead
        let mut st = morph_step(&mut nodes, &nom, &readings, &p, DT);
        assert!(!st.pinched);
        for _ in 0..200 {
            st = morph_step(&mut nodes, &nom, &readings, &p, DT);
        }
        let floor = p.floor_frac * A_F;
        assert!(
            (radii(&nodes)[0] - floor).abs() < 1e-12,
            "{}",
            radii(&nodes)[0]
        );
        assert!(st.pinched);
        assert!(nodes.iter().all(|n| n.is_finite()));
    }

    #[test]
    fn expansion_favours_the_front() {
        let p = MorphParams::default();
        let nom = nominal_nodes(A_F, B_F);
        let mut nodes = nom;
        let mut readings = [None; 8];
        readings[6] = Some(0.6); // right side
        for _ in 0..20 {
            morph_step(&mut nodes, &nom, &readings, &p, DT);
        }
        let g: [Real; 8] = std::array::from_fn(|i| nodes[i].length() / nom[i].length());
        // Front grows most, then front sides, then rear sides, then the rear.
        assert!(
            g[0] > g[1] && g[1] > g[2] && g[2] > g[3] && g[3] > g[4] && g[4] > 1.0,
            "{g:?}"
        );
        assert!((g[6] - p.k_c.powi(20)).abs() < 1e-12, "{g:?}");
        assert!(
            (g[1] - g[7]).abs() < 1e-12 && (g[3] - g[5]).abs() < 1e-12,
            "{g:?}"
        );
        // w_FT = 14: raw weights 1 + 4/14 (front) vs 1 (rear), so the front
        // grows ≈ 1.29× as fast. Measured after 20 steps: front +5.6 %,
        // rear +4.3 %.
        let ratio = (g[0] - 1.0) / (g[4] - 1.0);
        assert!((1.25..1.33).contains(&ratio), "{ratio} {g:?}");
    }

    /// Area band with 1–3 blocked sensors, then recovery after the block.
    #[test]
    fn area_stays_in_band_and_relaxes_back() {
        let p = MorphParams::default();
        let nom = nominal_nodes(A_F, B_F);
        let only = |i: usize, d: Real| -> [Option<Real>; 8] {
            let mut r = [None; 8];
            r[i] = Some(d);
            r
        };
        let pair = {
            let mut r = [None; 8];
            r[6] = Some(0.7);
            r[7] = Some(0.8);
            r
        };
        let cases: [(&str, [Option<Real>; 8], usize); 4] = [
            ("one (right)", only(6, 0.6), 1),
            ("two (right, front-right)", pair, 2),
            ("right wall y=-0.8", wall_readings(&nom, None, Some(0.8)), 3),
            ("right wall y=-0.6", wall_readings(&nom, None, Some(0.6)), 3),
        ];
        for (name, readings, n_blocked) in cases {
            let mut nodes = nom;
            let (mut lo, mut hi) = (Real::INFINITY, Real::NEG_INFINITY);
            for _ in 0..2000 {
                let st = morph_step(&mut nodes, &nom, &readings, &p, DT);
                assert_eq!(
                    st.obstructed.iter().filter(|&&o| o).count(),
                    n_blocked,
                    "{name}"
                );
                lo = lo.min(st.area_ratio);
                hi = hi.max(st.area_ratio);
            }
            println!("{name}: area ratio in [{lo:.3}, {hi:.3}]");
            assert!(
                lo >= 0.8 && hi <= 1.05,
                "{name}: area ratio in [{lo}, {hi}]"
            );
            // Block ends: relax back, radius change ≤ relax_rate·dt per step.
            let free = [None; 8];
            let mut last = 0.0;
            for _ in 0..4000 {
                let before = radii(&nodes);
                let st = morph_step(&mut nodes, &nom, &free, &p, DT);
                let after = radii(&nodes);
                for i in 0..8 {
                    assert!(
                        (after[i] - before[i]).abs() <= p.relax_rate * DT + 1e-12,
                        "{name} node {i}"
                    );
                }
                last = st.area_ratio;
            }
            assert!((last - 1.0).abs() < 5e-4, "{name}: final area ratio {last}");
            for i in 0..8 {
                assert!(
                    (nodes[i] - nom[i]).length() < 1e-3,
                    "{name} node {i}: {} vs {}",
                    nodes[i],
                    nom[i]
                );
            }
        }
    }

    /// ALGORITHM.md §3's sequence: block → partial unblock → free.
    /// Returns (min, max, final) area ratio.
    fn block_partial_free(p: &MorphParams) -> (Real, Real, Real) {
        let nom = nominal_nodes(A_F, B_F);
        let wall = wall_readings(&nom, None, Some(0.6));
        let mut partial = [None; 8];
        partial[6] = wall[6];
        let mut nodes = nom;
        let (mut lo, mut hi) = (Real::INFINITY, Real::NEG_INFINITY);
        let mut last = 0.0;
        for (readings, steps) in [(wall, 600), (partial, 600), ([None; 8], 3000)] {
            for _ in 0..steps {
                let st = morph_step(&mut nodes, &nom, &readings, p, DT);
                lo = lo.min(st.area_ratio);
                hi = hi.max(st.area_ratio);
                last = st.area_ratio;
            }
        }
        (lo, hi, last)
    }

    #[test]
    fn block_partial_unblock_free_keeps_area() {
        let p = MorphParams::default();
        let (lo, hi, last) = block_partial_free(&p);
        // Measured: [0.998, 1.017], final 1.0000.
        println!(
            "block/partial/free, area hold: area ratio in [{lo:.3}, {hi:.3}], final {last:.4}"
        );
        assert!(lo >= 0.98 && hi <= 1.02, "[{lo}, {hi}]");
        assert!((last - 1.0).abs() < 5e-4, "{last}");
        // The literal relaxation rule dips (measured 0.939).
        let (lo, _, last) = block_partial_free(&MorphParams {
            area_hold: false,
            ..p
        });
        println!("block/partial/free, literal: min area ratio {lo:.3}, final {last:.4}");
        assert!(lo < 0.96, "{lo}");
        assert!((last - 1.0).abs() < 5e-4, "{last}");
    }

    #[test]
    fn corridor_narrower_than_formation_only_front_and_rear_free() {
        // 1.2 m corridor: walls at ±0.6; ALGORITHM.md §3 says the area falls
        // below 0.8 (0.71) since only nodes 0 and 4 stay free.
        let p = MorphParams::default();
        let nom = nominal_nodes(A_F, B_F);
        let readings = wall_readings(&nom, Some(0.6), Some(0.6));
        let mut nodes = nom;
        let mut st = morph_step(&mut nodes, &nom, &readings, &p, DT);
        for _ in 0..2000 {
            st = morph_step(&mut nodes, &nom, &readings, &p, DT);
        }
        assert_eq!(
            st.obstructed,
            [false, true, true, true, false, true, true, true]
        );
        let cap0 = (1.5 * A_F - p.m_c).min(1.5 * A_F);
        assert!((nodes[0].x - cap0).abs() < 1e-9 && (nodes[4].x + cap0).abs() < 1e-9);
        println!("corridor 1.2 m: area ratio {:.3}", st.area_ratio);
        assert!(
            st.area_ratio < 0.8 && st.area_ratio > 0.6,
            "{}",
            st.area_ratio
        );
    }
}
