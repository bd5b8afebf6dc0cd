"""End-to-end tests of the geom tool (subprocess): every subcommand, every
exit status, the JSON reports, progress only on terminals, the bad inputs of
the issue with their messages, and no lost data on failure or Ctrl-C.

The harness puts the built `geom` on PATH (scripts/test.sh)."""

import json
import os
import pty
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh

import libgeom as lg

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "samples" / "scenes"
GEOM = shutil.which("geom")
pytestmark = pytest.mark.skipif(GEOM is None, reason="the geom tool is not on PATH")

BRACKET = """{
  "libgeom": 1,
  "units": "mm",
  "objects": [
    {"name": "bracket",
     "solid": {"difference": [
        {"box": {"size": [40, 20, 10]}},
        {"translate": [10, 0, 0], "solid": {"cylinder": {"radius": 4, "height": 12}}}]},
     "mesh": {"cell": 0.5}}
  ]
}
"""
BRACKET_VOLUME = 40 * 20 * 10 - np.pi * 16 * 10


def geom(*args, timeout=120, **kw):
    return subprocess.run([GEOM, *map(str, args)], capture_output=True, text=True, timeout=timeout, **kw)


def write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


def scene_with(tmp_path, solid, name="a", extra_object="", extra=""):
    text = (
        '{"libgeom": 1, ' + extra + '"objects": [{"name": "' + name + '", "solid": ' + solid + "}"
        + extra_object + "]}"
    )
    return write(tmp_path / "scene.json", text)


# ---------------------------------------------------------------- mesh --


def test_mesh_writes_the_part_and_reports(tmp_path):
    scene = write(tmp_path / "part.json", BRACKET)
    out = tmp_path / "part.stl"
    r = geom("mesh", scene, "-o", out)
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""  # not a terminal: no progress bar
    line = r.stdout.strip()
    assert line.startswith(f"wrote {out}: ") and "closed, manifold" in line
    assert len(r.stdout.splitlines()) == 1  # the one-line summary
    m = trimesh.load(out)
    assert m.is_watertight and m.is_winding_consistent
    assert m.volume == pytest.approx(BRACKET_VOLUME, rel=3e-3)


def test_mesh_json_report(tmp_path):
    scene = write(tmp_path / "part.json", BRACKET)
    out = tmp_path / "part.ply"
    r = geom("mesh", scene, "-o", out, "--json", "--resolution", 60)
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    (obj,) = report["objects"]
    assert obj["name"] == "bracket" and obj["output"] == str(out) and obj["kind"] == "solid"
    assert obj["closed"] and obj["manifold"] and obj["oriented"] and obj["genus"] == 1
    assert obj["cell"] == pytest.approx(40 / 60)
    assert obj["volume"] == pytest.approx(BRACKET_VOLUME, rel=1e-2)
    m = trimesh.load(out)
    assert len(m.faces) == obj["triangles"]
    assert m.volume == pytest.approx(obj["volume"], rel=1e-6)
    # the global form of the flag works too
    r2 = geom("--json", "mesh", scene, "-o", out, "--resolution", 60)
    assert json.loads(r2.stdout)["objects"][0]["triangles"] == obj["triangles"]


def test_mesh_quiet_prints_nothing(tmp_path):
    scene = write(tmp_path / "part.json", BRACKET)
    r = geom("mesh", scene, "-o", tmp_path / "p.stl", "-q", "--resolution", 30)
    assert r.returncode == 0 and r.stdout == "" and r.stderr == ""


def test_mesh_progress_on_a_terminal_only(tmp_path):
    scene = write(tmp_path / "part.json", BRACKET)
    master, slave = pty.openpty()
    try:
        p = subprocess.run([GEOM, "mesh", str(scene), "-o", str(tmp_path / "p.stl"), "--cell", "0.1"],
                           stdout=subprocess.PIPE, stderr=slave, timeout=120)
        os.close(slave)
        chunks = []
        while True:
            try:
                data = os.read(master, 65536)
            except OSError:
                break
            if not data:
                break
            chunks.append(data)
    finally:
        os.close(master)
    err = b"".join(chunks).decode(errors="replace")
    assert p.returncode == 0
    assert "%" in err and "[" in err and " s" in err  # bar, percentage, elapsed time
    assert "octree" in err or "marching" in err or "check" in err  # named phases
    assert b"wrote" in p.stdout


