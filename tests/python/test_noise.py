"""Noise in Python: the three call forms, numpy agreement with the compiled
fields, bounds, gradients, hypertexture solids meshing closed."""

import numpy as np
import pytest

import libgeom as lg


def test_noise_forms_agree():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-5, 5, (500, 3))
    for kind in ("gradient", "value"):
        direct = lg.noise(pts, kind=kind, seed=4)
        assert direct.shape == (500,)
        per_coord = lg.noise(pts[:, 0], pts[:, 1], pts[:, 2], kind=kind, seed=4)
        np.testing.assert_array_equal(direct, per_coord)
        field = lg.noise(kind=kind, seed=4)
        assert isinstance(field, lg.Expr)
        np.testing.assert_allclose(field.evaluate(pts), direct, atol=1e-13)
        assert isinstance(lg.noise(0.5, 0.25, 0.125, kind=kind), float)


def test_turbulence_and_fbm_match_their_sums():
    rng = np.random.default_rng(5)
    pts = rng.uniform(-3, 3, (300, 3))
    turb = sum(np.abs(lg.noise(pts * 2.0**k, seed=2)) / 2.0**k for k in range(4))
    np.testing.assert_allclose(lg.turbulence(pts, octaves=4, seed=2), turb, atol=1e-13)
    fb = sum(0.6**k * lg.noise(pts * 1.9**k, kind="value") for k in range(3))
    np.testing.assert_allclose(lg.fbm(pts, octaves=3, lacunarity=1.9, gain=0.6, kind="value"), fb, atol=1e-13)
    e = lg.turbulence(lg.x * 2, lg.y, lg.z, octaves=4, seed=2)
    q = pts * np.array([2.0, 1.0, 1.0])
    np.testing.assert_allclose(e.evaluate(pts), lg.turbulence(q, octaves=4, seed=2), atol=1e-13)


def test_bounds_period_and_determinism():
    rng = np.random.default_rng(7)
    pts = rng.uniform(-100, 100, (50000, 3))
    g = lg.noise(pts)
    v = lg.noise(pts, kind="value")
    assert np.abs(g).max() <= lg.PERLIN_BOUND
    assert np.abs(v).max() <= 1.0
    np.testing.assert_allclose(lg.noise(pts + [lg.NOISE_PERIOD, 0, 0]), g, atol=1e-11)
    np.testing.assert_array_equal(lg.noise(pts), g)
    assert np.mean(lg.noise(pts, seed=1) != g) > 0.99


def test_interval_encloses_samples():
    f = lg.fbm(lg.x, lg.y, lg.z, octaves=3)
    rng = np.random.default_rng(9)
    for size in (0.05, 0.5, 3.0):
        lo = rng.uniform(-10, 10, 3)
        hi = lo + size
        a, b = f.interval(lo, hi)
        vals = f.evaluate(rng.uniform(lo, hi, (2000, 3)))
        assert a <= vals.min() and vals.max() <= b


def test_gradient_matches_differences():
    rng = np.random.default_rng(11)
    pts = rng.uniform(-4, 4, (200, 3))
    vals, grads = lg.noise_gradient(pts, seed=3)
    np.testing.assert_array_equal(vals, lg.noise(pts, seed=3))
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        fd = (lg.noise(pts + e, seed=3) - lg.noise(pts - e, seed=3)) / (2 * h)
        np.testing.assert_allclose(grads[:, k], fd, atol=1e-6)
    # The Expr gradient (automatic differentiation) agrees.
    np.testing.assert_allclose(lg.noise(seed=3).gradient(pts), grads, atol=1e-12)


def test_rock_hypertexture_meshes_closed():
    rock = lg.solid(lg.sphere(1).field + 0.15 * lg.turbulence(lg.x * 2, lg.y * 2, lg.z * 2, octaves=3))
    mesh = lg.mesh(rock, cell=0.04, bounds=([-1.1] * 3, [1.1] * 3))
    report = mesh.check()
    assert report.is_valid_solid, report.summary
    # Carving only removes material: inside the unit sphere, outside r = 1 − 0.15·2B.
    assert report.volume < 4 / 3 * np.pi
    r = np.linalg.norm(mesh.vertices, axis=1)
    assert r.max() <= 1.0 + 0.04 and r.min() >= 1.0 - 0.15 * 2 * lg.PERLIN_BOUND - 0.04


def test_soft_sphere_threshold_and_displace():
    d = lg.soft_sphere((0, 0, 0), inner=0.5, outer=1.5)
    np.testing.assert_allclose(d.evaluate(np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]])), [1, 0.5, 0])
    s = lg.threshold(d, 0.5, bounds=([-2] * 3, [2] * 3))
    m = lg.mesh(s, cell=0.05)
    assert m.check().is_valid_solid
    assert m.check().volume == pytest.approx(4 / 3 * np.pi, rel=0.01)  # surface at r = 1
    grown = lg.sphere(1).displace(-0.2 * lg.turbulence(octaves=2))
    lo, hi, bounded = grown.bounds()
    assert bounded and hi[0] >= 1.0


def test_noise_errors():
    with pytest.raises(ValueError, match="kind must be"):
        lg.noise(np.zeros((2, 3)), kind="simplex")
    with pytest.raises(ValueError, match="octaves must be in"):
        lg.turbulence(np.zeros((2, 3)), octaves=0)
    with pytest.raises(ValueError, match="gain must be in"):
        lg.fbm(lg.x, lg.y, lg.z, gain=1.5)
    with pytest.raises(ValueError, match=r"expected shape \(n, 3\)"):
        lg.noise(np.zeros((2, 2)))
    with pytest.raises(TypeError, match="three coordinates"):
        lg.noise(1.0, 2.0)


def test_rock_sample_meshes_two_closed_manifolds(tmp_path):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "samples" / "procedural" / "rock.py"
    spec = importlib.util.spec_from_file_location("rock_sample", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    r = mod.main(tmp_path, cell=0.05, render=False)
    for name in ("rock", "boulder"):
        mesh, report = r[name]
        assert report.is_valid_solid and report.components == 1, (name, report.summary())
        assert (tmp_path / f"{name}.stl").is_file()
    # The rock lies inside its unit-sphere body scaled by (1.3, 1, 0.75).
    v = r["rock"][0].vertices / [1.3, 1.0, 0.75]
    assert np.linalg.norm(v, axis=1).max() <= 1.0 + 0.05 / 0.75
