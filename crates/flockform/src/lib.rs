//! # flockform
//!
//! Plans and simulates the flocking of groups of small wheeled mobile robots
//! through cluttered environments, after *Mobile Dynamically Reformable
//! Formations for Efficient Flocking Behavior in Complex Environments*
//! (MDRRF). See `ARCHITECTURE.md` for the map of modules.

pub mod bench;
pub mod experiment;
pub mod formation;
pub mod geometry;
pub mod guidance;
pub mod math;
pub mod methods;
pub mod metrics;
pub mod orca;
pub mod output;
pub mod params;
pub mod planner;
pub mod render;
pub mod rng;
pub mod robot;
pub mod scenario;
pub mod sim;
pub mod spatial;
pub mod world;
