//! # flockform
//!
//! Plans and simulates the flocking of groups of small wheeled mobile robots
//! through cluttered environments, after *Mobile Dynamically Reformable
//! Formations for Efficient Flocking Behavior in Complex Environments*
//! (MDRRF). See `ARCHITECTURE.md` for the map of modules.
//!
//! # Layers
//!
//! The modules form layers; a module uses only modules of lower layers
//! (never one of its own layer or above), so the module graph has no
//! cycle. From the bottom:
//!
//! `math` < `rng` < `params` < `geometry` < {`world`, `robot`,
//! `formation`, `orca`} < `planner` < `guidance` < `spatial` < `methods` <
//! `sim` < `output` < `metrics` < `render` < `scenario` < `run` <
//! {`experiment`, `learn`} < `bench`
//!
//! `planner` sits above `robot` because the agent planner plans for the
//! robot it drives (its ray fan and limits); `experiment` (many runs) runs
//! each job through `run` (one scenario with outputs). `tests/layers.rs`
//! checks every `crate::` path of the sources against this order.

pub mod bench;
pub mod experiment;
pub mod formation;
pub mod geometry;
pub mod guidance;
pub mod learn;
pub mod math;
pub mod methods;
pub mod metrics;
pub mod orca;
pub mod output;
pub mod params;
pub mod planner;
#[cfg(feature = "render")]
pub mod render;
pub mod rng;
pub mod robot;
pub mod run;
pub mod scenario;
pub mod sim;
pub mod spatial;
pub mod world;
