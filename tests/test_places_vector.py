"""Buildings and no-fly zones from vector files (issue #10, section 2): the vendored
West Oakland OSM extract (XML and PBF), and GeoJSON / GeoPackage / Shapefile layers
written here, in geographic and projected CRSs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import skyroute

shapely = pytest.importorskip("shapely")
pytest.importorskip("osmium")
pyogrio = pytest.importorskip("pyogrio")

OAKLAND = (37.807645, -122.300415, 0.0)
ORIGIN = (47.0, 8.0, 400.0)


def oakland(data: str, extra: str = "", bounds: str = "[[-250, 250], [-250, 250], [0, 80]]") -> str:
    return f"""
name = "oakland"
[geo]
origin = [{OAKLAND[0]}, {OAKLAND[1]}, {OAKLAND[2]}]
[world]
bounds = {bounds}
resolution = 4.0
[[world.import]]
file = "{data}"
kind = "buildings"
{extra}
[mission]
start = [-240, -240, 5]
goal = [240, 240, 5]
"""


def test_osm_xml_and_pbf_give_the_same_buildings(geo_data_dir: Path) -> None:
    xml = skyroute.loads_scenario(oakland("West-Oakland.osm.bz2"), base_dir=geo_data_dir)
    pbf = skyroute.loads_scenario(oakland("West-Oakland.osm.pbf"), base_dir=geo_data_dir)
    [rep] = xml.places.imports
    assert rep.features == 23 and rep.polygons == len(xml.obstacles) >= 23
    assert sum(rep.heights.values()) == 23 and rep.heights["levels"] >= 1
    assert xml.obstacles == pbf.obstacles
    # Extruded polygons: heights from the levels tag (x 3 m) or the 10 m default.
    hs = {o["height"] for o in xml.obstacles}
    assert 10.0 in hs and 15.0 in hs  # the post office: building:levels = 5


def test_a_plan_flies_below_the_building_tops_between_them(geo_data_dir: Path) -> None:
    scn = skyroute.loads_scenario(
        oakland(
            "West-Oakland.osm.bz2",
            extra='[constraints]\nh_max = 8.0\n[planner]\nname = "theta_star"',
        ),
        base_dir=geo_data_dir,
    )
    plan = skyroute.plan(scn)
    assert plan.status == "exact"
    assert plan.path[:, 2].max() <= 8.0 + 1e-9  # under every roof (10 m and up)
    assert min(o["height"] for o in scn.obstacles) >= 10.0
    assert "import West-Oakland.osm.bz2 (buildings): 23 features" in plan.report()


def _geojson(path: Path, features: list[dict], crs: str | None = None) -> Path:
    doc: dict = {"type": "FeatureCollection", "features": features}
    if crs:
        doc["crs"] = {"type": "name", "properties": {"name": crs}}
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path


def _square(lon: float, lat: float, d: float = 1e-4) -> list[list[float]]:
    return [
        [lon - d, lat - d],
        [lon + d, lat - d],
        [lon + d, lat + d],
        [lon - d, lat + d],
        [lon - d, lat - d],
    ]


def _feature(ring: list[list[float]], holes: list | None = None, **props: object) -> dict:
    return {
        "type": "Feature",
        "properties": props,
        "geometry": {"type": "Polygon", "coordinates": [ring, *(holes or [])]},
    }


def local(text_extra: str, tmp_path: Path, name: str, kind: str = "buildings") -> str:
    return f"""
