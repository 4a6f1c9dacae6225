"""Every value of the TOML data model loads or is a typed error naming the field: the raw
documents Python parses (geodetic scenarios, server requests) go through
skyroute.scenario_doc before the core sees them."""

from __future__ import annotations

import datetime
import json

import pytest

import skyroute
from skyroute.plan import Plan
from skyroute.scenario_doc import FILE_KEYS, MAX_DEPTH, check_document, file_references

GEO_2D = """
[world]
bounds = [[-50, 50], [-50, 50]]
[[world.obstacles]]
kind = "circle"
center_geo = [47.0001, 8.0001]
radius = 3
[mission]
start = [-40, -40]
goal = [40, 40]
[geo]
origin = [47.0, 8.0, 400.0]
"""


@pytest.mark.parametrize(
    "value, kind",
    [
        ("1979-05-27T07:32:00Z", "datetime"),
        ("1979-05-27T07:32:00", "datetime"),
        ("1979-05-27", "date"),
        ("07:32:00", "time"),
    ],
)
def test_a_toml_datetime_is_a_typed_error_naming_the_field(value, kind):
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.loads_scenario(f"name = {value}\n" + GEO_2D)
    assert e.value.field == "name"
    assert f"a TOML {kind}" in str(e.value)
    assert e.value.value is not None and e.value.value[:4] in ("1979", "07:3")


def test_a_datetime_deep_inside_is_named_by_its_path():
    text = GEO_2D.replace("radius = 3", "radius = 1979-05-27")
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.loads_scenario(text)
    assert e.value.field == "world.obstacles[0].radius"


def test_a_datetime_in_a_scenario_without_geo_keys_is_the_core_s_typed_error():
    with pytest.raises(skyroute.ScenarioError):
        skyroute.loads_scenario("name = 1979-05-27\n" + GEO_2D.replace("_geo", ""))


@pytest.mark.parametrize("depth", [MAX_DEPTH + 1, 200])
def test_deeply_nested_arrays_under_a_geo_key_are_a_typed_error(depth):
    nested = "[" * depth + "]" * depth
    text = GEO_2D.replace("center_geo = [47.0001, 8.0001]", "center_geo = " + nested)
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.loads_scenario(text)
    assert (e.value.field or "").startswith("world.obstacles[0].center_geo")


def test_nesting_too_deep_for_python_s_toml_parser_is_the_core_s_syntax_error():
    nested = "[" * 5000 + "]" * 5000
    text = GEO_2D.replace("center_geo = [47.0001, 8.0001]", "center_geo = " + nested)
    with pytest.raises(skyroute.ScenarioSyntaxError) as e:
        skyroute.loads_scenario(text)
    assert e.value.line == 6


def test_deep_json_under_a_geo_key_is_a_typed_error():
    doc = json.dumps({"world": {"bounds": [[0, 1], [0, 1]]}, "x_geo": 1})
    deep = doc.replace('"x_geo": 1', '"x_geo": ' + "[" * 3000 + "]" * 3000)
    with pytest.raises(skyroute.ScenarioError):
        skyroute.loads_scenario(deep, format="json")


@pytest.mark.parametrize(
    "origin, field",
    [
        ("[47.0, 8.0, nan]", "geo.origin[2]"),
        ("[47.0, inf]", "geo.origin[1]"),
        ("[47.0, 8.0, 1e300]", "geo.origin[2]"),
        ("[47.0, 99999999999999999999]", "geo.origin[1]"),
        ('["47", 8.0]', "geo.origin[0]"),
        ("[1979-05-27, 8.0]", "geo.origin[0]"),
        ("[true, 8.0]", "geo.origin[0]"),
        ("{ lat = 47 }", "geo.origin"),
    ],
)
def test_a_bad_geo_origin_names_the_field_and_value(origin, field):
    text = GEO_2D.replace("origin = [47.0, 8.0, 400.0]", f"origin = {origin}")
    with pytest.raises(skyroute.ScenarioError) as e:
        skyroute.loads_scenario(text)
    assert e.value.field is not None and e.value.field.startswith(field.split("[")[0])
    assert e.value.value is not None


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_non_finite_numbers_in_a_geo_scenario_are_named(value):
    text = GEO_2D.replace("radius = 3", f"radius = {value}")
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.loads_scenario(text)
    assert e.value.field == "world.obstacles[0].radius"


