"""libgeom.LSystem: derivation, the turtle's segments as numpy arrays, tubes
and the blobby solid, checked against hand-derived words, an independent
re-implementation of the stochastic choice, closed forms and trimesh."""

import importlib.util
import json
import math
import shutil
import signal
import subprocess
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull

import libgeom as lg

ABOP_85 = "a[+a]a[-a-a]a[+a[+a]a[-a-a]a]a[+a]a[-a-a]a[-a[+a]a[-a-a]a-a[+a]a[-a-a]a]a[+a]a[-a-a]a"


def test_bracketed_words():
    s = lg.LSystem("a", ["a -> a[+a]a[-a-a]a"])
    assert s.word == "a"
    one = s.derive(1)
    assert one.word == "a[+a]a[-a-a]a"
    two = s.derive(2)
    assert len(ABOP_85) == 85
    assert two.word == ABOP_85 and len(two) == 85 and two.steps == 2
    # derive returns a new system; the original is unchanged.
    assert s.word == "a" and one.derive(1).word == ABOP_85
    assert "steps=2" in repr(two) and "length=85" in repr(two)


def test_rules_as_text_and_pairs():
    text = """
    # algae
    a -> ab
    b -> a
    """
    assert lg.LSystem("a", text).derive(5).word == "abaababaabaab"
    s = lg.LSystem("F", [("F -> A", 0.25), ("F -> B", 0.75)], seed=3)
    assert [p["probability"] for p in s.productions] == [0.25, 0.75]
    with pytest.raises(
        TypeError, match=r"rules\[1\]: expected a string or a \(string, probability\) pair, got int"
    ):
        lg.LSystem("F", ["F -> A", 3])
    with pytest.raises(TypeError, match="rules: expected a string or a sequence"):
        lg.LSystem("F", 3)


def _splitmix64(x):
    m = (1 << 64) - 1
    x = (x + 0x9E3779B97F4A7C15) & m
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & m
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & m
    return x ^ (x >> 31)


def _unit(seed, step, index):
    return (_splitmix64(_splitmix64(_splitmix64(seed) ^ step) ^ index) >> 11) * 2.0**-53


def test_stochastic_choice_matches_independent_generator():
    probs = {"A": 0.2, "B": 0.5, "C": 0.3}
    rules = [f"F ->({p}) {c}" for c, p in probs.items()]
    n = 70000  # three chunks of the parallel derivation
    for seed in (0, 12345):
        w = lg.LSystem("F" * n, rules, seed=seed).derive(1).word
        expected = []
        for i in range(n):
            u = _unit(seed, 0, i)
            expected.append("A" if u < 0.2 else "B" if u < 0.7 else "C")
        assert w == "".join(expected)
        counts = Counter(w)
        for c, p in probs.items():
            assert abs(counts[c] / n - p) < 4.5 * math.sqrt(p * (1 - p) / n)
    # Reproducible across calls, different across seeds.
    a = lg.LSystem("F", ["F ->(0.5) F[+F]F", "F ->(0.5) F[-F]F"], seed=9).derive(4).word
    assert a == lg.LSystem("F", ["F ->(0.5) F[+F]F", "F ->(0.5) F[-F]F"], seed=9).derive(4).word
    assert a != lg.LSystem("F", ["F ->(0.5) F[+F]F", "F ->(0.5) F[-F]F"], seed=10).derive(4).word


def test_context_and_parameters():
    s = lg.LSystem("baaaaaaaa", ["b < a -> b", "b -> a"])
    assert [s.derive(k).word for k in range(3)] == ["baaaaaaaa", "abaaaaaaa", "aabaaaaaa"]
    assert lg.LSystem("A+B", ["A < B -> X"], ignore="+").derive(1).word == "A+X"
    p = lg.LSystem("F(5)", ["F(t) : t > 2 -> F(t-1) H(t+7)"])
    assert p.derive(2).word == "F(3)H(11)H(12)"
    assert p.derive(2).modules == [("F", (3.0,)), ("H", (11.0,)), ("H", (12.0,))]
    assert p.derive(2).symbols == "FHH"
    c = lg.LSystem("A(1)", ["A(x) -> A(x*R)"], constants={"R": 1.5})
    assert c.derive(3).word == "A(3.375)"


