"""`run.mcap` read back with the `mcap` package (an independent reader):
channels and their Foxglove schemas, message counts against the run's
other files, and values equal to trajectory.csv and timeseries.csv.

The binary is $FLOCKFORM_BIN (default target/release/flockform); the
scenes are the repository's crossing (two groups, posts) with a wall added
east's goal moved near and the time cut to 12 s."""

import csv
import json
import math
import os
import re
import subprocess
from pathlib import Path

import pytest
from mcap.reader import make_reader

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("FLOCKFORM_BIN", ROOT / "target" / "release" / "flockform"))

FOXGLOVE = {
    "/world": "foxglove.SceneUpdate",
    "/robots": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransforms",
    "/robots/poses": "foxglove.PosesInFrame",
    "/robots/speeds": "flockform.AgentSpeeds",
    "/formations": "foxglove.SceneUpdate",
    "/routes": "foxglove.SceneUpdate",
    "/series": "flockform.Series",
    "/events": "foxglove.Log",
}


def scene_text():
    text = (ROOT / "scenarios" / "crossing.toml").read_text()
    text = re.sub(r"(?m)^time_limit = .*$", "time_limit = 12.0", text)
    text = re.sub(r'(?m)^name = "crossing"', 'name = "crossing-mcap"', text, count=1)
    # East's goal 0.8 m ahead: its agents arrive (events) within the 12 s.
    text = text.replace("goal = { position = [7.0, 0.0]", "goal = { position = [-6.2, 0.0]")
    # A wall far from both paths, so the world has a polygon.
    return text + (
        "\n[[world.obstacles]]\n"
        'kind = "wall"\n'
        "points = [[-9.0, 8.0], [-6.0, 8.0], [-6.0, 9.0]]\n"
        "thickness = 0.1\n"
    )


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    if not BIN.exists():
        pytest.fail(f"{BIN} not found: build it (cargo build --release) or set FLOCKFORM_BIN")
    tmp = tmp_path_factory.mktemp("mcap")
    scene = tmp / "scene.toml"
    scene.write_text(scene_text())
    out = tmp / "run"
    subprocess.run(
        [str(BIN), "run", str(scene), "--seed", "3", "--out", str(out),
         "--outputs", "trajectory,timeseries,events,recording,mcap", "--record-every", "10"],
        check=True,
        capture_output=True,
    )
    return out