def test_mesh_several_objects_go_to_several_files(tmp_path):
    out = tmp_path / "family.stl"
    r = geom("mesh", SCENES / "superellipsoids.json", "-o", out, "--resolution", 24, "--json")
    assert r.returncode == 0, r.stderr
    names = [o["name"] for o in json.loads(r.stdout)["objects"]]
    assert names == ["k1_5", "k2", "k4", "k8", "superquadric"]
    for n in names:
        assert (tmp_path / f"family-{n}.stl").is_file()
    assert not out.exists()
    r = geom("mesh", SCENES / "superellipsoids.json", "-o", tmp_path / "k4.obj", "--object", "k4", "--resolution", 24)
    assert r.returncode == 0 and (tmp_path / "k4.obj").is_file()
    r = geom("mesh", SCENES / "superellipsoids.json", "-o", tmp_path / "x.obj", "--object", "k5")
    assert r.returncode == 1
    assert 'no object named "k5" (objects: k1_5, k2, k4, k8, superquadric)' in r.stderr
    j = json.loads(geom("info", SCENES / "superellipsoids.json", "--object", "k2", "--resolution", 24, "--json").stdout)
    assert [o["name"] for o in j["objects"]] == ["k2"]


def test_mesh_several_objects_into_one_multi_part_file(tmp_path):
    names = ["k1_5", "k2", "k4", "k8", "superquadric"]
    singles = {}
    for n in names:
        r = geom("mesh", SCENES / "superellipsoids.json", "-o", tmp_path / f"{n}.ply", "--object", n,
                 "--resolution", 24, "--json")
        singles[n] = json.loads(r.stdout)["objects"][0]
    for ext in ("3mf", "glb", "gltf", "obj"):
        out = tmp_path / f"family.{ext}"
        r = geom("mesh", SCENES / "superellipsoids.json", "-o", out, "--resolution", 24, "--json")
        assert r.returncode == 0, r.stderr
        objs = json.loads(r.stdout)["objects"]
        assert [o["name"] for o in objs] == names and all(o["output"] == str(out) for o in objs)
        assert not any(tmp_path.glob(f"family-*.{ext}"))
        info = json.loads(geom("info", out, "--json").stdout)["objects"][0]
        assert info["triangles"] == sum(singles[n]["triangles"] for n in names)
        assert info["components"] == 5
        assert info["volume"] == pytest.approx(sum(singles[n]["volume"] for n in names), rel=1e-4)
    text = (tmp_path / "family.obj").read_text()
    assert [line[2:] for line in text.splitlines() if line.startswith("o ")] == names
    r = geom("mesh", SCENES / "superellipsoids.json", "-o", tmp_path / "split.3mf", "--resolution", 24, "--split")
    assert r.returncode == 0 and sorted(p.name for p in tmp_path.glob("split-*.3mf")) == sorted(
        f"split-{n}.3mf" for n in names)
    r = geom("mesh", SCENES / "superellipsoids.json", "-o", tmp_path / "one.3mf", "--resolution", 24)
    assert "(part k2)" in r.stdout


def test_mesh_adaptive_max_error(tmp_path):
    plain = json.loads(geom("mesh", SCENES / "csg_part.json", "-o", tmp_path / "p.stl", "--cell", "0.05",
                            "--json").stdout)["objects"][0]
    r = geom("mesh", SCENES / "csg_part.json", "-o", tmp_path / "a.stl", "--cell", "0.05", "--features",
             "--max-error", "0.02", "--max-cell", "1.0", "--check", "--json")
    assert r.returncode == 0, r.stderr
    adaptive = json.loads(r.stdout)["objects"][0]
    assert adaptive["closed"] and adaptive["manifold"] and adaptive["oriented"]
    assert adaptive["triangles"] * 3 <= plain["triangles"]
    assert adaptive["volume"] == pytest.approx(plain["volume"], rel=0.01)
    # --min-cell names the same option as --cell (the finest cell with --max-error).
    r = geom("mesh", SCENES / "csg_part.json", "-o", tmp_path / "m.stl", "--min-cell", "0.05", "--features",
             "--max-error", "0.02", "--max-cell", "1.0", "--json")
    assert json.loads(r.stdout)["objects"][0]["triangles"] == adaptive["triangles"]
    assert (tmp_path / "m.stl").read_bytes() == (tmp_path / "a.stl").read_bytes()
    r = geom("mesh", SCENES / "csg_part.json", "-o", tmp_path / "b.stl", "--max-error", "-1")
    assert r.returncode == 2


