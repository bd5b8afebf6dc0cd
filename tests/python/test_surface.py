"""Tests of the surface bindings against independent references (scipy, trimesh)."""

import math

import numpy as np
import pytest
import trimesh
from scipy.interpolate import BSpline, NdBSpline

import libgeom as lg


def wavy(nu, nv):
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    return np.stack([i + 0.1 * j, j - 0.05 * i * i, np.sin(0.9 * i) * np.cos(0.7 * j) + 0.1 * i * j], axis=-1).astype(float)


def sphere(r=1.0, c=(0.0, 0.0, 0.0)):
    prof = lg.ellipse(c, [r, 0, 0], r, normal=[0, -1, 0], start_angle=-math.pi / 2, end_angle=math.pi / 2)
    return lg.revolve(prof, c, [0, 0, 1])


def test_matches_scipy_ndbspline():
    G = wavy(8, 6)
    s = lg.BSplineSurface(G, 3, 2)
    ref = NdBSpline((s.knots_u, s.knots_v), G, (3, 2))
    rng = np.random.default_rng(3)
    u, v = rng.random(500), rng.random(500)
    np.testing.assert_allclose(s.evaluate(u, v), ref(np.column_stack([u, v])), atol=1e-13)
    np.testing.assert_allclose(s.evaluate(u, v, parallel=False), ref(np.column_stack([u, v])), atol=1e-13)
    us, vs = np.linspace(0, 1, 31), np.linspace(0, 1, 17)
    grid = s.evaluate_grid(us, vs)
    assert grid.shape == (31, 17, 3)
    U, V = np.meshgrid(us, vs, indexing="ij")
    np.testing.assert_allclose(grid, ref(np.stack([U, V], axis=-1)), atol=1e-13)
    d = s.derivatives(0.3, 0.6, 2)
    assert d.shape == (3, 3, 3)
    np.testing.assert_allclose(d[1, 0], ref([[0.3, 0.6]], nu=(1, 0))[0], atol=1e-11)
    np.testing.assert_allclose(d[0, 2], ref([[0.3, 0.6]], nu=(0, 2))[0], atol=1e-10)
    np.testing.assert_allclose(d[1, 1], ref([[0.3, 0.6]], nu=(1, 1))[0], atol=1e-10)
    assert s.evaluate(0.2, 0.4).shape == (3,)
    assert s.evaluate(U, V).shape == (31, 17, 3)


def test_properties_repr_and_iso_curves():
    G = wavy(5, 4)
    w = np.linspace(0.5, 2, 20).reshape(5, 4)
    s = lg.BSplineSurface(G, 2, 3, weights=w)
    assert s.control_grid.shape == (5, 4, 3)
    assert s.weights.shape == (5, 4)
    assert s.knots_u.shape == (8,) and s.knots_v.shape == (8,)
    assert s.degree_u == 2 and s.degree_v == 3 and s.is_rational
    assert s.domain_u == (0.0, 1.0)
    assert repr(s).startswith("BSplineSurface(degree_u=2, degree_v=3, grid=(5, 4)")
    t = np.linspace(0, 1, 9)
    np.testing.assert_allclose(s.iso_curve_u(0.3).evaluate(t), s.evaluate(t, np.full(9, 0.3)), atol=1e-13)
    np.testing.assert_allclose(s.iso_curve_v(0.7).evaluate(t), s.evaluate(np.full(9, 0.7), t), atol=1e-13)
    b = lg.BezierPatch(G[:4, :3])
    assert repr(b) == "BezierPatch(degree_u=3, degree_v=2, rational=False)"
    assert lg.BezierPatch(G[:3, :3, :2]).control_grid[0, 0, 2] == 0.0


def test_edits_keep_the_surface():
    s = lg.BSplineSurface(wavy(7, 6), 3, 3, weights=np.linspace(0.7, 1.5, 42).reshape(7, 6))
    u, v = np.meshgrid(np.linspace(0, 1, 11), np.linspace(0, 1, 9), indexing="ij")
    ref = s.evaluate(u, v)
    for e in [s.insert_knot_u(0.3, 2), s.insert_knot_v(0.6), s.refine_knots_u([0.1, 0.9]), s.elevate_degree(1, 1), s.clamped()]:
        np.testing.assert_allclose(e.evaluate(u, v), ref, atol=1e-11)
    a, b, c, d = s.subdivide(0.4, 0.5)
    np.testing.assert_allclose(d.evaluate(0.7, 0.8), s.evaluate(0.7, 0.8), atol=1e-12)
    patches = s.to_bezier()
    assert len(patches) == 4 and len(patches[0]) == 3
    bp = lg.BezierPatch(wavy(4, 4))
    q = bp.subdivide(0.5, 0.5)
    np.testing.assert_allclose(q[3].evaluate(0.0, 0.0), bp.evaluate(0.5, 0.5), atol=1e-14)
    np.testing.assert_allclose(bp.evaluate_columns_first(0.3, 0.8), bp.evaluate(0.3, 0.8), atol=1e-14)


