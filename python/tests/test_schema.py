"""docs/scenario.schema.json checked as an editor checks a file, with an
independent validator (`jsonschema`, draft 2020-12): every built-in
scenario passes, and a mistake is reported at the key that is wrong (not as
a bare `oneOf` failure), with the ranges `flockform params` gives."""

import json
import os
import subprocess
import tomllib
from pathlib import Path

import pytest
from jsonschema import Draft202012Validator
from jsonschema.exceptions import best_match

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("FLOCKFORM_BIN", ROOT / "target" / "release" / "flockform"))
SCHEMA = json.loads((ROOT / "docs" / "scenario.schema.json").read_text())
VALIDATOR = Draft202012Validator(SCHEMA)

BASE = """
name = "x"
[world]
min = [-3.0, -4.0]
max = [13.0, 4.0]
[start]
position = [0.0, 0.0]
[goal]
position = [10.0, 0.0]
"""


def errors(text):
    return list(VALIDATOR.iter_errors(tomllib.loads(text)))


def only_error(text):
    errs = errors(text)
    assert errs, "the schema lets it pass"
    e = best_match(errs)
    return "/".join(str(p) for p in e.absolute_path), e.message


def builtin_texts():
    out = []
    for p in sorted((ROOT / "scenarios").glob("*.toml")):
        out.append((p.name, p.read_text()))
    if BIN.exists():
        for name in ["tunnel", "u-gap", "zigzag", "forest", "bottleneck", "swarm"]:
            o = subprocess.run([str(BIN), "scenarios", "show", name], capture_output=True, text=True)
            assert o.returncode == 0, o.stderr
            out.append((name, o.stdout))
    return out


def test_the_schema_is_a_valid_draft_2020_12_schema():
    Draft202012Validator.check_schema(SCHEMA)
    text = json.dumps(SCHEMA)
    assert "[`" not in text and "crate::" not in text, "descriptions are plain text"
    assert "oneOf" not in text


@pytest.mark.parametrize("name,text", builtin_texts())
def test_every_builtin_scenario_passes(name, text):
    assert [e.message for e in errors(text)] == [], name


def test_a_misspelt_obstacle_key_is_named():
    path, msg = only_error(BASE + '[[world.obstacles]]\nkind = "circle"\ncenter = [5.0, 0.0]\nraduis = 0.3\n')
    assert "raduis" in msg, msg
    assert path == "world/obstacles/0"


def test_a_misspelt_key_in_an_optional_table_is_named():
    path, msg = only_error(BASE + "[formation]\na_ff = 1.0\n")
    assert "a_ff" in msg and path == "formation", (path, msg)


def test_ranges_and_names_are_those_of_flockform_params():
    path, msg = only_error(BASE + '[[world.obstacles]]\nkind = "circle"\ncenter = [5.0, 0.0]\nradius = -0.4\n')
    assert path == "world/obstacles/0/radius" and "-0.4" in msg, (path, msg)
    path, msg = only_error(BASE + '[[world.obstacles]]\nkind = "wall"\npoints = [[0.0, 0.0], [1.0, 0.0]]\nthickness = 0.0\n')
    assert path == "world/obstacles/0/thickness", (path, msg)
    path, msg = only_error(BASE + '[[world.obstacles]]\nkind = "polygon"\npoints = [[0.0, 0.0], [1.0, 0.0]]\n')
    assert path == "world/obstacles/0/points", (path, msg)
    path, msg = only_error(BASE + '[[world.obstacles]]\nkind = "blob"\n')
    assert path == "world/obstacles/0/kind" and "blob" in msg, (path, msg)
    path, msg = only_error(BASE + '[method]\nname = "mdrrf"\n')
    assert path == "method/name" and "mdrrf" in msg, (path, msg)
    assert SCHEMA["$defs"]["MethodSpec"]["properties"]["name"]["enum"][0] == "mdrrf-ls"
    path, msg = only_error(BASE + '[guidance]\nmode = "routes"\n')
    assert path == "guidance/mode", (path, msg)