def test_mesh_formats_bounds_decimate_check(tmp_path):
    scene = write(tmp_path / "part.json", BRACKET)
    for fmt in ["stl", "obj", "ply", "off", "3mf", "glb"]:
        out = tmp_path / f"p.{fmt}"
        r = geom("mesh", scene, "-o", out, "--resolution", 30, "--format", fmt)
        assert r.returncode == 0, (fmt, r.stderr)
        info = json.loads(geom("info", out, "--json").stdout)["objects"][0]
        assert info["closed"], fmt
    # --bounds cuts the part (and closes the cut)
    r = geom("mesh", scene, "-o", tmp_path / "half.stl", "--bounds", "0,-11,-6,21,11,6", "--resolution", 40, "--json")
    obj = json.loads(r.stdout)["objects"][0]
    assert obj["clipped"] and obj["closed"]
    assert obj["volume"] == pytest.approx(20 * 20 * 10 - np.pi * 16 * 10, rel=1e-2)  # the bore is in the kept half
    # --decimate keeps it closed with fewer triangles; --check runs the full check (exit 0: no defects)
    full = json.loads(geom("mesh", scene, "-o", tmp_path / "f.stl", "--resolution", 60, "--json").stdout)["objects"][0]
    r = geom("mesh", scene, "-o", tmp_path / "d.stl", "--resolution", 60, "--decimate", 0.05, "--check", "--json")
    assert r.returncode == 0, r.stdout + r.stderr
    dec = json.loads(r.stdout)["objects"][0]
    assert dec["triangles"] < full["triangles"] / 2
    assert dec["closed"] and dec["manifold"] and dec["intersecting_pairs"] == 0
    assert dec["volume"] == pytest.approx(full["volume"], rel=1e-2)


def test_mesh_fragments_of_thin_parts(tmp_path):
    # The gyroid sheet clipped by a ball has slivers thinner than a cell where
    # the ball grazes the sheet: one body by default, its pieces with
    # --keep-fragments.
    scene = scene_with(tmp_path, '{"intersection": [{"gyroid": {"period": 2, "thickness": 0.3}}, '
                                 '{"sphere": {"radius": 3}}]}')
    one = json.loads(geom("mesh", scene, "-o", tmp_path / "g.stl", "--resolution", 64, "--json").stdout)
    pieces = json.loads(geom("mesh", scene, "-o", tmp_path / "p.stl", "--resolution", 64, "--json",
                             "--keep-fragments").stdout)
    assert one["objects"][0]["components"] == 1
    assert pieces["objects"][0]["components"] > 1
    assert pieces["objects"][0]["closed"] and pieces["objects"][0]["manifold"]


def test_mesh_preview_png(tmp_path):
    scene = write(tmp_path / "part.json", BRACKET)
    r = geom("mesh", scene, "-o", tmp_path / "p.stl", "--resolution", 30, "--preview", tmp_path / "p.png")
    if "--preview" in r.stderr and r.returncode == 2:
        pytest.skip("geom built without the render module")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ------------------------------------------------------ info / check / convert --