def test_errors():
    with pytest.raises(
        ValueError,
        match=r"rule 1 \"F\(t\) -> F\(s\)\": unknown name 's' \(parameters: t\) at column 11",
    ):
        lg.LSystem("F(1)", ["F(t) -> F(s)"])
    with pytest.raises(TypeError, match=r"constants\['R'\]: expected a number, got str"):
        lg.LSystem("F", [], constants={"R": "1"})
    with pytest.raises(ValueError, match="must sum to 1, got 0.9"):
        lg.LSystem("F", ["F ->(0.5) A", "F ->(0.4) B"])
    with pytest.raises(ValueError, match="longer than max_length 100 modules"):
        lg.LSystem("F", ["F -> FF"], max_length=100).derive(7)
    with pytest.raises(ValueError, match="interpret: ']' at module 0 has no matching"):
        lg.LSystem("]F").segments()
    with pytest.raises(ValueError, match=r"heading: expected 3 numbers"):
        lg.LSystem("F").segments(heading=[0, 1])
    with pytest.raises(ValueError, match="tubes: sides must be >= 3, got 2"):
        lg.LSystem("F").tubes(sides=2)


def test_square_segments():
    seg = lg.LSystem("F+F+F+F").segments(angle=90, step=2.0, width=0.5)
    assert len(seg) == 4 and seg.a.shape == (4, 3) and seg.b.shape == (4, 3)
    assert seg.radii.shape == (4, 2) and seg.depth.shape == (4,) and seg.depth.dtype == np.int64
    np.testing.assert_allclose(seg.b, [[0, 0, 2], [-2, 0, 2], [-2, 0, 0], [0, 0, 0]], atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(seg.b - seg.a, axis=1), 2.0, rtol=1e-15)
    np.testing.assert_array_equal(seg.radii, 0.25)
    np.testing.assert_array_equal(seg.parent, [-1, 0, 1, 2])
    # Tropism bends the heading towards T by elasticity * |H x T| after each segment.
    bent = lg.LSystem("FF").segments(tropism=[1, 0, 0], elasticity=0.2)
    np.testing.assert_allclose(bent.b[1] - bent.a[1], [math.sin(0.2), 0, math.cos(0.2)], atol=1e-15)
    with pytest.raises(ValueError, match=r"tropism: expected 3 numbers"):
        lg.LSystem("F").segments(tropism=[1, 0])
    # Branches: depth and the restored position.
    br = lg.LSystem("F[+F[-F]]F").segments(angle=30)
    np.testing.assert_array_equal(br.depth, [0, 1, 2, 0])
    np.testing.assert_allclose(br.a[3], [0, 0, 1], atol=1e-15)


def plant(steps=2):
    return lg.LSystem("F", ["F -> F[+F]F[-F]F"]).derive(steps)


def test_tubes_are_closed_and_oriented():
    kw = {"angle": 25.7, "width": 0.3, "width_factor": 0.8}
    m = plant(2).tubes(sides=10, **kw)
    report = m.check()
    assert report.closed and report.oriented and report.edge_manifold and report.vertex_manifold
    parts = m.components()
    assert len(parts) > 1
    for part in parts:
        assert part.check().is_valid_solid  # with the self-intersection test: the mitres are clean
        tm = part.to_trimesh()
        assert tm.is_watertight and tm.is_winding_consistent and tm.volume > 0
    # A straight chain: one tube, the volume of the inscribed prism.
    tube = lg.LSystem("FFF").tubes(sides=32, width=0.4)
    tm = trimesh.Trimesh(tube.vertices, tube.faces)
    assert tm.is_watertight
    assert tm.volume == pytest.approx(0.5 * 32 * 0.04 * math.sin(2 * math.pi / 32) * 3, rel=1e-12)


def test_solid_meshes_to_one_manifold():
    s = plant(1).solid(angle=25.7, width=0.3)
    m = lg.mesh(s, cell=0.04)
    report = m.check()
    assert report.is_valid_solid and report.components == 1 and report.genus == 0
    tm = trimesh.Trimesh(m.vertices, m.faces)
    assert tm.is_watertight and tm.is_winding_consistent and tm.body_count == 1
    # A lone chain is a capsule of exactly the segment radius.
    cap = lg.mesh(lg.LSystem("FF").solid(width=0.3), cell=0.03)
    expected = math.pi * 0.15**2 * 2 + 4 / 3 * math.pi * 0.15**3
    assert cap.volume == pytest.approx(expected, rel=0.02)
    # TurtleSegments has the same geometry methods.
    seg = plant(1).segments(angle=25.7, width=0.3)
    assert seg.tubes(sides=6).num_faces == plant(1).tubes(sides=6, angle=25.7, width=0.3).num_faces
    assert "TurtleSegments(n=5, max_depth=1)" == repr(seg)


