//! Recordings read by `render`: every field is checked on reading, so a
//! damaged or edited `recording.jsonl` is bad input with its line, never a
//! panic, and a failed redraw leaves the pictures already in the folder as
//! they were (issue 29).

#![cfg(feature = "render")]

use flockform::run::draw::{DrawOptions, render_folder};
use flockform::run::outputs::{output_names, picture_names};
use flockform::run::{Outputs, RunFolder, RunOptions, Runner, SinkError};
use flockform::scenario::{self, Overrides};
use proptest::prelude::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A finished run folder of two formations (so the recording has several
/// groups and routes) with its recording and a snapshot.
fn good_run() -> &'static (tempfile::TempDir, PathBuf) {
    static RUN: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("run");
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/crossing.toml");
        let (sc, _) = scenario::load(path.to_str().unwrap()).expect("crossing loads");
        let sc = sc.with(&Overrides::default());
        let names: Vec<String> = ["recording", "snapshot"].map(String::from).to_vec();
        let outputs = Outputs::parse(&names, &output_names(), "--outputs").unwrap();
        let folder = RunFolder::begin(&out).unwrap();
        folder.write("scenario.toml", &sc.to_toml()).unwrap();
        let mut sinks = outputs.sinks(folder.stage(), 40, &DrawOptions::default());
        let outcome = Runner::new(&sc)
            .options(RunOptions {
                max_steps: Some(400),
                record_every: Some(40),
                ..Default::default()
            })
            .run(&mut sinks)
            .unwrap();
        drop(sinks);
        folder.commit(&outcome.summary).unwrap();
        (dir, out)
    })
}

fn snapshot_only() -> flockform::render::Pictures {
    Outputs::parse(&["snapshot".into()], &picture_names(), "--outputs")
        .unwrap()
        .pictures()
}

/// A copy of the good run folder with `recording` as its recording.
fn folder_with(recording: &str) -> tempfile::TempDir {
    let (_, good) = good_run();
    let dir = tempfile::tempdir().unwrap();
    for f in ["scenario.toml", "snapshot.png", "snapshot.svg"] {
        std::fs::copy(good.join(f), dir.path().join(f)).unwrap();
    }
    std::fs::write(dir.path().join("recording.jsonl"), recording).unwrap();
    dir
}

fn good_lines() -> Vec<String> {
    let (_, good) = good_run();
    std::fs::read_to_string(good.join("recording.jsonl"))
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

/// Replaces the `k`-th JSON value (depth first) of `v` as `how` says:
/// 0–6 a strange number or null, 7 an emptied array, 8 an array cut to one
/// element, 9 an array with its first element repeated. Returns whether
/// something changed.
fn mutate(v: &mut Value, k: &mut usize, how: usize) -> bool {
    if *k == 0 {
        let strange = [1e300, -1e300, 1e15, 255.5, -1.0, 0.0];
        match (how, &mut *v) {
            (0..=5, _) => *v = serde_json::json!(strange[how]),
            (6, _) => *v = Value::Null,
            (7, Value::Array(a)) => a.clear(),
            (8, Value::Array(a)) => a.truncate(1),
            (9, Value::Array(a)) if !a.is_empty() => a.push(a[0].clone()),
            _ => *v = Value::Null,
        }
        return true;
    }
    *k -= 1;
    match v {
        Value::Array(a) => a.iter_mut().any(|x| mutate(x, k, how)),
        Value::Object(o) => o.values_mut().any(|x| mutate(x, k, how)),
        _ => false,
    }
}

/// Values in `v`, itself included.
fn count(v: &Value) -> usize {
    1 + match v {
        Value::Array(a) => a.iter().map(count).sum(),
        Value::Object(o) => o.values().map(count).sum(),
        _ => 0,
    }
}

/// Draws `dir` and checks the promise: either it draws, or it is bad input
/// naming the recording, and then the earlier snapshot is untouched.
fn draws_or_refuses_cleanly(dir: &Path) -> Result<(), String> {
    let before = std::fs::read(dir.join("snapshot.png")).unwrap();
    match render_folder(dir, &DrawOptions::default(), snapshot_only()) {
        Ok(_) => Ok(()),
        Err(SinkError::Bad(m)) => {
            if !m.contains("recording.jsonl") && !m.contains("scenario.toml") {
                return Err(format!("a message without the file: {m}"));
            }
            if std::fs::read(dir.join("snapshot.png")).unwrap() != before {
                return Err(format!("a refused redraw changed snapshot.png: {m}"));
            }
            Ok(())
        }
        Err(e) => Err(format!("not bad input: {e}")),
    }
}

#[test]
fn render_refuses_empty_short_and_odd_routes_and_keeps_the_earlier_pictures() {
    let lines = good_lines();
    let route = lines
        .iter()
        .position(|l| l.starts_with("{\"route\""))
        .expect("the run planned routes");
    for (name, points) in [
        ("empty", "[]"),
        ("one point", "[1.0,2.0]"),
        ("odd", "[1.0,2.0,3.0]"),
    ] {
        let mut l = lines.clone();
        let mut v: Value = serde_json::from_str(&l[route]).unwrap();
        v["route"]["p"] = serde_json::from_str(points).unwrap();
        l[route] = v.to_string();
        let dir = folder_with(&(l.join("\n") + "\n"));
        let before = std::fs::read(dir.path().join("snapshot.png")).unwrap();
        let err = render_folder(dir.path(), &DrawOptions::default(), snapshot_only())
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(&format!("recording.jsonl:{}", route + 1)) && err.contains("route"),
            "{name}: {err}"
        );
        assert_eq!(
            std::fs::read(dir.path().join("snapshot.png")).unwrap(),
            before,
            "{name}: the good snapshot stays"
        );
        assert!(!dir.path().join(".render.partial").exists());
    }
}