def test_info_mesh_and_scene(tmp_path):
    out = tmp_path / "ball.stl"
    scene = scene_with(tmp_path, '{"sphere": {"radius": 2}}')
    assert geom("mesh", scene, "-o", out, "--resolution", 40, "-q").returncode == 0
    r = geom("info", out)
    assert r.returncode == 0
    assert "vertices" in r.stdout and "genus 0" in r.stdout and "closed, manifold" in r.stdout
    j = json.loads(geom("info", out, "--json").stdout)
    assert j["type"] == "mesh"
    (o,) = j["objects"]
    m = trimesh.load(out)
    assert o["triangles"] == len(m.faces)
    assert o["area"] == pytest.approx(m.area, rel=1e-5)
    assert o["volume"] == pytest.approx(m.volume, rel=1e-5)
    assert o["volume"] == pytest.approx(4 / 3 * np.pi * 8, rel=1e-2)
    assert o["components"] == 1 and o["genus"] == 0 and o["closed"] and o["manifold"]
    np.testing.assert_allclose(o["bounds"], np.concatenate(m.bounds), rtol=0, atol=1e-5)
    # The scene options on a mesh file are usage errors, not ignored.
    for extra in (["--object", "x"], ["--cell", "0.1"], ["--resolution", "20"]):
        for command in ("info", "check"):
            r = geom(command, out, *extra)
            assert r.returncode == 2, (command, extra, r.stderr)
            assert f"{extra[0]}: applies to scene files (.json) only; {out} is a mesh file" in r.stderr
    js = json.loads(geom("info", SCENES / "cage.json", "--json").stdout)
    assert js["type"] == "scene"
    assert [x["name"] for x in js["objects"]] == ["torus", "creased_cube"]
    assert js["objects"][0]["genus"] == 1 and js["objects"][1]["genus"] == 0
    assert all(x["kind"] == "subdivision" for x in js["objects"])


def open_mesh_obj(path):
    # a cube with its top face missing: 4 boundary edges
    path.write_text(
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
        "f 1 4 3 2\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n"
    )
    return path


def test_check_exit_status_and_offending_elements(tmp_path):
    good = tmp_path / "ball.stl"
    scene = scene_with(tmp_path, '{"sphere": {"radius": 1}}')
    geom("mesh", scene, "-o", good, "--resolution", 20, "-q")
    r = geom("check", good)
    assert r.returncode == 0 and ": ok:" in r.stdout
    bad = open_mesh_obj(tmp_path / "open.obj")
    r = geom("check", bad)
    assert r.returncode == 3
    assert "DEFECTS" in r.stdout and "boundary edges (4):" in r.stdout
    j = json.loads(geom("check", bad, "--json").stdout)
    assert j["defects"] is True
    edges = {tuple(e) for e in j["objects"][0]["offending"]["boundary_edges"]}
    assert edges == {(4, 5), (5, 6), (6, 7), (4, 7)}
    r = geom("check", SCENES / "molecule.json", "--resolution", 40)
    assert r.returncode == 0, r.stdout


def test_check_reports_collapsed_stl_facets(tmp_path):
    # A closed tetrahedron plus, as facet 2, a facet with two equal corners: welding drops it and the
    # rest is a valid solid, but the file has a defect.
    v = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
    tetra = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]

    def stl(path, facets):
        text = "solid t\n"
        for f in facets:
            text += " facet normal 0 0 0\n  outer loop\n"
            text += "".join(f"   vertex {v[i][0]} {v[i][1]} {v[i][2]}\n" for i in f)
            text += "  endloop\n endfacet\n"
        return write(path, text + "endsolid t\n")

    bad = stl(tmp_path / "t.stl", tetra[:2] + [(1, 1, 2)] + tetra[2:])
    info = json.loads(geom("info", bad, "--json").stdout)["objects"][0]
    assert info["triangles"] == 4 and info["closed"]
    r = geom("check", bad)
    assert r.returncode == 3, r.stdout + r.stderr
    assert "DEFECTS" in r.stdout
    assert "collapsed facets of the file (two equal corners; dropped when welding) (1): 2" in r.stdout
    j = json.loads(geom("check", bad, "--json").stdout)["objects"][0]
    assert j["collapsed_facets"] == 1 and j["offending"]["collapsed_facets"] == [2] and not j["valid"]
    r = geom("check", stl(tmp_path / "g.stl", tetra))
    assert r.returncode == 0, r.stdout


