"""Fractal terrain, von Koch curves and particle systems (libgeom.procedural)."""

import importlib.util
import json
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import trimesh

import libgeom as lg


def lattice_heights(mesh, size, n):
    """Heights of a square midpoint terrain on its (n+1)² lattice, z[j, i]."""
    v = np.asarray(mesh.vertices)
    ij = np.rint((v[:, :2] / size + 0.5) * n).astype(int)
    z = np.full((n + 1, n + 1), np.nan)
    z[ij[:, 1], ij[:, 0]] = v[:, 2]
    return z


def integral_above(mesh, base):
    v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    p, q, r = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    area = 0.5 * ((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0]))
    return float(np.sum(area * ((p[:, 2] + q[:, 2] + r[:, 2]) / 3 - base)))


# ----------------------------------------------------------------- terrain --
@pytest.mark.parametrize("levels", [0, 2, 5])
def test_midpoint_terrain_is_crack_free(levels):
    m = lg.terrain(levels=levels, size=2.0, seed=5)
    n = 2**levels
    assert m.vertices.shape == ((n + 1) ** 2, 3)
    assert m.faces.shape == (2 * n * n, 3)
    tm = trimesh.Trimesh(m.vertices, m.faces, process=False)
    edges = np.sort(tm.edges, axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert set(counts.tolist()) <= {1, 2}
    assert int(np.sum(counts == 1)) == 4 * n  # only the outer boundary is open
    assert len(np.unique(np.round(m.vertices[:, :2], 12), axis=0)) == len(m.vertices)
    assert tm.is_winding_consistent


def test_midpoint_rms_shrinks_by_roughness():
    size, levels, rough = 1.0, 8, 0.6
    m = lg.terrain(levels=levels, size=size, roughness=rough, amplitude=0.2, seed=1)
    n = 2**levels
    z = lattice_heights(m, size, n)
    assert not np.isnan(z).any()
    rms = []
    for k in range(1, levels + 1):
        s = n >> k
        d = []
        jj, ii = np.mgrid[0 : n + 1 : s, 0 : n + 1 : s]
        first = ((ii // s) % 2 == 1) | ((jj // s) % 2 == 1)  # new at level k
        for j, i in zip(jj[first], ii[first]):
            di = s if (i // s) % 2 else 0
            dj = s if (j // s) % 2 else 0
            d.append(z[j, i] - 0.5 * (z[j - dj, i - di] + z[j + dj, i + di]))
        rms.append(math.sqrt(np.mean(np.square(d))))
    for k in range(5, levels + 1):
        assert rms[k - 1] / rms[k - 2] == pytest.approx(rough, rel=0.08)
        assert rms[k - 1] == pytest.approx(0.2 * rough ** (k - 1), rel=0.06)


@pytest.mark.parametrize("kind", ["midpoint", "fbm"])
def test_terrain_slab_is_watertight_with_the_integral_volume(kind):
    detail = {"levels": 4} if kind == "midpoint" else {"resolution": 24}
    surface = lg.terrain(kind, size=3.0, amplitude=0.4, seed=9, **detail)
    base = float(surface.vertices[:, 2].min()) - 0.2
    slab = lg.terrain(kind, size=3.0, amplitude=0.4, seed=9, slab=True, base=base, **detail)
    report = slab.check()
    assert report.closed and report.oriented and report.outward and report.is_valid_solid
    tm = trimesh.Trimesh(slab.vertices, slab.faces, process=False)
    assert tm.is_watertight and tm.is_winding_consistent
    expected = integral_above(surface, base)
    assert tm.volume == pytest.approx(expected, rel=1e-12)
    assert report.volume == pytest.approx(expected, rel=1e-12)
    np.testing.assert_array_equal(slab.vertices[: len(surface.vertices)], surface.vertices)
    assert float(slab.vertices[:, 2].min()) == base
    # Default base: the lowest point minus size / 10.
    auto = lg.terrain(kind, size=3.0, amplitude=0.4, seed=9, slab=True, **detail)
    assert float(auto.vertices[:, 2].min()) == pytest.approx(base + 0.2 - 0.3)


def test_terrain_triangle_fbm_determinism_and_displace():
    t = lg.terrain(levels=3, shape="triangle", size=2.0, displacement="uniform", seed=4)
    assert t.faces.shape == (64, 3)
    assert t.vertices.shape == (45, 3)
    a = lg.terrain("fbm", resolution=20, seed=3)
    b = lg.terrain("fbm", resolution=20, seed=3)
    c = lg.terrain("fbm", resolution=20, seed=4)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    assert not np.array_equal(a.vertices, c.vertices)
    assert a.vertices[:, 0].min() == -0.5 and a.vertices[:, 0].max() == 0.5
    np.testing.assert_allclose(lg.terrain("fbm", resolution=20, seed=3, amplitude=0.2).vertices[:, 2],
                               2 * a.vertices[:, 2], rtol=1e-15, atol=0)
    grid = lg.terrain("fbm", resolution=3, amplitude=0.0)
    d = lg.midpoint_displace(grid, levels=2, seed=1)
    assert d.faces.shape == (18 * 16, 3)
    assert lg.terrain_slab(d, -1.0).check().is_valid_solid


def test_terrain_errors():
    with pytest.raises(ValueError, match=r"levels = 13 would give 134217728 triangles"):
        lg.terrain(levels=13)
    with pytest.raises(ValueError, match=r"roughness must be in \(0, 1\] \(roughness = 1.5\)"):
        lg.terrain(roughness=1.5)
    with pytest.raises(ValueError, match=r"roughness = nan"):
        lg.terrain(roughness=float("nan"))
    with pytest.raises(ValueError, match=r"size must be finite and > 0 \(size = -1\)"):
        lg.terrain(size=-1)
    with pytest.raises(ValueError, match=r"fbm_terrain: resolution must be >= 1 \(resolution = 0\)"):
        lg.terrain("fbm", resolution=0)
    with pytest.raises(ValueError, match=r"kind: expected one of 'midpoint', 'fbm', got 'perlin'"):
        lg.terrain("perlin")
    with pytest.raises(ValueError, match=r"shape: expected one of 'square', 'triangle', got 'hex'"):
        lg.terrain(shape="hex")
    with pytest.raises(ValueError, match=r"base = 0 must be below the lowest terrain point"):
        lg.terrain(amplitude=0.0, slab=True, base=0.0)
    with pytest.raises(ValueError, match=r"base: only meaningful with slab=True"):
        lg.terrain(base=-1.0)
    with pytest.raises(ValueError, match=r"seed: the fbm terrain takes a 32-bit seed"):
        lg.terrain("fbm", seed=2**40)
    with pytest.raises(ValueError, match=r"levels: applies to kind='midpoint', not kind='fbm'"):
        lg.terrain("fbm", levels=3)
    with pytest.raises(ValueError, match=r"octaves: applies to kind='fbm', not kind='midpoint'"):
        lg.terrain(octaves=3)
    with pytest.raises(ValueError, match=r"offset: expected 3 numbers"):
        lg.terrain("fbm", offset=[1, 2])


# -------------------------------------------------------------------- Koch --
@pytest.mark.parametrize("n", [0, 1, 3, 5])
def test_koch_snowflake_counts_length_area(n):
    s = lg.koch(n, side=3.0)
    assert s.shape == (3 * 4**n + 1, 2) and s.dtype == np.float64
    np.testing.assert_array_equal(s[0], s[-1])
    seg = np.linalg.norm(np.diff(s, axis=0), axis=1)
    np.testing.assert_allclose(seg, 3.0 / 3**n, rtol=1e-12)
    assert seg.sum() == pytest.approx(9.0 * (4 / 3) ** n, rel=1e-12)
    x, y = s[:, 0], s[:, 1]
    area = 0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1])
    assert area == pytest.approx(math.sqrt(3) / 4 * 9 * (8 / 5 - 3 / 5 * (4 / 9) ** n), rel=1e-12)


def test_koch_curve_generator_and_dimension():
    c = lg.koch(4, snowflake=False, start=[1, 1], end=[4, 1], dims=3)
    assert c.shape == (4**4 + 1, 3)
    np.testing.assert_array_equal(c[0], [1, 1, 0])
    np.testing.assert_array_equal(c[-1], [4, 1, 0])
    assert np.all(c[:, 1] >= 1 - 1e-15)  # spikes on the left of start -> end
    assert lg.similarity_dimension(4, 1 / 3) == pytest.approx(math.log(4) / math.log(3), rel=1e-15)
    assert lg.KOCH_DIMENSION == pytest.approx(1.2618595071429148, rel=1e-16)
    assert lg.similarity_dimension([0.5, 0.25]) == pytest.approx(-math.log2((math.sqrt(5) - 1) / 2), rel=1e-13)
    g = lg.koch_generator()
    assert lg.generator_dimension(g) == pytest.approx(lg.KOCH_DIMENSION, rel=1e-13)
    r = lg.substitute(np.array([[0.0, 0.0], [1.0, 0.0]]), g, 2)
    np.testing.assert_allclose(r, lg.koch(2, snowflake=False), atol=1e-15)


def test_koch_errors():
    with pytest.raises(ValueError, match=r"koch_snowflake: level 13 would give 201326592 segments"):
        lg.koch(13)
    with pytest.raises(ValueError, match=r"level must be >= 0 \(level = -1\)"):
        lg.koch(-1, snowflake=False)
    with pytest.raises(ValueError, match=r"side: applies to snowflake=True"):
        lg.koch(1, snowflake=False, side=2)
    with pytest.raises(ValueError, match=r"start, end: apply to snowflake=False"):
        lg.koch(1, end=[2, 0])
    with pytest.raises(ValueError, match=r"end: expected 2 numbers, got \(3,\)"):
        lg.koch(1, snowflake=False, end=[2, 0, 0])
    with pytest.raises(ValueError, match=r"dims: expected 2 or 3, got 4"):
        lg.koch(1, dims=4)
    with pytest.raises(ValueError, match=r"generator: expected shape \(n, 2\), got \(3, 3\)"):
        lg.substitute(np.zeros((2, 2)), np.zeros((3, 3)), 1)
    with pytest.raises(ValueError, match=r"scale must be in \(0, 1\) \(scale = 2\)"):
        lg.similarity_dimension(4, 2)
    with pytest.raises(ValueError, match=r"scales: expected a 1-D array"):
        lg.similarity_dimension(np.zeros((2, 2)))


# --------------------------------------------------------------- particles --
def fountain(seed=0, **kw):
    args = {"emitter": "disc", "radius": 0.1, "births": 20, "births_variance": 5,
            "direction_variance": 0.3, "speed": 2.0, "speed_variance": 0.5, "size": 0.05,
            "size_variance": 0.02, "color": [0.5, 0.6, 0.9], "color_variance": [0.1, 0.1, 0.1],
            "lifetime": 0.5, "lifetime_variance": 0.2, "gravity": [0, 0, -9.81], "seed": seed}
    args.update(kw)
    return lg.ParticleSystem(**args)


def test_particles_births_and_lifetimes():
    ps = fountain(1, lifetime=100, lifetime_variance=0)
    counts = []
    for _ in range(300):
        before = len(ps)
        ps.step(dt=0.01)
        counts.append(len(ps) - before)
    counts = np.array(counts)
    assert counts.min() >= 15 and counts.max() <= 25
    assert counts.mean() == pytest.approx(20, rel=0.03)
    ps = fountain(2)
    for _ in range(60):
        ps.step(dt=0.02)
        assert np.all(ps.ages < ps.lifetimes)
        assert np.all((ps.lifetimes >= 0.3) & (ps.lifetimes <= 0.7))
        assert np.all((ps.sizes >= 0.03) & (ps.sizes <= 0.07))
        assert np.all((ps.colors >= 0) & (ps.colors <= 1))
    assert ps.died > 0 and ps.born == ps.died + len(ps)
    assert ps.points.shape == ps.velocities.shape == ps.colors.shape == (len(ps), 3)
    assert ps.ids.dtype == np.uint64
    assert "ParticleSystem(emitter='disc', live=" in repr(ps)
    assert repr(ps.particles[0]).startswith("Particle(id=")


def test_particles_replay_and_ballistics():
    a, b, c = fountain(7), fountain(7), fountain(8)
    for ps in (a, b, c):
        ps.step(dt=0.01, n=25)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.velocities, b.velocities)
    np.testing.assert_array_equal(a.sizes, b.sizes)
    assert a.points.shape != c.points.shape or not np.array_equal(a.points, c.points)
    d = a.copy()
    a.step(dt=0.01, n=3)
    d.step(dt=0.01, n=3)
    np.testing.assert_array_equal(a.points, d.points)
    p = lg.ParticleSystem(births=1, position=[0, 0, 1], direction=[1, 0, 2], speed=math.sqrt(5), lifetime=50,
                          gravity=[0, 0, -9.81], accelerations=[[0.0, 0.3, 0.0]])
    p.step(dt=0.25)
    p.step(dt=0.25, n=8)  # the first particle is 2 s old
    t, v0, acc = 2.0, np.array([1.0, 0, 2]), np.array([0, 0.3, -9.81])
    np.testing.assert_allclose(p.points[0], [0, 0, 1] + v0 * t + 0.5 * acc * t * t, atol=1e-12)
    np.testing.assert_allclose(p.velocities[0], v0 + acc * t, atol=1e-12)


def test_particles_ply_frames(tmp_path):
    ps = fountain(3)
    ps.step(dt=0.02, n=10)
    ascii_path, bin_path = tmp_path / "a.ply", tmp_path / "b.ply"
    ps.write_ply(str(ascii_path), binary=False)
    ps.write_ply(str(bin_path))
    text = ascii_path.read_text()
    header, body = text.split("end_header\n")
    assert f"element vertex {len(ps)}" in header
    data = np.loadtxt(body.splitlines(), ndmin=2)
    np.testing.assert_array_equal(data[:, 0:3], ps.points)
    np.testing.assert_array_equal(data[:, 3:6], ps.velocities)
    np.testing.assert_array_equal(data[:, 6:9], np.rint(ps.colors * 255))
    np.testing.assert_array_equal(data[:, 9], ps.sizes)
    np.testing.assert_array_equal(data[:, 10], ps.ages)
    raw = bin_path.read_bytes()
    start = raw.index(b"end_header\n") + len(b"end_header\n")
    dt = np.dtype([("p", "<f8", 3), ("v", "<f8", 3), ("rgb", "u1", 3), ("radius", "<f8"), ("age", "<f8"),
                   ("lifetime", "<f8"), ("id", "<u4")])
    rec = np.frombuffer(raw[start:], dtype=dt)
    np.testing.assert_array_equal(rec["p"], ps.points)
    np.testing.assert_array_equal(rec["lifetime"], ps.lifetimes)
    np.testing.assert_array_equal(rec["id"], ps.ids.astype(np.uint32))
    cloud = trimesh.load(str(bin_path))
    np.testing.assert_allclose(np.asarray(cloud.vertices), ps.points)
    with pytest.raises(OSError, match="ParticleSystem::write_ply"):
        ps.write_ply(str(tmp_path / "missing" / "x.ply"))


def test_particles_metaball_solid_meshes_closed():
    ps = fountain(9, births=6, births_variance=2, size=0.08)
    ps.step(dt=0.03, n=6)
    mesh = lg.mesh(ps.solid(), cell=0.02)
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    assert tm.is_watertight and tm.is_winding_consistent and tm.volume > 0
    report = mesh.check()
    assert report.closed and report.oriented and report.outward
    one = lg.ParticleSystem(births=1, size=0.25)
    one.step()
    v = lg.mesh(one.solid(), cell=0.01).check().volume
    assert v == pytest.approx(4 / 3 * math.pi * 0.25**3, rel=2e-3)


def test_particles_errors():
    with pytest.raises(ValueError, match=r"lifetime_mean - lifetime_variance must be > 0"):
        lg.ParticleSystem(lifetime=1, lifetime_variance=1)
    with pytest.raises(ValueError, match=r"emitter: expected one of 'point', 'sphere', 'box', 'disc', got 'cone'"):
        lg.ParticleSystem(emitter="cone")
    with pytest.raises(ValueError, match=r"direction: expected 3 numbers"):
        lg.ParticleSystem(direction=[0, 1])
    with pytest.raises(ValueError, match=r"accelerations: expected shape \(n, 3\)"):
        lg.ParticleSystem(accelerations=[1, 2, 3])
    with pytest.raises(ValueError, match=r"births_mean must be finite and >= 0 \(births_mean = -1\)"):
        lg.ParticleSystem(births=-1)
    ps = lg.ParticleSystem()
    with pytest.raises(ValueError, match=r"dt must be finite and > 0 \(dt = 0\)"):
        ps.step(dt=0)
    with pytest.raises(ValueError, match=r"there are no live particles"):
        ps.solid()


# --------------------------------------------------------------------- CLI --
GEOM = shutil.which("geom")
needs_geom = pytest.mark.skipif(GEOM is None, reason="the geom tool is not on PATH")


def geom_run(*args):
    return subprocess.run([GEOM, *args], check=False, capture_output=True, text=True, encoding="utf-8", timeout=60)


@needs_geom
def test_cli_terrain_slab_json(tmp_path):
    out = tmp_path / "t.stl"
    r = geom_run("terrain", "-o", str(out), "--levels", "5", "--seed", "3", "--slab", "--base", "-0.5", "--json")
    assert r.returncode == 0, r.stderr
    j = json.loads(r.stdout)
    assert j["closed"] and j["manifold"] and j["oriented"] and j["outward"] and not j["defects"]
    assert j["method"] == "midpoint" and j["parameters"]["levels"] == 5 and j["base"] == -0.5
    tm = trimesh.load(str(out))
    assert tm.is_watertight
    surface = lg.terrain(levels=5, seed=3)
    assert tm.volume == pytest.approx(integral_above(surface, -0.5), rel=1e-5)  # binary STL is float32
    # The same terrain as the Python call.
    expected = lg.terrain(levels=5, seed=3, slab=True, base=-0.5)
    assert j["triangles"] == len(expected.faces)
    r = geom_run("terrain", "-o", str(tmp_path / "f.obj"), "--method", "fbm", "--resolution", "16")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("wrote ") and "fbm terrain" in r.stdout
    assert len(lg.load(str(tmp_path / "f.obj")).faces) == 2 * 16 * 16
    if hasattr(lg, "render"):  # geom has --preview when the renderer is built
        png = tmp_path / "t.png"
        r = geom_run("terrain", "-o", str(tmp_path / "p.stl"), "--levels", "4", "--preview", str(png))
        assert r.returncode == 0, r.stderr
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and (tmp_path / "p.stl").exists()


@needs_geom
def test_cli_terrain_errors(tmp_path):
    out = str(tmp_path / "t.stl")
    r = geom_run("terrain", "-o", out, "--levels", "14")
    assert r.returncode == 1 and "levels = 14 would give 536870912 triangles" in r.stderr
    r = geom_run("terrain", "-o", out, "--method", "fbm", "--levels", "3")
    assert r.returncode == 2 and "--levels applies to --method midpoint" in r.stderr
    for seed in ("-1", "18446744073709551616", "1e23", "x"):
        r = geom_run("terrain", "-o", out, "--seed", seed)
        assert r.returncode == 2 and f"--seed: must be an integer in [0, 2^64 - 1], got '{seed}'" in r.stderr, r.stderr
    r = geom_run("terrain", "-o", out, "--base", "-1")
    assert r.returncode == 2 and "--base needs --slab" in r.stderr
    r = geom_run("terrain", "-o", out, "--slab", "--base", "5")
    assert r.returncode == 1 and "base = 5 must be below the lowest terrain point" in r.stderr
    r = geom_run("terrain", "-o", out, "--roughness", "0")
    assert r.returncode == 1 and "roughness must be in (0, 1] (roughness = 0)" in r.stderr
    r = geom_run("terrain", "-o", out, "--method", "spline")
    assert r.returncode == 2
    assert not (tmp_path / "t.stl").exists()


# ----------------------------------------------------------------- samples --
SAMPLES = Path(__file__).resolve().parents[2] / "samples" / "procedural"


def load_sample(name):
    spec = importlib.util.spec_from_file_location(f"sample_{name}", SAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_sample_terrain_slabs_are_printable(tmp_path):
    slabs = load_sample("terrain").main(tmp_path, levels=4, resolution=24, with_picture=False)
    for name, (mesh, report) in slabs.items():
        assert report.is_valid_solid, name
        tm = trimesh.load(str(tmp_path / f"{name}.stl"))
        assert tm.is_watertight and tm.volume > 0


def test_sample_koch_svg(tmp_path):
    flakes = load_sample("koch").main(str(tmp_path / "k.svg"))
    assert [len(p) - 1 for p in flakes.values()] == [3 * 4**n for n in range(5)]
    assert (tmp_path / "k.svg").read_text().count("<polygon") == 5


def test_sample_steam_frames_and_metaballs(tmp_path):
    ps, _mesh, report = load_sample("steam").main(tmp_path, frames=12, cell=0.01, with_picture=False)
    assert len(list(tmp_path.glob("steam_*.ply"))) == 12
    assert report.closed and report.edge_manifold and report.vertex_manifold and report.oriented
    assert report.outward
    assert np.all(ps.velocities[:, 2] > -1.0)  # buoyancy and drag keep the steam rising or hovering


def test_particle_step_takes_dt_positionally():
    a = lg.ParticleSystem(births=3, seed=2)
    b = lg.ParticleSystem(births=3, seed=2)
    a.step(0.05, 4)
    b.step(dt=0.05, n=4)
    np.testing.assert_array_equal(a.points, b.points)
    assert len(a) == 12