def test_an_integer_beyond_64_bits_in_a_geo_scenario_is_named():
    text = GEO_2D.replace("[mission]", "[planner]\nmax_steps = 99999999999999999999\n[mission]")
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.loads_scenario(text)
    assert e.value.field == "planner.max_steps"


def test_unicode_and_huge_values_still_load_or_are_typed():
    scn = skyroute.loads_scenario('name = "🚁 ünïcødé ' + "x" * 500 + '"\n' + GEO_2D)
    assert scn.name.startswith("🚁") and len(scn.obstacles) == 1
    with pytest.raises(skyroute.EndpointError):  # loads, and the start is inside it
        skyroute.loads_scenario(GEO_2D.replace("radius = 3", "radius = 1e308"))


def test_a_geo_scenario_still_loads():
    scn = skyroute.loads_scenario(GEO_2D)
    [ob] = scn.obstacles
    assert ob["center"][0] == pytest.approx(7.6, abs=0.1)


def test_check_document_accepts_every_shipped_scenario(scenarios_dir):
    from skyroute._compat import tomllib

    for p in sorted(scenarios_dir.rglob("*.toml")):
        check_document(tomllib.loads(p.read_text(encoding="utf-8")))  # raises on a problem
        refs = file_references(tomllib.loads(p.read_text(encoding="utf-8")))
        # Only the scenarios over real places name files, and only their shipped data.
        assert all(v.startswith("data/") and (p.parent / v).is_file() for _, v in refs), p
        if p.stem not in ("west-oakland", "sf-terrain", "sf-combined"):
            assert refs == []


def test_check_document_names_a_non_string_key():
    with pytest.raises(skyroute.InvalidValueError) as e:
        check_document({"world": {1: "x"}})
    assert e.value.field == "world"


def test_file_references_finds_every_listed_key_and_file_named_keys():
    doc = {
        "world": {
            "map": {"movingai": "a.map"},
            "terrain": {"resolution": 1.0, "file": "/dev/zero"},
            "import": [{"file": "roads.geojson"}, {"kind": "x"}],
            "future": {"layer": {"file": "x"}},
        },
        "name": "file",  # a value, not a key: no file
    }
    found = dict(file_references(doc))
    assert found == {
        "world.map.movingai": "a.map",
        "world.terrain.file": "/dev/zero",
        "world.import[0].file": "roads.geojson",
        "world.future.layer.file": "x",
    }
    assert set(FILE_KEYS) == {
        "world.map.movingai",
        "world.terrain.file",
        "world.terrain.files",
        "world.import[].file",
    }
    tiles = {"world": {"terrain": {"files": ["a.tif", "b.tif"]}}}
    assert file_references(tiles) == [("world.terrain.files", ["a.tif", "b.tif"])]


def test_a_plan_with_null_numbers_reads_as_nan():
    plan = Plan(
        {
            "status": "exact",
            "path": [[0, 0], [1, 1]],
            "length": None,
            "cost": {"threat": None, "fuel": 1.0, "total": None},
        }
    )
    assert plan.length != plan.length and plan.cost["fuel"] == 1.0
    assert plan.cost["total"] != plan.cost["total"]


def test_datetime_values_are_shown_as_toml_writes_them():
    with pytest.raises(skyroute.InvalidValueError) as e:
        check_document({"a": [datetime.time(7, 32)]})
    assert e.value.field == "a[0]" and e.value.value == "07:32:00"


@pytest.mark.parametrize("fmt", ["toml", "json"])
def test_a_lone_surrogate_is_a_syntax_error_at_its_line(fmt):
    text = 'name = "x"\nz = "\ud800"\n' if fmt == "toml" else '{\n"name": "\ud800"}'
    with pytest.raises(skyroute.ScenarioSyntaxError) as e:
        skyroute.loads_scenario(text, format=fmt)
    assert e.value.line == 2


def test_text_that_is_not_a_str_is_a_type_error():
    with pytest.raises(TypeError, match="text"):
        skyroute.loads_scenario(b"[world]")  # type: ignore[arg-type]