def test_convert_between_formats(tmp_path):
    scene = scene_with(tmp_path, '{"torus": {"major_radius": 2, "minor_radius": 0.6}}')
    src = tmp_path / "t.stl"
    geom("mesh", scene, "-o", src, "--resolution", 40, "-q")
    ref = trimesh.load(src)
    for ext in ["obj", "ply", "off", "3mf", "glb"]:
        out = tmp_path / f"t.{ext}"
        r = geom("convert", src, out)
        assert r.returncode == 0, (ext, r.stderr)
        assert r.stdout.startswith(f"wrote {out}")
        j = json.loads(geom("info", out, "--json").stdout)["objects"][0]
        assert j["triangles"] == len(ref.faces) and j["genus"] == 1
        assert j["volume"] == pytest.approx(ref.volume, rel=1e-5)
    r = geom("convert", src, tmp_path / "x.obj", "--json")
    assert json.loads(r.stdout)["format"] == "obj"
    r = geom("convert", tmp_path / "missing.stl", tmp_path / "y.obj")
    assert r.returncode == 1 and "missing.stl" in r.stderr
    r = geom("convert", scene, tmp_path / "y.obj")
    assert r.returncode == 1 and "is a scene file, not a mesh: mesh it with geom mesh" in r.stderr
    assert not (tmp_path / "y.obj").exists()


def test_subdiv_subcommand(tmp_path):
    out = tmp_path / "cube.obj"
    r = geom("--json", "subdiv", ROOT / "samples" / "subdiv" / "cube.obj", "-o", out, "--levels", 2)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["result"]["closed"]


# ------------------------------------------------------------- usage errors --


@pytest.mark.parametrize(
    "args, message",
    [
        ([], None),
        (["frobnicate"], "frobnicate"),
        (["mesh"], "required"),
        (["mesh", "x.json"], "--output is required"),
        (["mesh", "x.json", "-o", "y.stl", "--cell", "1", "--resolution", "3"], "excludes"),
        (["mesh", "x.json", "-o", "y.stl", "--bounds", "1,2,3"], "expected 6 numbers"),
        (["mesh", "x.json", "-o", "y.stl", "--bounds", "0,0,0,1,a,1"], "'a' is not a number"),
        (["mesh", "x.json", "-o", "y.stl", "--format", "dwg"], "dwg"),
        (["mesh", "x.json", "-o", "y.stl", "--cell", "-1"], "--cell"),
        (["check"], "required"),
        (["convert", "a.stl"], "required"),
    ],
)
def test_usage_errors_exit_2(args, message):
    r = geom(*args)
    if not args:
        assert r.returncode == 0 and "mesh" in r.stdout  # bare `geom` prints the help
        return
    assert r.returncode == 2, r.stdout + r.stderr
    assert message in r.stderr


def test_help_and_version():
    r = geom("mesh", "--help")
    assert r.returncode == 0 and "--resolution" in r.stdout and "--bounds" in r.stdout
    assert geom("--version").returncode == 0


# -------------------------------------------------------------- bad inputs --


def failing(tmp_path, scene, *extra):
    out = tmp_path / "out.stl"
    r = geom("mesh", scene, "-o", out, *extra)
    assert r.returncode == 1, r.stdout + r.stderr
    assert not out.exists()
    assert r.stderr.startswith("geom: error: ")
    return r.stderr


