//! Start/goal pairs drawn on a ROS map from each seed (`compare --map M
//! --pairs N`, a sweep plan's `map` with `pairs`): the map benchmark of
//! any map, as `--randomize` is for generators.
//!
//! A pair is two cells of the map's largest free region
//! ([`OccupancyMap::census`]) with room for the whole formation at both
//! ends — clearance at least the larger semi-axis plus a body and a cell,
//! `max(a_f, b_f) + body reach + resolution` — in the one part of that
//! region where the route's clearance (the route search's need) connects
//! the most such cells, at least `min_distance` apart in a straight line,
//! drawn uniformly from the seed ([`PairCells::draw`]). The route check
//! of the run then plans the route; a pair it refuses is a refused row.

use crate::math::Real;
use crate::scenario::Scenario;
use crate::world::census::PairCells;
use crate::world::map::{OccupancyMap, UnknownCells};
use std::path::Path;
use std::sync::{Arc, OnceLock};

/// Default least straight distance between a drawn start and its goal, m.
pub const DEFAULT_PAIR_DISTANCE: Real = 5.0;

/// The generator-parameter names a drawn pair is recorded under
/// (`param.start_x`, … in runs.csv).
pub const PAIR_PARAMS: [&str; 4] = ["start_x", "start_y", "goal_x", "goal_y"];

/// How pairs are drawn on a map.
#[derive(Clone, Debug)]
pub struct MapPairs {
    /// The map's YAML path (relative to the working folder).
    pub map: String,
    /// Least straight distance between a start and its goal, m.
    pub min_distance: Real,
    /// Agents of the formation the pairs must fit (the comparison's
    /// `agents`, default the scenario default of 15).
    pub agents: usize,
    cells: Arc<OnceLock<Result<PairCells, String>>>,
}

impl PartialEq for MapPairs {
    fn eq(&self, o: &Self) -> bool {
        self.map == o.map && self.min_distance == o.min_distance && self.agents == o.agents
    }
}

impl MapPairs {
    /// Pairs on `map`, at least `min_distance` m apart, for `agents` agents.
    pub fn new(map: &str, min_distance: Real, agents: usize) -> Self {
        MapPairs {
            map: map.into(),
            min_distance,
            agents,
            cells: Arc::default(),
        }
    }

    /// The candidate cells (read and computed once): an error naming the
    /// map when it cannot be read.
    fn cells(&self) -> &Result<PairCells, String> {
        self.cells.get_or_init(|| {
            let map = OccupancyMap::load(Path::new(&self.map))
                .map_err(|e| format!("{e}\n  hint: {}", e.hint))?;
            let mut sc = Scenario::on_map(&self.map, ([0.0, 0.0], None), ([1.0, 0.0], None));
            sc.agents = self.agents;
            let g = &sc.groups()[0];
            let r = map.meta.resolution;
            let path_need = g.route_search().need;
            let (a_f, b_f) = g.size();
            let end_need = a_f.max(b_f) + g.robot.body_reach() + r;
            let census = map.census(UnknownCells::Occupied);
            Ok(map.pair_cells(&census, 0, path_need, end_need))
        })
    }

    /// Checks that the map can be read and holds candidate cells.
    pub fn check(&self) -> Result<(), String> {
        match self.cells() {
            Err(e) => Err(e.clone()),
            Ok(c) if c.cells.len() < 2 => Err(format!(
                "{}: no two places of the largest free region have room for a formation of {} agents\n  hint: `flockform map {}` shows the free space; try fewer agents",
                self.map, self.agents, self.map
            )),
            Ok(_) => Ok(()),
        }
    }

    /// Seed `seed`'s pair as generator-style parameters (the names of
    /// [`PAIR_PARAMS`], values to the millimetre); empty when no pair
    /// could be drawn.
    pub fn params(&self, seed: u64) -> Vec<(String, String)> {
        let Ok(cells) = self.cells() else {
            return Vec::new();
        };
        match cells.draw(seed, self.min_distance) {
            Some((a, b)) => PAIR_PARAMS
                .iter()
                .zip([a.x, a.y, b.x, b.y])
                .map(|(k, v)| (k.to_string(), format!("{v:.3}")))
                .collect(),
            None => Vec::new(),
        }
    }

    /// The scene of a pair's parameters ([`MapPairs::params`]): the map
    /// from the start to the goal, everything else defaulted
    /// ([`Scenario::on_map`]); an error when there is no pair.
    pub fn scene(&self, params: &[(String, String)]) -> Result<Scenario, String> {
        let value = |k: &str| {
            params
                .iter()
                .find(|(n, _)| n == k)
                .and_then(|(_, v)| v.parse::<f64>().ok())
        };
        let v: Option<Vec<f64>> = PAIR_PARAMS.iter().map(|k| value(k)).collect();
        match v.as_deref() {
            Some(&[sx, sy, gx, gy]) => Ok(Scenario::on_map(
                &self.map,
                ([sx, sy], None),
                ([gx, gy], None),
            )),
            _ => Err(format!(
                "no start and goal at least {} m apart could be drawn on {} (in the part of its free space with room for the formation: {} places)",
                self.min_distance,
                self.map,
                self.cells().as_ref().map_or(0, |c| c.cells.len())
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hall() -> String {
        format!(
            "{}/../../scenarios/maps/hall.yaml",
            env!("CARGO_MANIFEST_DIR")
        )
    }

    #[test]
    fn pairs_are_the_seeds_and_each_one_is_a_scene_with_a_route() {
        let pairs = MapPairs::new(&hall(), 6.0, 15);
        pairs.check().unwrap();
        let mut seen = Vec::new();
        for seed in 1..=4 {
            let p = pairs.params(seed);
            assert_eq!(p.len(), 4, "seed {seed}");
            assert_eq!(p, pairs.params(seed), "the same seed, the same pair");
            let sc = pairs.scene(&p).unwrap();
            let (s, g) = (
                sc.start.as_ref().unwrap().position,
                sc.goal.as_ref().unwrap().position,
            );
            let d = ((s[0] - g[0]).powi(2) + (s[1] - g[1]).powi(2)).sqrt();
            assert!(d >= 6.0 - 1e-3, "seed {seed}: {d}");
            // The run's own check (validate + route) accepts it.
            let src = crate::scenario::Source::Scenario {
                scenario: Box::new(sc),
                label: "pair".into(),
            };
            crate::scenario::Scenario::prepare(&src, &Default::default())
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            seen.push(p);
        }
        seen.dedup();
        assert_eq!(seen.len(), 4, "different seeds draw different pairs");
        assert!(pairs.scene(&[]).unwrap_err().contains("could be drawn"));
        let none = MapPairs::new("no/such.yaml", 6.0, 15);
        assert!(none.check().unwrap_err().contains("no/such.yaml"));
        assert!(none.params(1).is_empty());
    }
}
