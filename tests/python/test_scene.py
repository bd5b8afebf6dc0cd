"""Tests of libgeom.Scene and libgeom.parse_expression."""

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

import libgeom as lg

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "samples" / "scenes"

BRACKET = {
    "libgeom": 1,
    "units": "mm",
    "objects": [
        {
            "name": "bracket",
            "solid": {"difference": [
                {"box": {"size": [40, 20, 10]}},
                {"translate": [10, 0, 0], "solid": {"cylinder": {"radius": 4, "height": 12}}},
            ]},
            "mesh": {"cell": 0.5},
        }
    ],
}


def test_parse_objects_and_repr():
    s = lg.Scene.parse(json.dumps(BRACKET), source="part.json")
    assert len(s) == 1 and s.names == ["bracket"] and s.units == "mm"
    assert repr(s) == "Scene(units='mm', objects=['bracket'])"
    o = s.object("bracket")
    assert repr(o) == "SceneObject(name='bracket', kind='solid')"
    assert o.kind == "solid" and o.mesh_settings == {"cell": 0.5}
    assert o.location == "part.json:1:43: /objects/0"  # one line from json.dumps
    assert isinstance(o.solid, lg.Solid)
    with pytest.raises(ValueError, match=r'no object named "x" \(objects: bracket\)'):
        s.object("x")


def test_mesh_volume_matches_closed_form_and_trimesh():
    s = lg.Scene.parse(json.dumps(BRACKET))
    m = s.mesh()
    t = trimesh.Trimesh(m.vertices, m.faces, process=False)
    assert t.is_watertight and t.is_winding_consistent
    assert t.volume == pytest.approx(40 * 20 * 10 - np.pi * 16 * 10, rel=3e-3)
    coarse = s.mesh(resolution=20)
    assert len(coarse.faces) < len(m.faces) / 4
    half = s.mesh(bounds=[0, -11, -6, 21, 11, 6], resolution=40)
    th = trimesh.Trimesh(half.vertices, half.faces, process=False)
    assert th.is_watertight
    assert th.volume == pytest.approx(20 * 20 * 10 - np.pi * 16 * 10, rel=1e-2)  # the bore is in the kept half


def test_errors_are_value_and_os_errors_with_locations(tmp_path):
    bad = dict(BRACKET)
    bad["objects"] = [dict(BRACKET["objects"][0])]
    bad["objects"][0]["solid"] = {"sphere": {"radius": -4}}
    with pytest.raises(ValueError, match=r"^s\.json:1:\d+: /objects/0/solid/sphere/radius: expected a positive number, got -4$"):
        lg.Scene.parse(json.dumps(bad), source="s.json")
    with pytest.raises(OSError, match="malformed JSON"):
        lg.Scene.parse("{", source="s.json")
    with pytest.raises(OSError, match="cannot read"):
        lg.Scene.load(str(tmp_path / "missing.json"))
    s = lg.Scene.parse(json.dumps(BRACKET))
    with pytest.raises(ValueError, match=r"bounds: expected 6 numbers .* got \(3,\)"):
        s.mesh(bounds=[0, 0, 0])
    with pytest.raises(ValueError, match="bounds: expected min < max on every axis"):
        s.mesh(bounds=[0, 0, 0, 1, 1, -1])
    multi = lg.Scene.load(str(SCENES / "superellipsoids.json"))
    with pytest.raises(ValueError, match="the scene has 5 objects; name one"):
        multi.mesh()
    assert len(multi.mesh("k2", resolution=16).faces) > 0


def test_save_load_round_trip(tmp_path):
    for path in sorted(SCENES.glob("*.json")):
        s = lg.Scene.load(str(path))
        out = tmp_path / path.name
        s.save(str(out))
        back = lg.Scene.load(str(out))
        assert back.names == s.names
        rng = np.random.default_rng(3)
        for a, b in zip(s.objects, back.objects):
            assert a.kind == b.kind
            if a.kind == "solid":
                p = rng.uniform(-20, 20, size=(200, 3))
                np.testing.assert_array_equal(lg.compile(a.solid).evaluate(p), lg.compile(b.solid).evaluate(p))
            else:
                ma, mb = a.mesh(), b.mesh()
                np.testing.assert_array_equal(ma.vertices, mb.vertices)
    # the cage path is rewritten relative to the new folder
    doc = json.loads((tmp_path / "cage.json").read_text(encoding="utf-8"))
    cage = Path(doc["objects"][0]["subdiv"]["cage"])
    assert not cage.is_absolute()
    assert (tmp_path / cage).resolve() == (ROOT / "samples" / "subdiv" / "torus.obj").resolve()


def test_add_solid_saves_its_dag(tmp_path):
    part = (lg.box([2, 1, 1]) | lg.sphere(0.7, center=[1, 0, 0])) - lg.cylinder(0.3, 3)
    s = lg.Scene().add("part", part, resolution=40)
    assert s.names == ["part"]
    with pytest.raises(ValueError, match='an object named "part" already exists'):
        s.add("part", part)
    s.save(str(tmp_path / "p.json"))
    back = lg.Scene.load(str(tmp_path / "p.json"))
    assert back.object("part").mesh_settings == {"resolution": 40}
    p = np.random.default_rng(1).uniform(-2, 2, size=(500, 3))
    np.testing.assert_array_equal(lg.compile(back.object("part").solid).evaluate(p), lg.compile(part).evaluate(p))
    m1, m2 = s.mesh(), back.mesh()
    np.testing.assert_array_equal(m1.vertices, m2.vertices)


def test_parse_expression_matches_numpy():
    p = np.random.default_rng(2).uniform(-2, 2, size=(300, 3))
    x, y, z = p.T
    cases = {
        "sqrt(x^2 + y^2 + z^2) - 1": np.sqrt(x**2 + y**2 + z**2) - 1,
        "min(x, y, z) + max(x, 2*y)": np.minimum(np.minimum(x, y), z) + np.maximum(x, 2 * y),
        "atan2(y, x) * clamp(z, -1, 1)": np.arctan2(y, x) * np.clip(z, -1, 1),
        "pow(abs(x), 1.5) - square(y) + exp(z) * cos(x) + log(1 + y*y) * sin(z)":
            np.abs(x) ** 1.5 - y**2 + np.exp(z) * np.cos(x) + np.log(1 + y * y) * np.sin(z),
    }
    for text, ref in cases.items():
        got = lg.compile(lg.parse_expression(text)).evaluate(p)
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12, err_msg=text)
    with pytest.raises(ValueError, match=r"expression: column 5: the exponent of '\^' must be a constant"):
        lg.parse_expression("x ^ y")


def test_schema_lists_exactly_the_loader_node_kinds():
    schema = json.loads((ROOT / "docs" / "scene.schema.json").read_text(encoding="utf-8"))
    kinds = {k[len("node_"):] for k in schema["$defs"] if k.startswith("node_")}
    with pytest.raises(ValueError) as e:
        lg.Scene.parse('{"libgeom": 1, "objects": [{"name": "a", "solid": {"nothing": 1}}]}')
    listed = str(e.value).split("expected one of ", 1)[1]
    assert {k.strip() for k in listed.split(",")} == kinds
    assert set(schema["properties"]) == {"libgeom", "units", "description", "definitions", "objects"}
    # every node kind has an example in docs/scene-format.md
    doc = (ROOT / "docs" / "scene-format.md").read_text(encoding="utf-8")
    for k in kinds:
        assert f'{{"{k}":' in doc, k
