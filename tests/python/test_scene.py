"""Tests of libgeom.Scene and libgeom.parse_expression."""

import json
import re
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


def test_add_refuses_what_a_scene_file_cannot_hold(tmp_path):
    def chain(n):
        e = lg.x
        for _ in range(n):
            e = lg.sin(e)
        return lg.solid(e - 0.5) & lg.box(1)

    # 3000 levels: saved and loaded again.
    lg.Scene().add("a", chain(3000), resolution=8).save(str(tmp_path / "ok.json"))
    assert lg.Scene.load(str(tmp_path / "ok.json")).names == ["a"]
    # 4100 levels: the loader's limit is 4000, so add refuses (before, the file saved and failed to load).
    with pytest.raises(ValueError, match=r'Scene::add: the solid of "a" has \d+ distinct nodes, 41\d\d deep; a scene file '
                       r"holds at most 500000 nodes, 4000 deep"):
        lg.Scene().add("a", chain(4100), resolution=8)


def test_save_writes_like_the_mesh_writers(tmp_path):
    import os
    import stat

    s = lg.Scene().add("ball", lg.sphere(1), resolution=8)
    # Through a link: the file it names is replaced, the link stays; a private file stays private.
    real = tmp_path / "real.json"
    real.write_text("old")
    real.chmod(0o600)
    (tmp_path / "link.json").symlink_to(real)
    s.save(str(tmp_path / "link.json"))
    assert (tmp_path / "link.json").is_symlink() and lg.Scene.load(str(real)).names == ["ball"]
    assert stat.S_IMODE(os.stat(real).st_mode) == 0o600
    # A device is written into, not replaced.
    s.save("/dev/null")
    assert os.path.exists("/dev/null") and stat.S_ISCHR(os.stat("/dev/null").st_mode)
    with pytest.raises(OSError, match="Scene::save: cannot write"):
        s.save(str(tmp_path / "no" / "such" / "s.json"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]  # no temporary left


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


def _one(solid, mesh=None):
    obj = {"name": "a", "solid": solid}
    if mesh:
        obj["mesh"] = mesh
    return json.dumps({"libgeom": 1, "objects": [obj]})


def test_noise_in_expressions_and_displace_nodes():
    p = np.random.default_rng(4).uniform(-2, 2, size=(400, 3))
    cases = {
        "noise(2*x, y, z)": lg.noise(2 * p[:, 0], p[:, 1], p[:, 2]),
        "value_noise(x, y, z, 7)": lg.noise(p, kind="value", seed=7),
        "turbulence(x, y, z, 3)": lg.turbulence(p, octaves=3),
        "turbulence(x, y, z, 3, 5)": lg.turbulence(p, octaves=3, seed=5),
        "fbm(x, y, z, 4, 2.5, 0.4, 2)": lg.fbm(p, octaves=4, lacunarity=2.5, gain=0.4, seed=2),
    }
    for text, ref in cases.items():
        np.testing.assert_allclose(lg.compile(lg.parse_expression(text)).evaluate(p), ref, atol=1e-13, err_msg=text)
    # str() of a noise Expr parses back to the same field.
    e = lg.turbulence(lg.x * 3, lg.y, lg.z, octaves=2, kind="value", seed=4)
    np.testing.assert_allclose(lg.parse_expression(str(e)).evaluate(p), e.evaluate(p), atol=1e-13)
    for text, msg in [("noise(x, y)", "function 'noise' takes 3 to 4 arguments, got 2"),
                      ("turbulence(x, y, z, 0)", "the number of octaves of 'turbulence' must be an integer in"),
                      ("turbulence(x, y, z, x)", "argument 4 of 'turbulence' must be a constant"),
                      ("noise(x, y, z, -1)", "the seed of 'noise' must be an integer"),
                      ("fbm(x, y, z, 3, 2)", "fbm takes both lacunarity and gain, or neither"),
                      ("fbm(x, y, z, 3, 2, 1.5)", "the gain of 'fbm' must be in (0, 1)")]:
        with pytest.raises(ValueError, match=re.escape(msg)):
            lg.parse_expression(text)

    rock = {"displace": {"amplitude": 0.2, "frequency": 2, "octaves": 3, "seed": 1}, "solid": {"sphere": {"radius": 1}}}
    s = lg.Scene.parse(_one(rock, {"cell": 0.05}))
    field = lg.compile(s.object("a").solid)
    ref = np.linalg.norm(p, axis=1) - 1 + 0.2 * lg.turbulence(2 * p, octaves=3, seed=1)
    np.testing.assert_allclose(field.evaluate(p), ref, atol=1e-13)
    m = s.mesh()
    assert m.check().is_valid_solid
    grown = {"displace": {"amplitude": -0.3, "noise": "fbm", "octaves": 2, "gain": 0.6}, "solid": {"sphere": {"radius": 1}}}
    lo, hi, bounded = lg.Scene.parse(_one(grown)).object("a").solid.bounds()
    assert bounded and hi[0] > 1.0
    by_text = {"displace": "0.1*sin(8*x)", "solid": {"box": {"size": [1, 1, 1]}}}
    f = lg.compile(lg.Scene.parse(_one(by_text)).object("a").solid)
    np.testing.assert_allclose(f.evaluate(np.array([[2.0, 0, 0]])), [1.5 + 0.1 * np.sin(16)], atol=1e-13)
    soft = {"soft_sphere": {"center": [1, 0, 0], "inner": 0.5, "outer": 1.5, "level": 0.5}}
    ms = lg.Scene.parse(_one(soft, {"cell": 0.04})).mesh()
    assert ms.check().volume == pytest.approx(4 / 3 * np.pi, rel=0.01)
    bad = [({"displace": {"amplitude": 0.1, "octaves": 40}, "solid": {"sphere": {"radius": 1}}},
            "/objects/0/solid/displace/octaves: expected an integer in [1, 30], got 40"),
           ({"displace": {"amplitude": 0.1, "gain": 0.5}, "solid": {"sphere": {"radius": 1}}},
            "lacunarity and gain apply to \"noise\": \"fbm\" only"),
           ({"displace": {"amplitude": 0.1, "noise": "perlin"}, "solid": {"sphere": {"radius": 1}}},
            "/objects/0/solid/displace/noise"),
           ({"soft_sphere": {"inner": 2, "outer": 1}}, "expected an outer radius larger than inner (2), got 1"),
           ({"soft_sphere": {"outer": 1, "level": 1}}, "expected a level in (0, 1), got 1")]
    for node, msg in bad:
        with pytest.raises(ValueError, match=re.escape(msg)):
            lg.Scene.parse(_one(node))


def test_noise_solids_save_as_dags_and_load_back(tmp_path):
    rock = lg.displace(lg.sphere(1), 0.15 * lg.turbulence(lg.x * 2, lg.y * 2, lg.z * 2, octaves=3, seed=9))
    s = lg.Scene().add("rock", rock, cell=0.05)
    s.save(str(tmp_path / "rock.json"))
    back = lg.Scene.load(str(tmp_path / "rock.json"))
    p = np.random.default_rng(5).uniform(-1.5, 1.5, size=(500, 3))
    np.testing.assert_array_equal(lg.compile(back.object("rock").solid).evaluate(p), lg.compile(rock).evaluate(p))
    text = (tmp_path / "rock.json").read_text()
    assert '"noise"' in text
    bad = json.loads(text)
    nodes = bad["objects"][0]["solid"]["dag"]["nodes"]
    k = next(i for i, n in enumerate(nodes) if n[0] == "noise")
    nodes[k][-1] = 0.5
    with pytest.raises(ValueError, match=re.escape(f"/nodes/{k}/4: expected a noise parameter kind * 2^32 + seed")):
        lg.Scene.parse(json.dumps(bad))


def test_every_sample_scene_validates_against_the_schema():
    import jsonschema  # installed by scripts/setup.sh
    schema = json.loads((ROOT / "docs" / "scene.schema.json").read_text(encoding="utf-8"))
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    for path in sorted(SCENES.glob("*.json")):
        errors = [e.message for e in validator.iter_errors(json.loads(path.read_text(encoding="utf-8")))]
        assert not errors, (path.name, errors[:3])
    bad = json.loads((SCENES / "procedural.json").read_text(encoding="utf-8"))
    bad["objects"][2]["terrain"]["levels"] = 40
    assert not validator.is_valid(bad)


def test_procedural_nodes_lsystem_particles_terrain():
    scene = lg.Scene.load(str(SCENES / "procedural.json"))
    assert [o.kind for o in scene.objects] == ["solid", "solid", "terrain"]
    # The lsystem node is the Python LSystem's solid.
    bush = lg.LSystem("FA", ["A -> [&F!A]/////[&F!A]///////[&F!A]", "F -> S/////F", "S -> F"]).derive(4)
    ref = bush.segments(angle=22.5, step=0.12, width=0.06, width_factor=0.72).solid(min_radius=0.012)
    p = np.random.default_rng(8).uniform(-0.6, 0.6, size=(300, 3)) + [0, 0, 0.6]
    np.testing.assert_allclose(lg.compile(scene.object("bush").solid).evaluate(p), lg.compile(ref).evaluate(p), atol=1e-12)
    # The terrain slab is closed with the volume of its height field above the base.
    valley = scene.mesh("valley")
    rep = valley.check()
    assert rep.is_valid_solid
    top = lg.terrain(kind="midpoint", size=2, levels=7, roughness=0.55, amplitude=0.12, seed=4)
    assert valley.vertices[:, 2].min() == pytest.approx(top.vertices[:, 2].min() - 0.1)
    steam = scene.mesh("steam", cell=0.01)
    assert steam.check().closed
    bad = [({"lsystem": {"axiom": "A", "rules": ["A -> "], "steps": 100}},
            "/objects/0/solid/lsystem/steps: expected an integer in [0, 64], got 100"),
           ({"lsystem": {"axiom": "A", "rules": ["A -> B", {"rule": "A -> C", "probability": 0.2}], "steps": 2}},
            "/objects/0/solid/lsystem: LSystem: the probabilities of the productions for 'A' must sum to 1, got 1.2"),
           ({"lsystem": {"axiom": "A", "rules": ["A => B"], "steps": 2}},
            "/objects/0/solid/lsystem: LSystem: rule 1 \"A => B\""),
           ({"particles": {"steps": 3}}, "/objects/0/solid/particles: missing key \"dt\""),
           ({"particles": {"steps": 3, "dt": 0.1, "emitter": {"shape": "cone"}}},
            "/objects/0/solid/particles/emitter/shape: expected one of point, sphere, box, disc"),
           ({"particles": {"steps": 3, "dt": 0.1, "births": 0}}, "no particle is alive after 3 steps"),
           ({"particles": {"steps": 100000, "dt": 0.1, "births": 1000}},
            "/objects/0/solid/particles/births: at most 10000000 births over the whole simulation"),
           ({"lsystem": {"axiom": "F", "rules": ["F -> FFFFFFFFFF"], "steps": 7}},
            "longer than max_length 2000000 modules")]
    for node, msg in bad:
        with pytest.raises(ValueError, match=re.escape(msg)):
            lg.Scene.parse(_one(node))
    terr = lambda t: json.dumps({"libgeom": 1, "objects": [{"name": "t", "terrain": t}]})
    for t, msg in [({"method": "midpoint", "levels": 12}, "/objects/0/terrain/levels: expected an integer in [0, 11], got 12"),
                   ({"method": "fbm", "levels": 3}, "/objects/0/terrain"),
                   ({"slab": {"base": 0, "thickness": 1}}, "/objects/0/terrain/slab: give either base or thickness"),
                   ({"method": "fbm", "gain": 2}, "/objects/0/terrain/gain: expected a number in (0, 1), got 2")]:
        with pytest.raises(ValueError, match=re.escape(msg)):
            lg.Scene.parse(terr(t))
    high_base = lg.Scene.parse(terr({"amplitude": 0.5, "levels": 3, "slab": {"base": 5}}))
    with pytest.raises(ValueError, match=r"/objects/0/terrain: .*base"):
        high_base.mesh()


def test_scene_mesh_features_and_adaptive_options():
    s = lg.Scene.parse(json.dumps(BRACKET))
    plain = s.mesh(cell=0.5)
    adaptive = s.mesh(cell=0.5, features=True, max_error=0.05)
    rep = adaptive.check()
    assert rep.is_valid_solid
    assert adaptive.num_faces * 3 <= plain.num_faces
    assert rep.volume == pytest.approx(plain.check().volume, rel=0.01)
    # The box's corners are exact with features (40 x 20 x 10 box, bracket).
    assert np.isclose(adaptive.vertices[:, 0].max(), 20.0, atol=1e-9)
    obj = s.object("bracket")
    assert obj.mesh(cell=0.5, features=True).num_faces > adaptive.num_faces