# --------------------------------------------------------------- geom CLI ---

GEOM = shutil.which("geom")
needs_geom = pytest.mark.skipif(GEOM is None, reason="the geom tool is not on PATH")


def geom(*args):
    return subprocess.run([GEOM, *args], capture_output=True, text=True, timeout=60, check=False)


@needs_geom
def test_cli_word_and_errors(tmp_path):
    r = geom("lsystem", "--axiom", "a", "--rule", "a -> a[+a]a[-a-a]a", "-n", "2", "--word")
    assert r.returncode == 0 and r.stdout.strip() == ABOP_85
    r = geom(
        "--json",
        "lsystem",
        "--axiom",
        "F(5)",
        "--rule",
        "F(t) : t > 2 -> F(t-1) H(t+7)",
        "-n",
        "2",
        "--word",
    )
    report = json.loads(r.stdout)
    assert report["word"] == "F(3)H(11)H(12)" and report["length"] == 3
    r = geom("lsystem", "--axiom", "F", "--rule", "F -> F(", "-o", str(tmp_path / "x.stl"))
    assert r.returncode == 1
    assert 'LSystem: rule 1 "F -> F(": expected an expression, got the end at column 8' in r.stderr
    assert not (tmp_path / "x.stl").exists()
    r = geom("lsystem", "--axiom", "F")
    assert r.returncode == 2 and "nothing to do" in r.stderr
    r = geom("lsystem", "--axiom", "F", "--define", "R", "--word")
    assert r.returncode == 1 and '--define expects NAME=NUMBER, got "R"' in r.stderr
    r = geom("lsystem", "--axiom", "F", "--steps", "-1", "--word")
    assert r.returncode == 2
    r = geom("lsystem", "--axiom", "F", "--tropism", "1", "0", "--word")
    assert r.returncode == 2 and "--tropism: At least 3 required but received 2" in r.stderr
    r = geom("lsystem", "--axiom", "F", "-o", str(tmp_path / "x.xyz"))
    assert r.returncode == 1 and "xyz" in r.stderr
    # A word that draws nothing writes nothing (an empty axiom, or no F).
    for axiom, length in (("", 0), ("A+B", 3)):
        r = geom("lsystem", "--axiom", axiom, "-o", str(tmp_path / "x.stl"))
        assert r.returncode == 1, r.stderr
        assert f"the word of {length} symbols draws nothing (no segment); nothing was written" in r.stderr
        assert not (tmp_path / "x.stl").exists()


