//! What a group method draws: its state copied into a [`GroupSample`] for
//! the recording (`GroupMethod::sample`), and the kind of boundary it has.

use crate::math::{Real, Vec2};
use serde::{Deserialize, Serialize};

/// Kind of formation boundary a group draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum BoundaryKind {
    /// No boundary (boids, Olfati-Saber).
    #[default]
    None,
    /// The fixed nominal ellipse (FRF).
    Ellipse,
    /// Cardinal cubic spline polyline (MDRRF-CC), drawn dotted.
    Spline,
    /// Two least-squares quartics (MDRRF-LS), drawn solid.
    LsFit,
}

/// One group (formation) at one sampled instant, world coordinates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct GroupSample {
    /// Formation centre p_cm, m.
    pub center: Vec2,
    /// Formation heading ψ, rad.
    pub heading: Real,
    /// Control nodes p_c1..p_c8 (empty for methods without them).
    pub nodes: Vec<Vec2>,
    /// End of each sensor ray (the hit point, or the ray's reach when free).
    pub sensor_ends: Vec<Vec2>,
    /// Whether each sensor is obstructed.
    pub sensor_blocked: Vec<bool>,
    /// Kind of boundary in `boundary`.
    pub boundary_kind: BoundaryKind,
    /// Closed boundary polyline (first point not repeated), m.
    pub boundary: Vec<Vec2>,
    /// Reference point of each of the group's agents, m.
    pub refs: Vec<Vec2>,
    /// Control-polygon area over nominal (1 when not applicable).
    pub area_ratio: Real,
}