def test_sphere_exact_and_curvature():
    s = sphere(2.0, (1.0, 0.0, -1.0))
    u, v = np.meshgrid(np.linspace(0, 1, 51), np.linspace(0, 1, 51), indexing="ij")
    p = s.evaluate(u, v)
    assert np.max(np.abs(np.linalg.norm(p - [1, 0, -1], axis=-1) - 2.0)) < 3e-14
    k = s.curvature(0.3, 0.4)
    assert k["gaussian"] == pytest.approx(0.25, rel=1e-10)
    assert k["mean"] == pytest.approx(-0.5, rel=1e-10)
    n = s.normal(u, v)
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(n * (p - [1, 0, -1]), axis=-1) / 2.0, 1.0, atol=1e-6)


def test_tessellation_does_not_bridge_a_jump():
    # Degree 1 in u with the interior knot 0.5 of multiplicity 2: the first half lies at z = 0, the
    # second at z = 1 (the jump between them is no part of the surface).
    g = np.array([[[0, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 0]], [[1, 0, 1], [1, 1, 1]], [[2, 0, 1], [2, 1, 1]]], float)
    s = lg.BSplineSurface(g, 1, 1, knots_u=[0, 0, 0.5, 0.5, 1, 1])
    m = s.tessellate(1e-3)
    t = trimesh.Trimesh(m.vertices, m.faces, process=False)
    assert t.area == pytest.approx(2.0, abs=1e-12)  # two unit squares, nothing between them
    assert m.check().components == 2
    assert set(np.round(m.vertices[:, 2], 12)) == {0.0, 1.0}
    # In v too (the transposed grid).
    mv = lg.BSplineSurface(np.transpose(g, (1, 0, 2)), 1, 1, knots_v=[0, 0, 0.5, 0.5, 1, 1]).tessellate(1e-3)
    assert trimesh.Trimesh(mv.vertices, mv.faces, process=False).area == pytest.approx(2.0, abs=1e-12)


def test_tessellation_closed_sphere_against_trimesh():
    s = sphere(1.0)
    m = s.tessellate(tolerance=1e-3)
    assert isinstance(m, lg.Mesh)
    rep = m.check()
    assert rep.is_valid_solid and rep.genus == 0
    tm = trimesh.Trimesh(m.vertices, m.faces, process=False)
    assert tm.is_watertight and tm.is_winding_consistent
    assert tm.volume == pytest.approx(4 / 3 * math.pi, rel=3e-3)
    assert tm.volume < 4 / 3 * math.pi
    c = tm.triangles_center
    assert np.max(1.0 - np.linalg.norm(c, axis=1)) <= 1e-3
    assert m.normals.shape == m.vertices.shape and m.uvs.shape == (len(m.vertices), 2)
    u = s.tessellate_uniform(40, 20)
    assert u.check().is_valid_solid
    with pytest.raises(ValueError, match=r"samples_u \* samples_v must be at most 2\^26"):
        s.tessellate_uniform(100000, 100000)  # refused at once, not 5 GB later


def test_torus_and_constructors():
    prof = lg.ellipse([2, 0, 0], [0.5, 0, 0], 0.5, normal=[0, -1, 0])
    t = lg.revolve(prof)
    m = t.tessellate(tolerance=1e-3)
    tm = trimesh.Trimesh(m.vertices, m.faces, process=False)
    assert tm.is_watertight
    assert tm.euler_number == 0
    assert tm.volume == pytest.approx(2 * math.pi**2 * 2 * 0.25, rel=3e-3)
    c0 = lg.BSplineCurve([[0, 0, 0], [1, 1, 0], [2, 0, 0]], 2)
    c1 = lg.BSplineCurve([[0, 0, 1], [2, 0, 1]], 1)
    r = lg.ruled(c0, c1)
    np.testing.assert_allclose(r.evaluate(0.5, 1.0), c1.evaluate(0.5), atol=1e-14)
    e = lg.extrude(lg.circle([0, 0, 0], 1.0), [0, 0, 2])
    assert np.linalg.norm(e.evaluate(0.3, 0.5)[:2]) == pytest.approx(1.0, abs=1e-14)
    sw = lg.sweep(c0, c1)
    np.testing.assert_allclose(sw.evaluate(0.5, 1.0), c0.evaluate(0.5) + [2, 0, 0], atol=1e-14)
    d0 = lg.BSplineCurve([[0, 0, 0], [0, 2, 0]], 1)
    d1 = lg.BSplineCurve([[2, 0, 0], [2, 2, 0]], 1)
    c2 = lg.BSplineCurve([[0, 2, 0], [1, 3, 0], [2, 2, 0]], 2)
    co = lg.coons(c0, c2, d0, d1)
    np.testing.assert_allclose(co.evaluate(0.3, 0.0), c0.evaluate(0.3), atol=1e-13)
    np.testing.assert_allclose(co.evaluate(1.0, 0.6), d1.evaluate(0.6), atol=1e-13)
    G = wavy(6, 5)
    si = lg.interpolate_surface(G, 3, 3)
    np.testing.assert_allclose(si.evaluate(0.0, 0.0), G[0, 0], atol=1e-13)
    np.testing.assert_allclose(si.evaluate(1.0, 1.0), G[-1, -1], atol=1e-13)