def test_bad_scene_inputs(tmp_path):
    s = write(tmp_path / "bad.json", '{"libgeom": 1,\n "objects": [}')
    assert f"{s}:2:14: malformed JSON" in failing(tmp_path, s)
    s = scene_with(tmp_path, '{"sphere": {"radius": "big"}}')
    assert "/objects/0/solid/sphere/radius: expected a positive number, got a string \"big\"" in failing(tmp_path, s)
    s = scene_with(tmp_path, '{"sphre": {"radius": 1}}')
    assert "/objects/0/solid/sphre: unknown node \"sphre\"" in failing(tmp_path, s)
    s = write(tmp_path / "part.json", BRACKET.replace('"radius": 4', '"radius": -4'))
    err = failing(tmp_path, s)
    assert f"{s}:8:68: /objects/0/solid/difference/1/solid/cylinder/radius: expected a positive number, got -4" in err
    s = write(tmp_path / "cage.json", '{"libgeom": 1, "objects": [{"name": "c", "subdiv": {"cage": "nope/cage.obj"}}]}')
    assert f"cage file not found: {tmp_path / 'nope' / 'cage.obj'}" in failing(tmp_path, s)
    s = scene_with(tmp_path, '{"ref": "a"}', extra='"definitions": {"a": {"union": [{"ref": "b"}]}, "b": {"ref": "a"}}, ')
    assert "cyclic reference: a -> b -> a" in failing(tmp_path, s)
    s = scene_with(tmp_path, '{"expression": "sqrt(x^2 + y^2) - )"}')
    assert "expression syntax error at column 19 of \"sqrt(x^2 + y^2) - )\": expected a number" in failing(tmp_path, s)
    s = scene_with(tmp_path, '{"gyroid": {"period": 2, "thickness": 0.3}}')
    assert "the solid is unbounded" in failing(tmp_path, s) and "--bounds" in failing(tmp_path, s)
    # ... which --bounds fixes
    r = geom("mesh", s, "-o", tmp_path / "g.stl", "--bounds", "0,0,0,2,2,2", "--resolution", 20)
    assert r.returncode == 0, r.stderr
    assert "cannot read" in failing(tmp_path, tmp_path / "missing.json")


def test_bad_outputs_are_reported_before_any_work(tmp_path):
    scene = write(tmp_path / "part.json", BRACKET)
    t0 = time.monotonic()
    r = geom("mesh", scene, "-o", tmp_path / "no" / "such" / "folder" / "p.stl", "--cell", "0.02")
    assert r.returncode == 1
    assert f"the folder '{tmp_path / 'no' / 'such' / 'folder'}' does not exist" in r.stderr
    assert time.monotonic() - t0 < 5  # refused before meshing at a fine cell
    if os.geteuid() == 0:
        target = Path("/proc/geom-test-output.stl")  # root writes anywhere but in /proc
    else:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        target = ro / "p.stl"
    r = geom("mesh", scene, "-o", target)
    assert r.returncode == 1 and "is not writable" in r.stderr
    (tmp_path / "adir.stl").mkdir()
    r = geom("mesh", scene, "-o", tmp_path / "adir.stl")
    assert r.returncode == 1 and "it is a folder" in r.stderr
    r = geom("convert", scene, tmp_path / "no" / "x.obj")
    assert r.returncode == 1 and "does not exist" in r.stderr


def test_outputs_never_replace_the_input_or_each_other(tmp_path):
    scene = write(tmp_path / "part.json", BRACKET)
    text = scene.read_text()
    # The scene itself, by its name or another one (./, a link).
    (tmp_path / "link.json").symlink_to(scene)
    for target in (scene, tmp_path / "." / "part.json", tmp_path / "link.json"):
        r = geom("mesh", scene, "-o", target, "--format", "stl")
        assert r.returncode == 1, r.stderr
        assert "is the scene file" in r.stderr and "nothing was written" in r.stderr
    r = geom("mesh", scene, "-o", tmp_path / "p.stl", "--preview", scene)
    assert r.returncode == 1 and "the --preview picture" in r.stderr and "is the scene file" in r.stderr
    assert scene.read_text() == text
    # The preview over the mesh.
    r = geom("mesh", scene, "-o", tmp_path / "p.stl", "--preview", tmp_path / "p.stl")
    assert r.returncode == 1 and "is the same file as the output" in r.stderr
    assert not (tmp_path / "p.stl").exists()
    # A subdivision cage.
    cage = tmp_path / "cube.obj"
    shutil.copy(ROOT / "samples" / "subdiv" / "cube.obj", cage)
    before = cage.read_bytes()
    r = geom("subdiv", cage, "-o", cage)
    assert r.returncode == 1 and "is the cage" in r.stderr and cage.read_bytes() == before