def read_messages(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = [
            (channel.topic, message.log_time, json.loads(message.data))
            for _, channel, message in reader.iter_messages(log_time_order=False)
        ]
    with open(path, "rb") as f:
        reader = make_reader(f)
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    with open(path, "rb") as f:
        reader = make_reader(f)
        attachments = {a.name: a for a in reader.iter_attachments()}
    return summary, messages, metadata, attachments


@pytest.fixture(scope="module")
def mcap(run):
    return read_messages(run / "run.mcap")


def conforms(value, schema, where="$"):
    """Checks `value` against the JSON Schema subset the file uses (type,
    properties, required, items, minimum, maximum); returns problems."""
    problems = []
    kind = schema.get("type")
    kinds = kind if isinstance(kind, list) else [kind] if kind else []
    names = {"object": dict, "array": list, "string": str, "boolean": bool, "null": type(None)}
    ok = not kinds or any(
        (k == "number" and isinstance(value, (int, float)) and not isinstance(value, bool))
        or (k == "integer" and isinstance(value, int) and not isinstance(value, bool))
        or (k in names and isinstance(value, names[k]))
        for k in kinds
    )
    if not ok:
        return [f"{where}: {value!r} is not {kinds}"]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if "minimum" in schema and value < schema["minimum"]:
            problems.append(f"{where}: {value} < {schema['minimum']}")
        if "maximum" in schema and value > schema["maximum"]:
            problems.append(f"{where}: {value} > {schema['maximum']}")
    if isinstance(value, dict):
        for key in schema.get("required", []):
            if key not in value:
                problems.append(f"{where}: missing `{key}`")
        for key, sub in schema.get("properties", {}).items():
            if key in value:
                problems += conforms(value[key], sub, f"{where}.{key}")
    if isinstance(value, list) and "items" in schema:
        for i, item in enumerate(value):
            problems += conforms(item, schema["items"], f"{where}[{i}]")
    return problems


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_every_channel_has_its_foxglove_schema_in_json(mcap):
    summary, messages, _, _ = mcap
    topics = {c.topic: c for c in summary.channels.values()}
    assert set(topics) == set(FOXGLOVE)
    for topic, name in FOXGLOVE.items():
        channel = topics[topic]
        assert channel.message_encoding == "json", topic
        schema = summary.schemas[channel.schema_id]
        assert (schema.name, schema.encoding) == (name, "jsonschema"), topic
        assert json.loads(schema.data)["title"] == name
    # Every message has its channel's schema's required fields and types.
    schemas = {t: json.loads(summary.schemas[c.schema_id].data) for t, c in topics.items()}
    seen = set()
    for topic, _, data in messages:
        # One of each kind checked whole (a few hundred are the same shape).
        if topic in seen and topic not in ("/world", "/routes", "/formations"):
            continue
        seen.add(topic)
        assert conforms(data, schemas[topic], topic) == [], topic
    assert seen == set(FOXGLOVE)


def test_message_counts_match_the_runs_other_files(run, mcap):
    summary, messages, _, _ = mcap
    trajectory = read_csv(run / "trajectory.csv")
    series = read_csv(run / "timeseries.csv")
    events = json.loads((run / "events.json").read_text())
    lines = (run / "recording.jsonl").read_text().splitlines()
    frames = [json.loads(l) for l in lines[1:] if l.startswith('{"t"')]
    run_summary = json.loads((run / "summary.json").read_text())
    agents, steps = run_summary["agents"], run_summary["steps"]
    assert agents == 30 and len(trajectory) == agents * (steps + 1)

    counts = {}
    for topic, _, _ in messages:
        counts[topic] = counts.get(topic, 0) + 1
    stats = summary.statistics.channel_message_counts
    assert sum(stats.values()) == len(messages)
    robot_tfs = [d for t, _, d in messages if t == "/tf" and d["transforms"][0]["child_frame_id"] == "robot_0"]
    formation_tfs = [d for t, _, d in messages if t == "/tf" and d["transforms"][0]["child_frame_id"] == "formation_0"]
    assert len(robot_tfs) == steps + 1
    assert all(len(d["transforms"]) == agents for d in robot_tfs)
    assert len(formation_tfs) == len(frames)
    assert counts["/robots/poses"] == counts["/robots/speeds"] == steps + 1
    assert counts["/series"] == len(series)
    assert counts["/formations"] == len(frames) == steps // 10 + 1
    assert counts["/events"] == len(events) > 0
    logs = [(t, d) for topic, t, d in messages if topic == "/events"]
    for (log_time, log), event in zip(logs, events):
        assert log_time == round(event["t"] * 1e9)
        assert f"agent {event['agent']} arrived" == log["message"] or event["kind"] != "arrived"
    assert counts["/world"] == counts["/robots"] == 1
    # Each group plans its route before the first step: one update each.
    routes = [e for t, _, d in messages if t == "/routes" for e in d["entities"]]
    assert sorted(e["id"] for e in routes) == ["route_0", "route_1"]
    (robots,) = [d for t, _, d in messages if t == "/robots"]
    assert [e["frame_id"] for e in robots["entities"]] == [f"robot_{i}" for i in range(agents)]
    assert all(e["frame_locked"] for e in robots["entities"])
    (world,) = [d for t, _, d in messages if t == "/world"]
    walls = next(e for e in world["entities"] if e["id"] == "walls")
    posts = {(c["pose"]["position"]["x"], c["pose"]["position"]["y"]) for c in walls["cylinders"]}
    assert {(2.5, 2.5), (-2.5, -2.5), (2.5, -2.5), (-2.5, 2.5)} <= posts
    assert walls["triangles"], "the wall, extruded"


def test_poses_speeds_and_series_equal_trajectory_and_timeseries_csv(run, mcap):
    _, messages, _, _ = mcap
    trajectory = read_csv(run / "trajectory.csv")
    series = read_csv(run / "timeseries.csv")
    poses = [(t, d) for topic, t, d in messages if topic == "/robots/poses"]
    speeds = [d for topic, _, d in messages if topic == "/robots/speeds"]
    agents = len(poses[0][1]["poses"])
    steps = len(poses)
    checked = 0
    for k in sorted({0, 1, steps // 3, steps // 2, steps - 1}):
        log_time, msg = poses[k]
        for i in sorted({0, 7, agents // 2, agents - 1}):
            row = trajectory[k * agents + i]
            assert int(row["agent"]) == i
            t = float(row["t"])
            assert log_time == round(t * 1e9)
            stamp = msg["timestamp"]
            assert stamp["sec"] * 10**9 + stamp["nsec"] == log_time
            p = msg["poses"][i]
            assert p["position"]["x"] == float(row["x"])
            assert p["position"]["y"] == float(row["y"])
            q = p["orientation"]
            heading = 2 * math.atan2(q["z"], q["w"])
            diff = (heading - float(row["heading"]) + math.pi) % (2 * math.pi) - math.pi
            assert abs(diff) <= 1e-3, (k, i, heading, row["heading"])
            assert speeds[k]["v"][i] == float(row["v"])
            assert speeds[k]["omega"][i] == float(row["omega"])
            checked += 1
    assert checked >= 16
    rows = [d for topic, _, d in messages if topic == "/series"]
    for k in sorted({0, len(rows) // 2, len(rows) - 1}):
        for key, cell in series[k].items():
            want = None if cell == "" else float(cell)
            assert rows[k][key] == want, (k, key)


def test_formations_follow_the_recording_and_the_file_names_the_run(run, mcap):
    _, messages, metadata, attachments = mcap
    lines = (run / "recording.jsonl").read_text().splitlines()
    frames = [json.loads(l) for l in lines[1:] if l.startswith('{"t"')]
    updates = [(t, d) for topic, t, d in messages if topic == "/formations"]
    for (log_time, update), frame in zip(updates, frames):
        assert log_time == round(frame["t"] * 1e9)
        for k, (entity, group) in enumerate(zip(update["entities"], frame["g"])):
            assert entity["id"] == f"formation_{k}"
            boundary = entity["lines"][0]["points"]
            flat = [c for p in boundary for c in (p["x"], p["y"])]
            assert len(flat) >= len(group["b"]) > 0
            assert len(entity["cubes"]) == len(group["n"]) // 2
            centre = entity["arrows"][0]["pose"]["position"]
            assert [centre["x"], centre["y"]] == group["c"]
    run_summary = json.loads((run / "summary.json").read_text())
    meta = metadata["flockform.run"]
    assert meta["scenario"] == "crossing-mcap"
    assert meta["seed"] == "3"
    assert meta["groups"] == "east,north"
    assert meta["state_hash"] == run_summary["state_hash"]
    attached = json.loads(attachments["summary.json"].data)
    assert attached["state_hash"] == run_summary["state_hash"]
    assert attached["steps"] == run_summary["steps"]


def test_mcap_is_written_only_when_named(tmp_path):
    out = tmp_path / "run"
    scene = tmp_path / "scene.toml"
    scene.write_text(scene_text().replace("time_limit = 12.0", "time_limit = 1.0"))
    subprocess.run([str(BIN), "run", str(scene), "--out", str(out), "--no-render"],
                   check=True, capture_output=True)
    assert (out / "trajectory.csv").exists()
    assert not (out / "run.mcap").exists()
    listed = json.loads((out / "summary.json").read_text())["files"]
    assert "run.mcap" not in listed