def test_closest_point():
    s = sphere(1.0)
    u, v, p, d = s.closest_point([0, 0, 3])
    assert d == pytest.approx(2.0, abs=1e-12)
    np.testing.assert_allclose(p, [0, 0, 1], atol=1e-12)
    u, v, p, d = s.closest_point([2, 2, 1])
    assert d == pytest.approx(3.0 - 1.0, abs=1e-10)


def test_errors():
    with pytest.raises(ValueError, match=r"control_grid: expected shape \(nu, nv, 3\) or \(nu, nv, 2\), got \(4, 3\)"):
        lg.BSplineSurface(np.zeros((4, 3)), 2, 2)
    with pytest.raises(ValueError, match=r"weights: expected shape \(4, 4\), got \(16,\)"):
        lg.BSplineSurface(wavy(4, 4), 2, 2, weights=np.ones(16))
    with pytest.raises(ValueError, match=r"degree_u must be >= 1 \(degree_u=0\)"):
        lg.BSplineSurface(wavy(4, 4), 0, 2)
    with pytest.raises(ValueError, match=r"knots_u: got an empty array; pass None \(the default\) for clamped"):
        lg.BSplineSurface(wavy(4, 4), 2, 2, knots_u=[])
    with pytest.raises(ValueError, match=r"knots_v count must equal points along v \+ degree_v \+ 1 \(expected 7, got 3\)"):
        lg.BSplineSurface(wavy(4, 4), 2, 2, knots_v=[0, 0.5, 1])
    s = lg.BSplineSurface(wavy(4, 4), 2, 2)
    with pytest.raises(ValueError, match=r"u, v: expected equal shapes, got u \(3,\) and v \(2,\)"):
        s.evaluate(np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match=r"v=2 outside the domain \[0, 1\]"):
        s.evaluate(0.5, 2.0)
    with pytest.raises(ValueError, match=r"tessellate: tolerance must be positive and finite \(tolerance=-1\)"):
        s.tessellate(tolerance=-1)
    with pytest.raises(ValueError, match=r"BezierPatch: need at least 2x2 control points"):
        lg.BezierPatch(np.zeros((1, 3, 3)))
    with pytest.raises(ValueError, match=r"revolve: angle must satisfy 0 < angle <= 2\*pi"):
        lg.revolve(lg.BSplineCurve([[1, 0, 0], [1, 0, 1]], 1), angle=7.0)
    with pytest.raises(lg.GeomError, match="pass a tolerance > 0"):
        c = lg.circle([0, 0, 0], 1)
        lg.coons(c, c, c, c)
    with pytest.raises(ValueError, match=r"points: expected shape \(nu, nv, 3\)"):
        lg.interpolate_surface(np.zeros((3, 3)))