def test_special_files_are_written_into_not_replaced(tmp_path):
    scene = scene_with(tmp_path, '{"sphere": {"radius": 1}}')
    r = geom("mesh", scene, "-o", "/dev/null", "--format", "stl", "--resolution", 16)
    assert r.returncode == 0, r.stderr
    assert Path("/dev/null").is_char_device()
    if Path("/dev/full").is_char_device():  # writes fail with ENOSPC
        r = geom("mesh", scene, "-o", "/dev/full", "--format", "stl", "--resolution", 16)
        assert r.returncode == 1 and "No space left on device" in r.stderr, r.stderr
        assert Path("/dev/full").is_char_device()


def test_too_large_resolution_is_refused_with_the_estimate(tmp_path):
    scene = write(tmp_path / "part.json", BRACKET)
    t0 = time.monotonic()
    r = geom("mesh", scene, "-o", tmp_path / "p.stl", "--resolution", 200000)
    assert r.returncode == 1
    assert "needs an estimated" in r.stderr and "of memory" in r.stderr and "--max-memory" in r.stderr
    assert time.monotonic() - t0 < 10
    assert not (tmp_path / "p.stl").exists()
    # a smaller limit refuses a moderate job too
    r = geom("mesh", scene, "-o", tmp_path / "p.stl", "--resolution", 2000, "--max-memory", 0.01)
    assert r.returncode == 1 and "given by --max-memory" in r.stderr
    for bad in ("0", "-1", "nan", "1x"):
        r = geom("mesh", scene, "-o", tmp_path / "p.stl", "--max-memory", bad)
        assert r.returncode == 2 and f"--max-memory: must be a positive number, got '{bad}'" in r.stderr, r.stderr
        assert len(r.stderr) < 200


# ------------------------------------------------------------ no lost data --


def test_failing_run_leaves_previous_files_untouched(tmp_path):
    good = '{"sphere": {"radius": 1}}'
    scene = scene_with(tmp_path, good, name="first",
                       extra_object=', {"name": "second", "solid": {"half_space": {"normal": [0, 0, 1], "d": 0}}}')
    first = tmp_path / "out-first.stl"
    first.write_bytes(b"previous content")
    r = geom("mesh", scene, "-o", tmp_path / "out.stl", "--resolution", 20)
    assert r.returncode == 1 and "unbounded" in r.stderr
    assert first.read_bytes() == b"previous content"  # the first object was meshed but nothing was written
    assert not (tmp_path / "out-second.stl").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out-first.stl", "scene.json"]