[geo]
origin = [{ORIGIN[0]}, {ORIGIN[1]}, {ORIGIN[2]}]
[world]
bounds = [[-100, 100], [-100, 100], [0, 60]]
resolution = 2.0
[[world.import]]
file = "{name}"
kind = "{kind}"
{text_extra}
[mission]
start = [-90, -90, 5]
goal = [90, 90, 5]
"""


def test_heights_by_rule_bad_tags_and_strict(tmp_path: Path) -> None:
    feats = [
        _feature(_square(8.0, 47.0), height="21.5"),
        _feature(_square(8.0005, 47.0), **{"building:levels": 4}),
        _feature(_square(7.9995, 47.0)),
        _feature(_square(8.0, 47.0005), height="-3"),
        _feature(_square(8.0, 46.9995), height="tall", **{"building:levels": 2}),
    ]
    _geojson(tmp_path / "b.geojson", feats)
    scn = skyroute.loads_scenario(local("", tmp_path, "b.geojson"), base_dir=tmp_path)
    [rep] = scn.places.imports
    assert rep.heights == {"height": 1, "levels": 2, "default": 2} and rep.bad_heights == 2
    assert [o["height"] for o in scn.obstacles] == [21.5, 12.0, 10.0, 10.0, 6.0]
    with pytest.raises(skyroute.GeoDataError, match="'-3' is not a height") as e:
        skyroute.loads_scenario(local("strict = true", tmp_path, "b.geojson"), base_dir=tmp_path)
    assert e.value.field == "world.import[0].file" and e.value.filename == "b.geojson"
    custom = 'height_key = "h"\ndefault_height = 7.0\nm_per_level = 4.0'
    scn = skyroute.loads_scenario(local(custom, tmp_path, "b.geojson"), base_dir=tmp_path)
    assert [o["height"] for o in scn.obstacles] == [7.0, 16.0, 7.0, 7.0, 8.0]


def test_holes_are_split_into_hole_free_pieces(tmp_path: Path) -> None:
    outer = _square(8.0, 47.0, 4e-4)
    hole = list(reversed(_square(8.0, 47.0, 1e-4)))
    _geojson(tmp_path / "court.geojson", [_feature(outer, [hole], height=20)])
    scn = skyroute.loads_scenario(local("", tmp_path, "court.geojson"), base_dir=tmp_path)
    [rep] = scn.places.imports
    assert rep.holes_split == 1 and rep.polygons == len(scn.obstacles) == 2
    # The courtyard is free (down to the ground), the wings are not.
    assert scn.clearance_at(0.0, 0.0, 5.0) > 1.0
    assert scn.clearance_at(10.0, 20.0, 5.0) < 0.0 and scn.clearance_at(-10.0, -20.0, 5.0) < 0.0
    # On the cut (x = 0) the two pieces touch: clearance 0, so the UAV cannot pass there.
    assert scn.clearance_at(0.0, 20.0, 5.0) == 0.0
    pieces = [shapely.Polygon(o["vertices"]) for o in scn.obstacles]
    assert not any(p.interiors for p in pieces)
    assert sum(p.area for p in pieces) == pytest.approx(shapely.union_all(pieces).area)
    # 60 m x 89 m (4e-4 deg each way) less the 15 m x 22 m courtyard: 4 x 4 - 1 = 15 parts in 16.
    assert sum(p.area for p in pieces) == pytest.approx(
        15 / 16 * shapely.box(*shapely.total_bounds(pieces)).area, rel=0.01
    )


def test_projected_crs_gpkg_and_shapefile(tmp_path: Path) -> None:
    pyproj = pytest.importorskip("pyproj")
    to_utm = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32632", always_xy=True)
    e, n = to_utm.transform(8.0, 47.0)
    g = shapely.box(e - 10, n - 10, e + 10, n + 10)
    for name, driver in (("b.gpkg", "GPKG"), ("b.shp", "ESRI Shapefile")):
        pyogrio.write_dataframe  # noqa: B018 - needs geopandas; use the raw writer
        pyogrio.raw.write(
            tmp_path / name,
            geometry=np.array([shapely.to_wkb(g)], dtype=object),
            field_data=[np.array([33.0])],
            fields=["height"],
            geometry_type="Polygon",
            crs="EPSG:32632",
            driver=driver,
        )
        scn = skyroute.loads_scenario(local("", tmp_path, name), base_dir=tmp_path)
        [ob] = scn.obstacles
        v = np.array(ob["vertices"])
        assert ob["height"] == 33.0
        # A 20 m UTM square round the origin (turned by the grid convergence, ~0.7 deg).
        assert shapely.Polygon(v).area == pytest.approx(400.0, rel=0.002)
        assert np.abs(v.mean(axis=0)).max() < 0.05
    (tmp_path / "b.prj").unlink()
    with pytest.raises(skyroute.GeoDataError, match="no CRS") as err:
        skyroute.loads_scenario(local("", tmp_path, "b.shp"), base_dir=tmp_path)
    assert err.value.filename == "b.shp"
    scn = skyroute.loads_scenario(local('crs = "EPSG:32632"', tmp_path, "b.shp"), base_dir=tmp_path)
    assert len(scn.obstacles) == 1


def test_no_fly_is_full_height(tmp_path: Path) -> None:
    _geojson(tmp_path / "z.geojson", [_feature(_square(8.0, 47.0, 2e-4))])
    scn = skyroute.loads_scenario(
        local("", tmp_path, "z.geojson", kind="no_fly"), base_dir=tmp_path
    )
    [ob] = scn.obstacles
    assert "height" not in ob and scn.clearance_at(0.0, 0.0, 59.0) < 0


def test_invalid_polygons_are_named_or_repaired(tmp_path: Path) -> None:
    bow = [
        [7.9998, 46.9998],
        [8.0002, 47.0002],
        [8.0002, 46.9998],
        [7.9998, 47.0002],
        [7.9998, 46.9998],
    ]
    _geojson(tmp_path / "bow.geojson", [_feature(bow, height=12)])
    with pytest.raises(
        skyroute.GeoDataError, match="feature 0: invalid polygon .*Self-intersection"
    ):
        skyroute.loads_scenario(local("", tmp_path, "bow.geojson"), base_dir=tmp_path)
    scn = skyroute.loads_scenario(
        local("make_valid = true", tmp_path, "bow.geojson"), base_dir=tmp_path
    )
    [rep] = scn.places.imports
    assert rep.repaired == 1 and len(scn.obstacles) == 2  # the bow tie's two triangles


def test_bad_input_is_typed_and_named(tmp_path: Path) -> None:
    with pytest.raises(skyroute.FileError) as e:
        skyroute.loads_scenario(local("", tmp_path, "absent.geojson"), base_dir=tmp_path)
    assert e.value.field == "world.import[0].file"
    _geojson(tmp_path / "far.geojson", [_feature(_square(9.0, 47.0))])
    with pytest.raises(skyroute.GeoDataError, match="no feature lies inside the world bounds"):
        skyroute.loads_scenario(local("", tmp_path, "far.geojson"), base_dir=tmp_path)
    _geojson(tmp_path / "odd.geojson", [_feature(_square(8.0, 47.0))])
    with pytest.raises(skyroute.GeoDataError, match="unknown CRS"):
        skyroute.loads_scenario(
            local('crs = "EPSG:999999"', tmp_path, "odd.geojson"), base_dir=tmp_path
        )
    with pytest.raises(skyroute.InvalidValueError, match="kind"):
        skyroute.loads_scenario(
            local("", tmp_path, "odd.geojson", kind="heliport"), base_dir=tmp_path
        )
    with pytest.raises(skyroute.UnknownKeyError, match="heigth_key"):
        skyroute.loads_scenario(
            local('heigth_key = "h"', tmp_path, "odd.geojson"), base_dir=tmp_path
        )
    with pytest.raises(skyroute.InvalidValueError, match=r"needs \[geo\] origin") as g:
        skyroute.loads_scenario(
            local("", tmp_path, "odd.geojson").replace("[geo]\norigin", "[x]\no"), base_dir=tmp_path
        )
    assert g.value.field == "geo.origin"


def test_buildings_stand_on_the_terrain(tmp_path: Path) -> None:
    rasterio = pytest.importorskip("rasterio")
    from rasterio.transform import from_origin

    step = 1e-4
    data = np.full((200, 200), 450.0, np.float32)  # 50 m above the origin's 400 m
    with rasterio.open(
        tmp_path / "flat.tif",
        "w",
        driver="GTiff",
        height=200,
        width=200,
        count=1,
        dtype="float32",
        crs="EPSG:4326",
        transform=from_origin(7.99, 47.01, step, step),
    ) as ds:
        ds.write(data, 1)
    _geojson(tmp_path / "b.geojson", [_feature(_square(8.0, 47.0), height=12)])
    text = (
        local("", tmp_path, "b.geojson")
        .replace("[[world.import]]", '[world.terrain]\nfile = "flat.tif"\n[[world.import]]')
        .replace("[0, 60]", "[0, 120]")
        .replace(", 5]", ", 55]")
    )
    scn = skyroute.loads_scenario(text, base_dir=tmp_path)
    [ob] = scn.obstacles
    assert ob["height"] == pytest.approx(62.0, abs=0.05)  # ground 50 m + 12 m


def test_server_still_refuses_import_files() -> None:
    from skyroute.viewer.server import PlanRequestError, refuse_files

    for raw in (
        {"world": {"import": [{"file": "a.osm", "kind": "buildings"}]}},
        {"world": {"terrain": {"files": ["a.tif", "b.tif"]}}},
    ):
        with pytest.raises(PlanRequestError, match="does not read files"):
            refuse_files(raw)


def test_a_polygon_the_core_rejects_is_named_by_its_file_and_feature() -> None:
    from skyroute.places.report import PlacesReport
    from skyroute.scenario import _parse_resolved

    doc = {
        "world": {
            "bounds": [[0, 10], [0, 10]],
            "obstacles": [
                {"kind": "circle", "center": [2, 2], "radius": 1},
                {"kind": "polygon", "vertices": [[5, 5], [6, 5], [5, 5], [5, 6]]},
            ],
        },
        "mission": {"start": [0.5, 9.5], "goal": [9.5, 9.5]},
    }
    rep = PlacesReport(first_imported=1, sources=["b.geojson: feature 7"])
    with pytest.raises(skyroute.GeoDataError, match="b.geojson: feature 7: .*fold back") as e:
        _parse_resolved(json.dumps(doc), rep, None)
    assert e.value.filename == "b.geojson" and e.value.field == "world.obstacles[1].vertices"
