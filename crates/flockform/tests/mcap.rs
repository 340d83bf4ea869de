//! `run.mcap` through the library: the `mcap` output is written only when
//! named, and the file read back with the `mcap` crate's own reader holds
//! a pose message per observed step equal to trajectory.csv. (The whole
//! file is checked from Python, python/tests/test_mcap.py.)
#![cfg(feature = "mcap")]

use flockform::run::draw::DrawOptions;
use flockform::run::outputs::output_names;
use flockform::run::{Outputs, RunOptions, Runner};
use flockform::scenario;
use std::collections::BTreeMap;

#[test]
fn all_leaves_mcap_out_and_naming_it_writes_poses_equal_to_the_trajectory() {
    let all = Outputs::parse(&["all".into()], &output_names(), "--outputs").unwrap();
    assert!(!all.has("mcap") && all.has("trajectory"));
    assert_eq!(all, Outputs::all());
    let both = Outputs::parse(&["all".into(), "mcap".into()], &output_names(), "--outputs");
    assert!(both.unwrap().has("mcap"));

    let dir = tempfile::tempdir().unwrap();
    let (sc, _) = scenario::load("open-field").unwrap();
    let named = Outputs::parse(
        &["mcap".into(), "trajectory".into()],
        &output_names(),
        "--outputs",
    )
    .unwrap();
    let mut sinks = named.sinks(dir.path(), 20, &DrawOptions::default());
    let outcome = Runner::new(&sc)
        .options(RunOptions {
            max_steps: Some(40),
            record_every: Some(20),
            ..Default::default()
        })
        .run(&mut sinks)
        .unwrap();
    drop(sinks);
    assert_eq!(outcome.summary.steps, 40);

    let bytes = std::fs::read(dir.path().join("run.mcap")).unwrap();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut poses = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        *counts.entry(m.channel.topic.clone()).or_default() += 1;
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        if m.channel.topic == "/robots/poses" {
            assert_eq!(schema.name, "foxglove.PosesInFrame");
            poses.push(serde_json::from_slice::<serde_json::Value>(&m.data).unwrap());
        }
    }
    assert_eq!(counts["/robots/poses"], 41, "{counts:?}");
    assert_eq!(counts["/robots/speeds"], 41);
    assert_eq!(counts["/formations"], 3, "frames at steps 0, 20, 40");
    assert_eq!(
        counts["/tf"],
        41 + 3,
        "robots every step, formations per frame"
    );
    assert_eq!(counts["/world"], 1);

    let trajectory = std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap();
    let rows: Vec<Vec<&str>> = trajectory
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let agents = outcome.summary.agents;
    assert_eq!(rows.len(), 41 * agents);
    for (k, msg) in poses.iter().enumerate() {
        for i in [0, agents - 1] {
            let row = &rows[k * agents + i];
            let p = &msg["poses"][i]["position"];
            assert_eq!(p["x"].as_f64().unwrap(), row[3].parse::<f64>().unwrap());
            assert_eq!(p["y"].as_f64().unwrap(), row[4].parse::<f64>().unwrap());
        }
    }
}