def test_sample_figure(tmp_path):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "samples" / "surfaces" / "patch_figure.py"
    spec = importlib.util.spec_from_file_location("patch_figure", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "surfaces.svg"
    p, subs = mod.main(str(out))
    text = out.read_text()
    assert text.startswith("<svg") and text.rstrip().endswith("</svg>")
    assert len(subs) == 4
    # The four sub-patches share the corner S(0.5, 0.5) and reproduce the patch.
    c = p.evaluate(0.5, 0.5)
    for sub, (u, v) in zip(subs, [(1, 1), (0, 1), (1, 0), (0, 0)]):
        np.testing.assert_allclose(sub.evaluate(u, v), c, atol=1e-14)
    np.testing.assert_allclose(subs[3].evaluate(0.5, 0.5), p.evaluate(0.75, 0.75), atol=1e-14)


def test_sweep_rotation_minimizing_pipe_and_twist():
    path = lg.arc([0, 0, 0], 3.0, 0.0, math.pi / 2)
    ring = lg.circle([3, 0, 0], 0.5, [0, 1, 0])
    pipe = lg.sweep(ring, path, frame="rmf", sections=24)
    uu, vv = np.meshgrid(np.linspace(0, 1, 21), np.linspace(0, 1, 41))
    p = pipe.evaluate(uu.ravel(), vv.ravel())
    d = np.hypot(np.hypot(p[:, 0], p[:, 1]) - 3.0, p[:, 2])
    assert np.abs(d - 0.5).max() < 2e-5
    # The translational sweep of the same profile is not a pipe.
    flat = lg.sweep(ring, path)
    q = flat.evaluate(uu.ravel(), vv.ravel())
    assert np.abs(np.hypot(np.hypot(q[:, 0], q[:, 1]) - 3.0, q[:, 2]) - 0.5).max() > 0.1
    twisted = lg.sweep(lg.BSplineCurve([[3, 0, -0.5], [3, 0, 0.5]], 1), path, frame="rmf", twist=math.pi / 2)
    assert twisted.evaluate(0.0, 1.0)[2] == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ValueError, match="frame must be"):
        lg.sweep(ring, path, frame="frenet")
    with pytest.raises(ValueError, match="sections must be"):
        lg.sweep(ring, path, frame="rmf", sections=1)


def test_sweep_automatic_sections_follow_the_twist():
    # An off-axis circle twisted about a straight path: every point stays at its distance from the axis
    # and turns by twist * v; automatic sections grow with the twist (pi/16 apart at most).
    path = lg.BSplineCurve([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]], 3)
    profile = lg.circle([0, 0.5, 0], 0.3, normal=[1, 0, 0])
    uu, vv = np.meshgrid(np.linspace(0, 1, 17), np.linspace(0, 1, 401))
    start = profile.evaluate(uu.ravel())
    r0, a0 = np.hypot(start[:, 1], start[:, 2]), np.arctan2(start[:, 2], start[:, 1])
    for twist in (4 * math.pi, 20 * math.pi):
        s = lg.sweep(profile, path, frame="rmf", twist=twist)
        p = s.evaluate(uu.ravel(), vv.ravel())
        assert np.abs(np.hypot(p[:, 1], p[:, 2]) - r0).max() < 1e-3 * 0.8, twist
        turn = np.angle(np.exp(1j * (np.arctan2(p[:, 2], p[:, 1]) - a0 - twist * vv.ravel())))
        assert np.abs(turn).max() < 2e-3, twist
    with pytest.raises(ValueError, match=r"needs 16001 sections \(pi/16 apart\), more than 10000"):
        lg.sweep(profile, path, frame="rmf", twist=1000 * math.pi)


def test_bezier_patch_grid_closest_point_and_knots():
    g = np.array([[[i, j, 0.3 * ((i - 1.5) ** 2 - (j - 1) ** 2)] for j in range(3)] for i in range(4)], float)
    p = lg.BezierPatch(g)
    us, vs = np.linspace(0, 1, 7), np.linspace(0, 1, 5)
    grid = p.evaluate_grid(us, vs)
    assert grid.shape == (7, 5, 3)
    for a, u in enumerate(us):
        for b, v in enumerate(vs):
            np.testing.assert_allclose(grid[a, b], p.evaluate(u, v), atol=1e-13)
    q = p.evaluate(0.3, 0.6) + 0.05 * p.normal(0.3, 0.6)
    u, v, point, dist = p.closest_point(q)
    assert (u, v) == pytest.approx((0.3, 0.6), abs=1e-7)
    assert dist == pytest.approx(0.05, abs=1e-9)
    np.testing.assert_array_equal(p.knots_u, [0, 0, 0, 0, 1, 1, 1, 1])
    np.testing.assert_array_equal(p.knots_v, [0, 0, 0, 1, 1, 1])
    assert p.to_bezier()[0][0].degree_u == 3


def test_coons_of_rational_arcs_within_tolerance():
    c0 = lg.arc([0, 0, 0], 1.0, 0.0, math.pi / 2)
    c1 = lg.arc([0, 0, 1], 2.0, 0.0, math.pi / 2)
    d0 = lg.BSplineCurve([[1, 0, 0], [2, 0, 1]], 1)
    d1 = lg.BSplineCurve([[0, 1, 0], [0, 2, 1]], 1)
    s = lg.coons(c0, c1, d0, d1, tolerance=1e-8)
    t = np.linspace(0, 1, 201)
    a = s.evaluate(t, np.zeros_like(t))
    b = s.evaluate(t, np.ones_like(t))
    assert np.abs(np.linalg.norm(a[:, :2], axis=1) - 1).max() <= 1e-8
    assert np.abs(np.linalg.norm(b[:, :2], axis=1) - 2).max() <= 1e-8
    m = s.tessellate(tolerance=1e-3)
    assert m.num_faces > 0