def test_sigint_cancels_cleanly_and_keeps_the_previous_output(tmp_path):
    out = tmp_path / "part.stl"
    out.write_bytes(b"previous content")
    p = subprocess.Popen([GEOM, "mesh", str(SCENES / "gyroid_part.json"), "-o", str(out), "--cell", "0.04",
                          "--threads", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(1.5)
    assert p.poll() is None, "the job finished before it could be interrupted"
    t0 = time.monotonic()
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=60)
    assert time.monotonic() - t0 < 20
    assert p.returncode == 130  # 128 + SIGINT
    assert "cancelled" in stderr and "untouched" in stderr
    assert out.read_bytes() == b"previous content"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["part.stl"]  # no temporary left behind


# ------------------------------------------------------------------ samples --

SAMPLES = sorted(SCENES.glob("*.json"))


def test_every_sample_is_tested():
    assert {p.name for p in SAMPLES} >= {"drill.json", "csg_part.json", "molecule.json", "superellipsoids.json",
                                         "blade.json", "cage.json", "gyroid_part.json"}


@pytest.mark.parametrize("path", SAMPLES, ids=[p.stem for p in SAMPLES])
def test_sample_meshes_closed_manifold_with_expected_volume(tmp_path, path):
    res = {"gyroid_part": 90, "drill": 100, "procedural": 160}.get(path.stem, 48)
    r = geom("mesh", path, "-o", tmp_path / "out.stl", "--resolution", res, "--json")
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    scene = lg.Scene.load(str(path))
    for obj in report["objects"]:
        # Note: unions may enclose cavities (inward components), so `outward`
        # is not asserted here; closed, manifold and oriented are.
        assert obj["closed"] and obj["manifold"] and obj["oriented"], obj["name"]
        m = trimesh.load(obj["output"])
        assert m.volume == pytest.approx(obj["volume"], rel=1e-4)  # what was written is what was reported
        so = scene.object(obj["name"])
        if so.kind == "solid":
            b = obj["bounds"]
            clip = lg.box([b[3] - b[0] + 2, b[4] - b[1] + 2, b[5] - b[2] + 2],
                          center=[(b[0] + b[3]) / 2, (b[1] + b[4]) / 2, (b[2] + b[5]) / 2])
            # Thin twigs (the L-system bush) lose a few percent to a lattice of
            # a few cells across them; the bush's reference volume at 2e-3
            # costs 40 s, at 1e-2 two.
            fine = path.stem != "procedural"
            expected = (so.solid & clip).volume(tolerance=2e-3 if fine else 1e-2)
            tol = {"gyroid_part": 0.05, "procedural": 0.04}.get(path.stem, 0.02)
            assert obj["volume"] == pytest.approx(expected, rel=tol), obj["name"]
        else:
            assert obj["volume"] > 0
            assert obj["genus"] == (1 if obj["name"] == "torus" else 0)


def test_mesh_refuses_nan_options_and_empty_results(tmp_path):
    scene = scene_with(tmp_path, '{"sphere": {"radius": 1}}')
    for opt in ("--cell", "--max-memory", "--decimate", "--max-error"):
        r = geom("mesh", scene, "-o", tmp_path / "a.stl", opt, "nan")
        assert r.returncode == 2, (opt, r.stderr)
        assert f"{opt}: must be" in r.stderr and "got 'nan'" in r.stderr, r.stderr
    # Nothing inside the bounds: an error, and no file.
    r = geom("mesh", scene, "-o", tmp_path / "e.stl", "--bounds", "5,5,5,6,6,6", "--resolution", "10")
    assert r.returncode == 1
    assert 'object "a": the mesh is empty' in r.stderr
    # An empty solid is called empty, not unbounded.
    empty = scene_with(tmp_path, '{"intersection": [{"sphere": {"radius": 1}}, '
                                 '{"sphere": {"radius": 1, "center": [5, 0, 0]}}]}')
    r = geom("mesh", empty, "-o", tmp_path / "e.stl")
    assert r.returncode == 1
    assert "the solid is empty" in r.stderr and "unbounded" not in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.json"]


def test_mesh_under_a_file_size_limit_fails_cleanly(tmp_path):
    import resource

    scene = scene_with(tmp_path, '{"sphere": {"radius": 1}}')
    out = tmp_path / "big.stl"
    out.write_text("precious")

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000))
        # (Python ignores SIGXFSZ; the child gets the default back, as a shell gives it.)
        signal.signal(signal.SIGXFSZ, signal.SIG_DFL)

    r = geom("mesh", scene, "-o", out, "--resolution", "64", preexec_fn=limit)
    assert r.returncode == 1, r.stderr
    assert "File too large" in r.stderr
    assert out.read_text() == "precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.stl", "scene.json"]


def test_usage_errors_and_thread_counts(tmp_path):
    scene = scene_with(tmp_path, '{"sphere": {"radius": 1}}')
    # More threads than cores: the same result, and no TBB warning on stderr.
    r = geom("mesh", scene, "-o", tmp_path / "a.stl", "--threads", "64", "--resolution", "16", "-q")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    r1 = geom("mesh", scene, "-o", tmp_path / "b.stl", "--threads", "1", "--resolution", "16", "-q")
    assert r1.returncode == 0
    assert (tmp_path / "a.stl").read_bytes() == (tmp_path / "b.stl").read_bytes()
    # --max-cell limits the adaptive mode only: alone it is an error, not ignored.
    r = geom("mesh", scene, "-o", tmp_path / "c.stl", "--max-cell", "0.5")
    assert r.returncode == 1 and "needs max_error > 0" in r.stderr
    if shutil.which("geom") and "render" in geom("--help").stdout:
        for opt, bad in (("--view", "nope"), ("--projection", "nope"), ("--filter", "nope")):
            r = geom("render", tmp_path / "a.stl", "-o", tmp_path / "p.png", opt, bad)
            assert r.returncode == 2, (opt, r.returncode, r.stderr)
            assert "nope" in r.stderr
        assert not (tmp_path / "p.png").exists()