@needs_geom
def test_cli_meshes(tmp_path):
    rules = tmp_path / "plant.txt"
    rules.write_text("# a bush\nF -> F[+F]F[-F]F\n")
    out = tmp_path / "plant.stl"
    r = geom(
        "--json",
        "lsystem",
        "--axiom",
        "F",
        "--rules-file",
        str(rules),
        "-n",
        "2",
        "--angle",
        "25.7",
        "--width",
        "0.3",
        "--solid",
        "--cell",
        "0.05",
        "-o",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["segments"] == 25 and report["geometry"] == "solid"
    assert report["mesh"]["closed"] and report["mesh"]["components"] == 1
    tm = trimesh.load(out)
    assert tm.is_watertight and tm.body_count == 1
    if hasattr(lg, "render"):  # geom has --preview when the renderer is built
        png = tmp_path / "plant.png"
        r = geom(
            "lsystem",
            "--axiom",
            "F",
            "--rule",
            "F -> F[+F]F",
            "-n",
            "2",
            "-o",
            str(out),
            "--preview",
            str(png),
        )
        assert r.returncode == 0, r.stderr
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    obj = tmp_path / "plant.obj"
    r = geom(
        "lsystem",
        "--axiom",
        "F",
        "--rule",
        "F -> F[+F]F[-F]F",
        "-n",
        "2",
        "--sides",
        "6",
        "-o",
        str(obj),
    )
    assert (
        r.returncode == 0
        and r.stdout.startswith(f"wrote {obj}:")
        and "closed, manifold" in r.stdout
    )


# ---------------------------------------------------------------- samples ---

SAMPLES = Path(__file__).resolve().parents[2] / "samples" / "procedural"


def load_sample(name):
    spec = importlib.util.spec_from_file_location(name, SAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_sample_plant(tmp_path):
    r = load_sample("plant").main(tmp_path, steps=3, cell=0.02)
    assert len(r["segments"]) == 42
    leaves = r["leaves"].components()
    assert len(leaves) == 12 and all(leaf.check().is_valid_solid for leaf in leaves)
    assert r["report"].is_valid_solid and r["report"].components == 1
    tm = trimesh.load(tmp_path / "plant_solid.stl")
    assert tm.is_watertight and tm.body_count == 1
    tubes = trimesh.load(tmp_path / "plant_tubes.obj", process=False)
    assert tubes.is_watertight
    if hasattr(lg, "render"):
        assert r["image"].shape == (480, 960, 3) and (tmp_path / "plant.png").exists()
        assert (r["image"] < 200).any()  # something was drawn


def test_sample_gallery(tmp_path):
    r = load_sample("lsystem_gallery").main(tmp_path / "gallery.png", scale=0.5)
    for name, value in r.items():
        if name == "image":
            continue
        _system, mesh = value
        report = mesh.check()
        assert report.closed and report.oriented and report.edge_manifold, name
    # The monopodial tree's constants reach the words: after one step the
    # internode has length 1 and width 0.2, the apex is A(0.9, 0.2 * 0.707).
    tree = r["monopodial tree (2.6)"][0]
    assert tree.steps == 5
    first = tree.modules[:3]
    assert first[0] == ("!", (0.2,)) and first[1] == ("F", (1.0,)) and first[2] == ("[", ())
    gallery = load_sample("lsystem_gallery").SYSTEMS["monopodial tree (2.6)"][0]
    assert gallery.derive(1).word == "!(0.2)F(1)[&(45)B(0.6,0.1414)]/(137.5)A(0.9,0.1414)"


def test_segments_from_arrays():
    a = np.array([[0, 0, 0], [0, 0, 1], [0, 0, 1]], float)
    b = np.array([[0, 0, 1], [0, 0, 2], [0.5, 0, 1.5]], float)
    seg = lg.TurtleSegments(a, b, np.full(3, 0.1), depth=[0, 0, 1], parent=[-1, 0, 0])
    np.testing.assert_array_equal(seg.radii, 0.1)
    np.testing.assert_array_equal(seg.parent, [-1, 0, 0])
    parts = seg.tubes(sides=12).components()
    assert len(parts) == 2  # the stem (two segments, one tube) and the branch
    assert all(p.check().is_valid_solid for p in parts)
    m = lg.mesh(seg.solid(), cell=0.02)
    assert m.check().is_valid_solid and m.check().components == 1
    with pytest.raises(ValueError, match=r"b: expected shape \(3, 3\) like a, got \(2, 3\)"):
        lg.TurtleSegments(a, b[:2], np.ones(3))
    with pytest.raises(ValueError, match=r"radii: expected shape \(3, 2\) or \(3,\), got \(3, 3\)"):
        lg.TurtleSegments(a, b, np.ones((3, 3)))
    with pytest.raises(ValueError, match=r"depth: expected shape \(3,\), got \(2,\)"):
        lg.TurtleSegments(a, b, np.ones(3), depth=[0, 1])
    with pytest.raises(ValueError, match=r"a: expected shape \(n, 3\), got \(3, 2\)"):
        lg.TurtleSegments(a[:, :2], b, np.ones(3))
    with pytest.raises(ValueError, match="tubes: segment 0 has a negative radius"):
        lg.TurtleSegments(a, b, -np.ones(3)).tubes()


def _reference_derive(word, rules, ignore, steps):
    """Independent context-sensitive bracketed L-system (ABOP 1.8) on plain
    symbols: rules are (left, pred, right, successor) with '' for no context
    and '*' for any; context-sensitive rules first, then in order."""

    def left_of(w, i):
        j = i - 1
        while j >= 0:
            c = w[j]
            if c in ignore or c == "[":
                j -= 1
            elif c == "]":
                depth = 1
                while depth:
                    j -= 1
                    depth += {"]": 1, "[": -1}.get(w[j], 0)
                j -= 1
            else:
                return c
        return None

    def right_of(w, i):
        j = i + 1
        while j < len(w):
            c = w[j]
            if c in ignore:
                j += 1
            elif c == "[":
                depth = 1
                while depth:
                    j += 1
                    depth += {"[": 1, "]": -1}.get(w[j], 0)
                j += 1
            elif c == "]":
                return None
            else:
                return c
        return None

    ordered = [r for r in rules if r[0] or r[2]] + [r for r in rules if not (r[0] or r[2])]
    for _ in range(steps):
        out = []
        for i, c in enumerate(word):
            for lc, pred, rc, succ in ordered:
                if pred != c:
                    continue
                if lc and lc != "*" and left_of(word, i) != lc:
                    continue
                if rc and rc != "*" and right_of(word, i) != rc:
                    continue
                out.append(succ)
                break
            else:
                out.append(c)
        word = "".join(out)
    return word


def test_context_sensitive_plant_matches_reference():
    # ABOP Fig. 1.31 (a): signals travelling through a bracketed word, +-F ignored.
    table = [
        ("0", "0", "0", "0"),
        ("0", "0", "1", "1[+F1F1]"),
        ("0", "1", "0", "1"),
        ("0", "1", "1", "1"),
        ("1", "0", "0", "0"),
        ("1", "0", "1", "1F1"),
        ("1", "1", "0", "0"),
        ("1", "1", "1", "0"),
        ("", "+", "", "-"),
        ("", "-", "", "+"),
    ]
    rules = [f"{lc} < {p} > {rc} -> {s}" if lc else f"{p} -> {s}" for lc, p, rc, s in table]
    system = lg.LSystem("F1F1F1", rules, ignore="+-F")
    for steps in (1, 2, 5, 12, 20):
        expected = _reference_derive("F1F1F1", table, "+-F", steps)
        assert system.derive(steps).word == expected, steps
    grown = system.derive(30)
    assert len(grown) > 100 and grown.word.count("[") == grown.word.count("]")
    assert len(grown.segments(angle=22.5)) == grown.word.count("F")


def test_polygons_and_leaves():
    s = lg.LSystem("F[&{f+f+f+f}]F")
    (square,) = s.polygons()
    np.testing.assert_allclose(square, [[0, 0, 1], [0, 1, 1], [-1, 1, 1], [-1, 0, 1]], atol=1e-15)
    leaf = s.leaves(thickness=0.1)
    report = leaf.check()
    assert report.is_valid_solid and report.volume == pytest.approx(0.1, rel=1e-12)
    tm = trimesh.Trimesh(leaf.vertices, leaf.faces)
    assert tm.is_watertight and tm.volume == pytest.approx(0.1, rel=1e-12)
    # lg.leaves on any polygons, with the area from scipy's convex hull as reference.
    rng = np.random.default_rng(4)
    angles = np.sort(rng.uniform(0, 2 * np.pi, 9))
    poly = np.c_[np.cos(angles), np.sin(angles), np.zeros(9)] * 2.0
    slab = lg.leaves([poly], thickness=0.2)
    area = ConvexHull(poly[:, :2]).volume
    assert slab.check().is_valid_solid
    assert slab.volume == pytest.approx(0.2 * area, rel=1e-12)
    with pytest.raises(ValueError, match=r"polygons\[0\]: expected shape \(n, 3\)"):
        lg.leaves([poly[:, :2]], thickness=0.1)
    with pytest.raises(ValueError, match="leaves: thickness must be a positive number, got 0"):
        lg.leaves([poly], thickness=0)
    with pytest.raises(ValueError, match="'}' at module 1 has no matching '{'"):
        lg.LSystem("F}").polygons()


@needs_geom
def test_cli_leaves(tmp_path):
    out = tmp_path / "leaf.stl"
    r = geom(
        "--json",
        "lsystem",
        "--axiom",
        "F[&{f+f+f+f}]",
        "-n",
        "0",
        "--leaves",
        "0.05",
        "-o",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["polygons"] == 1 and report["leaves"] == 1
    assert report["mesh"]["closed"] and report["mesh"]["components"] == 2


@needs_geom
def test_cli_ctrl_c_cancels_the_solid(tmp_path):
    out = tmp_path / "big.stl"
    args = ["lsystem", "--axiom", "F", "--rule", "F -> F[+F]F[-F]F", "-n", "5", "--angle", "25.7"]
    args += ["--width", "0.3", "--solid", "--cell", "0.005", "-o", str(out)]
    proc = subprocess.Popen([GEOM, *args], stderr=subprocess.PIPE, text=True)
    time.sleep(0.4)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "cancelled (Ctrl-C)" in err
    assert not out.exists()