/// A change to one line of a recording.
type Edit = dyn Fn(&mut Value);

#[test]
fn render_refuses_far_times_unknown_groups_extra_states_and_odd_flags() {
    let lines = good_lines();
    let frame = lines
        .iter()
        .position(|l| l.starts_with("{\"t\""))
        .expect("frames");
    let route = lines
        .iter()
        .position(|l| l.starts_with("{\"route\""))
        .unwrap();
    let edits: Vec<(&str, usize, Box<Edit>, &str)> = vec![
        (
            "late frame",
            frame,
            Box::new(|v| v["t"] = 1e15.into()),
            "t = ",
        ),
        (
            "no such group",
            route,
            Box::new(|v| v["route"]["g"] = 7.into()),
            "group 7",
        ),
        (
            "far route point",
            route,
            Box::new(|v| v["route"]["p"][0] = 1e300.into()),
            "route",
        ),
        (
            "extra group state",
            frame,
            Box::new(|v| {
                let g = v["g"][0].clone();
                v["g"].as_array_mut().unwrap().push(g);
            }),
            "group states",
        ),
        (
            "far control node",
            frame,
            Box::new(|v| v["g"][0]["c"][0] = 1e300.into()),
            "group 0",
        ),
        (
            "half a flag",
            frame,
            Box::new(|v| v["a"][5] = 255.5.into()),
            "flags",
        ),
    ];
    for (name, at, edit, needle) in edits {
        let mut l = lines.clone();
        let mut v: Value = serde_json::from_str(&l[at]).unwrap();
        edit(&mut v);
        l[at] = v.to_string();
        let dir = folder_with(&(l.join("\n") + "\n"));
        let err = match render_folder(dir.path(), &DrawOptions::default(), snapshot_only()) {
            Ok(_) => panic!("{name}: drawn"),
            Err(e) => e.to_string(),
        };
        assert!(
            err.contains(&format!("recording.jsonl:{}", at + 1)) && err.contains(needle),
            "{name}: {err}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(120))]

    /// Any one value of any line replaced, emptied, cut or repeated: the
    /// redraw draws or is bad input naming the file, never a panic, and a
    /// refused one leaves the pictures as they were.
    #[test]
    fn render_of_a_mutated_recording_draws_or_refuses_never_panics(
        line in 0usize..64,
        node in 0usize..4096,
        how in 0usize..10,
    ) {
        let mut lines = good_lines();
        let at = line % lines.len();
        let mut v: Value = serde_json::from_str(&lines[at]).unwrap();
        let mut k = node % count(&v);
        prop_assert!(mutate(&mut v, &mut k, how));
        lines[at] = v.to_string();
        let dir = folder_with(&(lines.join("\n") + "\n"));
        let outcome = std::panic::catch_unwind(|| draws_or_refuses_cleanly(dir.path()));
        prop_assert!(outcome.is_ok(), "render panicked on line {} mutated ({how})", at + 1);
        let checked = outcome.unwrap();
        prop_assert!(checked.is_ok(), "{}", checked.unwrap_err());
    }
}

/// The header names every group as the scenario does; a recording
/// written before names were recorded (no `name` keys, so the pictures
/// fall back to the scenario's names or `group K`) still reads and
/// renders; a name no scenario could give is refused at the header's line.
#[test]
fn header_names_the_groups_and_a_recording_without_names_still_renders() {
    let lines = good_lines();
    let h: Value = serde_json::from_str(&lines[0]).unwrap();
    let names: Vec<&str> = h["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["name"].as_str().unwrap_or(""))
        .collect();
    assert_eq!(names, ["east", "north"], "crossing.toml's names: {h}");
    let mut older = h.clone();
    for g in older["groups"].as_array_mut().unwrap() {
        g.as_object_mut().unwrap().remove("name");
    }
    let mut l = lines.clone();
    l[0] = older.to_string();
    let dir = folder_with(&(l.join("\n") + "\n"));
    let file =
        flockform::output::recording::RecordingFile::open(&dir.path().join("recording.jsonl"))
            .expect("an older header reads");
    use flockform::output::recording::FrameSource;
    assert_eq!(file.header().names(), ["", ""]);
    assert_eq!(file.header().map, None);
    render_folder(dir.path(), &DrawOptions::default(), snapshot_only()).expect("draws");

    let mut bad = h.clone();
    bad["groups"][1]["name"] = Value::from("no<script>");
    l[0] = bad.to_string();
    let dir = folder_with(&(l.join("\n") + "\n"));
    match render_folder(dir.path(), &DrawOptions::default(), snapshot_only()) {
        Err(SinkError::Bad(m)) => assert!(
            m.contains("recording.jsonl:1") && m.contains("no<script>") && m.contains("40 ASCII"),
            "{m}"
        ),
        other => panic!("a bad group name accepted: {other:?}"),
    }
}

/// A run on a ROS map records the map's YAML file and the hash of its
/// files in the recording's header; drawing the run again says nothing
/// while the map is as it was, warns naming the map's file once its image
/// changed, and refuses the run (bad input naming the image) once the
/// image is gone.
#[test]
fn render_warns_when_the_map_changed_since_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let maps = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/maps");
    for f in ["hall.toml", "hall.yaml", "hall.pgm"] {
        std::fs::copy(maps.join(f), dir.path().join(f)).unwrap();
    }
    let (sc, _) =
        scenario::load(dir.path().join("hall.toml").to_str().unwrap()).expect("hall loads");
    let sc = sc.with(&Overrides::default());
    let out = dir.path().join("run");
    let names: Vec<String> = ["recording", "snapshot"].map(String::from).to_vec();
    let outputs = Outputs::parse(&names, &output_names(), "--outputs").unwrap();
    let folder = RunFolder::begin(&out).unwrap();
    folder.write("scenario.toml", &sc.to_toml()).unwrap();
    let mut sinks = outputs.sinks(folder.stage(), 10, &DrawOptions::default());
    let outcome = Runner::new(&sc)
        .options(RunOptions {
            max_steps: Some(20),
            record_every: Some(10),
            ..Default::default()
        })
        .run(&mut sinks)
        .unwrap();
    drop(sinks);
    folder.commit(&outcome.summary).unwrap();

    let header: Value = serde_json::from_str(
        std::fs::read_to_string(out.join("recording.jsonl"))
            .unwrap()
            .lines()
            .next()
            .unwrap(),
    )
    .unwrap();
    let file = header["map"]["file"].as_str().unwrap();
    let hash = header["map"]["hash"].as_str().unwrap();
    assert!(
        file.ends_with("hall.yaml") && Path::new(file).is_absolute(),
        "{header}"
    );
    assert!(hash.starts_with("fnv1a64:") && hash.len() == 24, "{hash}");

    let draw = || render_folder(&out, &DrawOptions::default(), snapshot_only());
    assert_eq!(
        draw().unwrap().warnings,
        Vec::<String>::new(),
        "the map is as it was"
    );
    // One pixel of the image changed.
    let pgm = dir.path().join("hall.pgm");
    let mut bytes = std::fs::read(&pgm).unwrap();
    let last = bytes.len() - 1;
    bytes[last] = bytes[last].wrapping_add(1);
    std::fs::write(&pgm, &bytes).unwrap();
    let w = draw().unwrap().warnings;
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("warning: ")
            && w[0].contains("hall.yaml")
            && w[0].contains("changed since the run")
            && w[0].contains(hash)
            && w[0].contains("hint:"),
        "{}",
        w[0]
    );
    // The image gone: bad input naming it (nothing drawn over no map).
    std::fs::remove_file(&pgm).unwrap();
    match draw() {
        Err(SinkError::Bad(m)) => assert!(m.contains("hall.pgm") && m.contains("hint:"), "{m}"),
        other => panic!("drawn without the map: {other:?}"),
    }
    // A world without the recorded map (a library caller's own world) is told too.
    let stamp = flockform::world::map::MapStamp {
        file: file.into(),
        hash: hash.into(),
    };
    let w = flockform::run::draw::map_changed(Some(&stamp), None, Path::new("r.jsonl")).unwrap();
    assert!(
        w.contains("hall.yaml") && w.contains("cannot be read now"),
        "{w}"
    );
    assert_eq!(
        flockform::run::draw::map_changed(Some(&stamp), Some(&stamp), Path::new("r")),
        None
    );
    assert_eq!(
        flockform::run::draw::map_changed(None, None, Path::new("r")),
        None
    );
}
