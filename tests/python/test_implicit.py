"""Tests of the implicit module from Python: Expr arithmetic, field
functions, Solid builders, transforms, CSG, queries and the Tape, checked
against numpy formulas, scipy and closed forms."""

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

import libgeom as lg

RNG = np.random.default_rng(20261213)


def pts(n=500, lo=-2.5, hi=2.5):
    return RNG.uniform(lo, hi, (n, 3))


def box_sdf(p, half):
    q = np.abs(p) - half
    return np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)


# ------------------------------------------------------------------ Expr ---


def test_expr_operators_with_numbers_on_either_side():
    x, y, z = lg.x, lg.y, lg.z
    f = (
        (2 * x + y * 3 - 1) / (1.5 + z**2)
        - (4 - x) / 2
        + (-y)
        + abs(z)
        + 2**x
        + x**3
        - 1 / (2 + y**2)
    )
    p = pts()
    X, Y, Z = p.T
    ref = (
        (2 * X + Y * 3 - 1) / (1.5 + Z**2)
        - (4 - X) / 2
        - Y
        + np.abs(Z)
        + 2**X
        + X**3
        - 1 / (2 + Y**2)
    )
    np.testing.assert_allclose(f.evaluate(p), ref, rtol=1e-13, atol=1e-13)
    # numpy scalars on the left defer to Expr.
    g = np.float64(2.0) * x + np.int64(1)
    assert isinstance(g, lg.Expr)
    np.testing.assert_allclose(g.evaluate(p), 2 * X + 1, rtol=1e-15)
    assert isinstance(+x, lg.Expr)
    assert (x + 0).op == "x"
    assert lg.Expr(2.5).is_constant and lg.Expr(2.5).value == 2.5


def test_expr_has_no_truth_value_and_rejects_non_numbers():
    with pytest.raises(TypeError, match="Expr has no truth value"):
        bool(lg.x)
    with pytest.raises(TypeError, match="Expr has no truth value"):
        if lg.x - 1:
            pass
    with pytest.raises(TypeError):
        lg.x + "a"
    with pytest.raises(TypeError, match="the exponent must be a number"):
        lg.x**lg.y
    with pytest.raises(ValueError, match="the base must be positive, got -2"):
        (-2) ** lg.x


def test_expr_repr_and_str():
    f = lg.sqrt(lg.x**2 + lg.y**2) - 1
    assert str(f) == "(sqrt((square(x) + square(y))) - 1)"
    assert repr(f) == "Expr((sqrt((square(x) + square(y))) - 1))"
    assert str(lg.x - 0.1) == "(x - 0.1)"  # shortest round-trip form, not 0.10000000000000001
    assert str(lg.x * (1 / 3)) == f"(x*{1 / 3!r})"
    deep = lg.x
    for _ in range(100):
        deep = deep + lg.y
    assert repr(deep).endswith("...)")
    assert f.node_count == 8  # x, y, 2 squares, add, sqrt, 1, sub
    assert f.op == "sub"


def test_field_functions_on_exprs_match_numpy():
    x, y, z = lg.x, lg.y, lg.z
    p = pts()
    X, Y, Z = p.T
    cases = [
        (lg.min(x, y), np.minimum(X, Y)),
        (lg.min(x, y, z, 0.5), np.minimum.reduce([X, Y, Z, np.full_like(X, 0.5)])),
        (lg.max(x, y), np.maximum(X, Y)),
        (lg.max(1.0, x, y), np.maximum.reduce([np.ones_like(X), X, Y])),
        (lg.abs(x), np.abs(X)),
        (lg.sqrt(x), np.sqrt(np.maximum(X, 0))),
        (lg.sin(x * y), np.sin(X * Y)),
        (lg.cos(z), np.cos(Z)),
        (lg.exp(x), np.exp(X)),
        (lg.log(1 + x**2), np.log(1 + X**2)),
        (lg.atan2(y, x), np.arctan2(Y, X)),
        (lg.clamp(x, -0.5, 1.0), np.clip(X, -0.5, 1.0)),
        (lg.square(x + y), (X + Y) ** 2),
        (lg.pow(lg.abs(x), 1.5), np.abs(X) ** 1.5),
        (lg.pow(x, 3), X**3),
        (lg.select(x - y, z, -z), np.where(X - Y < 0, Z, -Z)),
        (lg.min(x, 2.0), np.minimum(X, 2.0)),
        (lg.atan2(1.0, x), np.arctan2(1.0, X)),
    ]
    for e, ref in cases:
        assert isinstance(e, lg.Expr)
        np.testing.assert_allclose(e.evaluate(p), ref, rtol=1e-13, atol=1e-14, err_msg=str(e))


def test_field_functions_fall_back_to_numpy_with_the_same_semantics():
    a = np.array([-4.0, 0.0, 2.25, 9.0])
    np.testing.assert_array_equal(lg.sqrt(a), [0, 0, 1.5, 3])
    assert lg.log(0.0) == -math.inf and lg.log(-1.0) == -math.inf
    np.testing.assert_array_equal(lg.min(a, 1.0), np.minimum(a, 1.0))
    assert lg.max(1, 5, 3) == 5 and lg.min(4, 2, 3) == 2
    assert lg.abs(-3) == 3
    np.testing.assert_array_equal(lg.pow(a, 0.5), np.sqrt(np.maximum(a, 0)))
    np.testing.assert_array_equal(lg.pow(a, 2), a**2)
    np.testing.assert_array_equal(lg.clamp(a, 0, 3), np.clip(a, 0, 3))
    np.testing.assert_array_equal(lg.select(a, 1.0, 2.0), np.where(a < 0, 1.0, 2.0))
    assert lg.atan2(1.0, 1.0) == pytest.approx(math.pi / 4)
    assert (
        lg.square(3.0) == 9.0 and lg.exp(0.0) == 1.0 and lg.sin(0.0) == 0.0 and lg.cos(0.0) == 1.0
    )
    with pytest.raises(ValueError, match="clamp: needs lo <= hi"):
        lg.clamp(a, 2, 1)
    with pytest.raises(ValueError, match="clamp: needs lo <= hi, got lo=2"):
        lg.clamp(lg.x, 2, 1)

    # A user function runs on numbers and on fields with the same results.
    def f(x, y):
        return lg.sqrt(x * x + y * y) - lg.min(x, 0.3)

    p = pts(200)
    np.testing.assert_allclose(f(lg.x, lg.y).evaluate(p), f(p[:, 0], p[:, 1]), rtol=1e-14)


def test_evaluate_gradient_interval_and_shapes():
    f = lg.x**2 + 3 * lg.y * lg.z - lg.sin(lg.z)
    p = pts(3000)
    X, Y, Z = p.T
    v = f.evaluate(p)
    assert v.shape == (3000,) and v.dtype == np.float64
    np.testing.assert_array_equal(v, f.evaluate(p, threads=1))
    np.testing.assert_array_equal(v, f.evaluate(p, threads=2))
    g = f.gradient(p)
    assert g.shape == (3000, 3)
    np.testing.assert_allclose(
        g, np.stack([2 * X, 3 * Z, 3 * Y - np.cos(Z)], axis=1), rtol=1e-13, atol=1e-13
    )
    # Inputs are converted: lists, float32, non-contiguous views.
    np.testing.assert_array_equal(f.evaluate(p[:5].tolist()), v[:5])
    np.testing.assert_allclose(
        f.evaluate(p.astype(np.float32)), f.evaluate(p.astype(np.float32).astype(float))
    )
    wide = np.zeros((3000, 6))
    wide[:, ::2] = p
    np.testing.assert_array_equal(f.evaluate(wide[:, ::2]), v)
    assert f.evaluate(np.zeros((0, 3))).shape == (0,)
    lo, hi = f.interval([0, -1, 0.5], [1, 1, 1])
    q = RNG.uniform([0, -1, 0.5], [1, 1, 1], (2000, 3))
    vals = f.evaluate(q)
    assert lo <= vals.min() and vals.max() <= hi
    for bad in (np.zeros(3), np.zeros((4, 2)), np.zeros((2, 3, 1))):
        with pytest.raises(ValueError, match=r"points: expected shape \(n, 3\), got"):
            f.evaluate(bad)
    # NaN or infinite points are refused (a sphere's field read -1 at (nan, 0, 0): inside).
    ball = lg.sphere(1)
    for call in (ball.evaluate, ball.gradient, ball.contains, f.evaluate, f.gradient):
        with pytest.raises(ValueError, match=r"points: coordinates must be finite \(row 2: 0, inf, 0\)"):
            call([[0, 0, 0], [1, 1, 1], [0, np.inf, 0]])
    with pytest.raises(ValueError, match=r"points: coordinates must be finite \(row 0: nan, 0, 0\)"):
        ball.contains([[np.nan, 0, 0]])
    with pytest.raises(ValueError, match=r"points: expected shape \(n, 3\), got \(4, 2\)"):
        f.gradient(np.zeros((4, 2)))
    with pytest.raises(
        ValueError, match="interval: needs lo <= hi on every axis, got lo\\[1\\]=2 > hi\\[1\\]=1"
    ):
        f.interval([0, 2, 0], [1, 1, 1])
    with pytest.raises(ValueError, match="lo: expected 3 numbers"):
        f.interval([0, 0], [1, 1, 1])
    with pytest.raises(ValueError, match="evaluate_parallel: threads must be >= 0, got -1"):
        f.evaluate(p, threads=-1)


def test_remap_substitutes_coordinates():
    f = lg.x**2 + lg.y
    g = f.remap(lg.x - 1, 2 * lg.y, 0)
    p = pts(50)
    np.testing.assert_allclose(g.evaluate(p), (p[:, 0] - 1) ** 2 + 2 * p[:, 1], rtol=1e-14)


# ---------------------------------------------------------------- Solids ---


def test_primitives_match_numpy_formulas():
    p = pts(800)
    X, Y, Z = p.T
    rho = np.hypot(X, Y)
    w = 2 * math.pi / 1.7
    sx, sy, sz, cx, cy, cz = (
        np.sin(w * X),
        np.sin(w * Y),
        np.sin(w * Z),
        np.cos(w * X),
        np.cos(w * Y),
        np.cos(w * Z),
    )
    m = np.array([[1.0, 0.2, 0.0], [0.2, 2.0, 0.1], [0.0, 0.1, -1.0]])
    cases = {
        "sphere": (
            lg.sphere(1.2, center=(0.1, 0.2, -0.3)),
            np.linalg.norm(p - [0.1, 0.2, -0.3], axis=1) - 1.2,
        ),
        "box": (lg.box([2, 1, 3]), box_sdf(p, [1, 0.5, 1.5])),
        "cube": (lg.box(2, center=[1, 0, 0]), box_sdf(p - [1, 0, 0], [1, 1, 1])),
        "rounded_box": (lg.rounded_box([2, 1, 3], 0.2), box_sdf(p, [0.8, 0.3, 1.3]) - 0.2),
        "cylinder": (lg.cylinder(0.7), rho - 0.7),
        "capped": (lg.cylinder(0.7, 2.0), None),
        "cone": (lg.cone(half_angle=0.4), rho * math.cos(0.4) - np.abs(Z) * math.sin(0.4)),
        "capped_cone": (lg.cone(1.0, 2.0), np.maximum((2 * rho + (Z - 2)) / math.sqrt(5), -Z)),
        "torus": (lg.torus(1.2, 0.4), np.hypot(rho - 1.2, Z) - 0.4),
        "ellipsoid": (lg.ellipsoid([2, 1, 0.5]), (X / 2) ** 2 + Y**2 + (Z / 0.5) ** 2 - 1),
        "superellipsoid": (
            lg.superellipsoid([1, 2, 0.5], 3.0),
            np.abs(X) ** 3 + np.abs(Y / 2) ** 3 + np.abs(Z / 0.5) ** 3 - 1,
        ),
        "superquadric": (
            lg.superquadric([1, 2, 0.5], 0.5, 1.5),
            (np.abs(X) ** (2 / 1.5) + np.abs(Y / 2) ** (2 / 1.5)) ** 3 + np.abs(Z / 0.5) ** 4 - 1,
        ),
        "quadric": (
            lg.quadric(m, b=[0.1, 0, -0.2], d=-0.5),
            np.einsum("ni,ij,nj->n", p, m, p) + 0.1 * X - 0.2 * Z - 0.5,
        ),
        "plane": (lg.plane([0, 3, 4], -5), (3 * Y + 4 * Z - 5) / 5),
        "half_space": (lg.half_space([1, 0, 0]), X),
        "gyroid": (lg.gyroid(1.7, 0.2), np.abs(sx * cy + sy * cz + sz * cx) - 0.2),
        "gyroid_network": (lg.tpms("gyroid", 1.7), sx * cy + sy * cz + sz * cx),
        "schwarz_p": (lg.tpms("schwarz_p", 1.7, 0.1), np.abs(cx + cy + cz) - 0.1),
        "diamond": (
            lg.tpms("diamond", 1.7),
            sx * sy * sz + sx * cy * cz + cx * sy * cz + cx * cy * sz,
        ),
    }
    a, b = np.minimum(rho - 0.7, 0) * 0, None
    d1, d2 = rho - 0.7, np.abs(Z) - 1.0
    cases["capped"] = (
        cases["capped"][0],
        np.minimum(np.maximum(d1, d2), 0) + np.hypot(np.maximum(d1, 0), np.maximum(d2, 0)),
    )
    del a, b
    for name, (s, ref) in cases.items():
        assert isinstance(s, lg.Solid), name
        np.testing.assert_allclose(s.evaluate(p), ref, rtol=1e-11, atol=1e-12, err_msg=name)
    # The ellipsoid's distance-like variant keeps the zero set.
    e = lg.ellipsoid([2, 1, 0.5], distance=True)
    on = np.array([[2, 0, 0], [0, 1, 0], [0, 0, 0.5], [2 / math.sqrt(2), 1 / math.sqrt(2), 0]])
    np.testing.assert_allclose(e.evaluate(on), 0, atol=1e-15)
    assert e.contains([[0, 0, 0]])[0]


def test_exact_distances_against_scipy_nearest_surface_samples():
    # Dense surface samples; the nearest sample (cKDTree) overestimates the
    # distance by at most the sample spacing.
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 600), np.linspace(0, 2 * np.pi, 300))
    R, r = 1.0, 0.3
    torus_pts = np.stack(
        [(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u), r * np.sin(v)], -1
    ).reshape(-1, 3)
    th, ph = np.meshgrid(np.linspace(0, np.pi, 300), np.linspace(0, 2 * np.pi, 600))
    sphere_pts = 0.9 * np.stack(
        [np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1
    ).reshape(-1, 3)
    for solid, surface, spacing in (
        (lg.torus(R, r), torus_pts, 0.012),
        (lg.sphere(0.9), sphere_pts, 0.01),
    ):
        q = pts(400, -1.6, 1.6)
        d, _ = cKDTree(surface).query(q)
        f = solid.evaluate(q)
        assert np.all(np.abs(f) <= d + 1e-12)
        assert np.all(np.abs(f) >= d - spacing)


def test_blobby_from_dicts_and_tuples():
    sk_dict = [
        {"point": [-0.6, 0, 0], "radius": 1.0},
        {"segment": [[0, -1, 0], [0, 1, 0]], "radius": 0.5, "weight": 0.8},
        {"triangle": [[0, 0, 1], [1, 0, 1], [0, 1, 1]], "radius": 0.4},
    ]
    sk_tuple = [
        ("point", [-0.6, 0, 0], 1.0),
        ("segment", [0, -1, 0], [0, 1, 0], 0.5, 0.8),
        ("triangle", [0, 0, 1], [1, 0, 1], [0, 1, 1], 0.4),
    ]
    p = pts(500, -1.5, 1.5)
    a = lg.blobby(sk_dict, iso=0.3)
    b = lg.blobby(sk_tuple, falloff="wyvill", iso=0.3)
    np.testing.assert_array_equal(a.evaluate(p), b.evaluate(p))
    # The point skeleton alone: iso − F(r) with Wyvill's polynomial.
    single = lg.blobby([("point", [0, 0, 0], 2.0)], iso=0.25)
    s = np.minimum(np.sum(p**2, axis=1) / 4, 1)
    F = -4 / 9 * s**3 + 17 / 9 * s**2 - 22 / 9 * s + 1
    np.testing.assert_allclose(single.evaluate(p), 0.25 - F, atol=1e-14)
    blinn = lg.blobby([("point", [0, 0, 0], 2.0, 1.5)], falloff="blinn", iso=0.25, blobbiness=2.0)
    np.testing.assert_allclose(
        blinn.evaluate(p), 0.25 - 1.5 * np.exp(-2.0 * np.sum(p**2, axis=1) / 4), atol=1e-14
    )
    t = np.linalg.norm(p, axis=1) / 2
    meta = np.where(t <= 1 / 3, 1 - 3 * t**2, np.where(t <= 1, 1.5 * (1 - t) ** 2, 0))
    mb = lg.blobby([("point", [0, 0, 0], 2.0)], falloff="metaball", iso=0.25)
    np.testing.assert_allclose(mb.evaluate(p), 0.25 - meta, atol=1e-14)
    # Sphere of a single Wyvill point: F(r) = iso at a known radius.
    vol = single.volume(tolerance=1e-4)
    from scipy.optimize import brentq

    r0 = brentq(
        lambda r: (
            -4 / 9 * (r * r / 4) ** 3 + 17 / 9 * (r * r / 4) ** 2 - 22 / 9 * (r * r / 4) + 1 - 0.25
        ),
        0,
        2,
    )
    assert vol == pytest.approx(4 / 3 * math.pi * r0**3, rel=1e-3)
    with pytest.raises(
        ValueError, match="blobby: falloff must be 'wyvill', 'blinn' or 'metaball', got 'soft'"
    ):
        lg.blobby(sk_tuple, falloff="soft")
    with pytest.raises(ValueError, match=r"blobby: skeletons\[0\]: needs a 'radius'"):
        lg.blobby([{"point": [0, 0, 0]}])
    with pytest.raises(ValueError, match=r"blobby: skeletons\[0\]: needs one of the keys"):
        lg.blobby([{"center": [0, 0, 0], "radius": 1}])
    with pytest.raises(ValueError, match=r"blobby: skeletons\[1\]: kind must be"):
        lg.blobby([("point", [0, 0, 0], 1.0), ("blob", [0, 0, 0], 1.0)])
    with pytest.raises(
        ValueError,
        match=r"blobby: skeletons\[0\]: a segment takes 2 points, a radius and an optional "
        r"weight, got 2 values",
    ):
        lg.blobby([("segment", [0, 0, 0], 1.0)])
    with pytest.raises(
        ValueError, match=r"blobby: skeletons\[0\].segment: expected shape \(2, 3\), got \(3, 3\)"
    ):
        lg.blobby([{"segment": np.zeros((3, 3)), "radius": 1}])
    with pytest.raises(
        ValueError, match="blobby: skeleton 0: radius must be a positive number, got -1"
    ):
        lg.blobby([("point", [0, 0, 0], -1.0)])
    with pytest.raises(ValueError, match="blobby: needs at least one skeleton"):
        lg.blobby([])
    with pytest.raises(
        ValueError, match=r"blobby: skeletons\[0\]: expected a dict or a tuple, got int"
    ):
        lg.blobby([3])


def test_transforms_against_scipy_rotations():
    b = lg.box([2, 1, 0.5])
    half = np.array([1, 0.5, 0.25])
    p = pts(600)
    np.testing.assert_allclose(
        b.translate([1, 2, 3]).evaluate(p), box_sdf(p - [1, 2, 3], half), atol=1e-13
    )
    axis, angle = np.array([1.0, -2.0, 0.5]), 0.7
    rot = Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle)
    np.testing.assert_allclose(
        b.rotate(axis, angle).evaluate(p), box_sdf(rot.inv().apply(p), half), atol=1e-12
    )
    q = Rotation.from_euler("xyz", [0.3, -0.5, 1.1])  # scipy: lower case = extrinsic
    np.testing.assert_allclose(
        b.rotate_euler([0.3, -0.5, 1.1]).evaluate(p), box_sdf(q.inv().apply(p), half), atol=1e-12
    )
    xyzw = rot.as_quat()
    wxyz = 2.0 * np.array([xyzw[3], xyzw[0], xyzw[1], xyzw[2]])  # normalized by rotate
    np.testing.assert_allclose(
        b.rotate_quaternion(wxyz).evaluate(p), box_sdf(rot.inv().apply(p), half), atol=1e-12
    )
    np.testing.assert_allclose(b.scale(2.5).evaluate(p), 2.5 * box_sdf(p / 2.5, half), atol=1e-12)
    np.testing.assert_allclose(b.scale([2.5]).evaluate(p), 2.5 * box_sdf(p / 2.5, half), atol=1e-12)
    s = np.array([2.0, 1.0, 0.5])
    np.testing.assert_allclose(b.scale(s).evaluate(p), 0.5 * box_sdf(p / s, half), atol=1e-12)
    np.testing.assert_allclose(
        lg.sphere(1, center=[1, 0, 0]).mirror([1, 0, 0]).evaluate(p),
        np.linalg.norm(p + [1, 0, 0], axis=1) - 1,
        atol=1e-13,
    )
    np.testing.assert_allclose(
        lg.sphere(1).mirror([0, 0, 2], d=2).evaluate(p),
        np.linalg.norm(p - [0, 0, 2], axis=1) - 1,
        atol=1e-13,
    )
    m = np.array([[2.0, 0.5, 0, 1], [0, 1, 0, -1], [0, 0, 1, 0.5], [0, 0, 0, 1]])
    hp = np.c_[p, np.ones(len(p))]
    local = (np.linalg.inv(m) @ hp.T).T[:, :3]
    np.testing.assert_allclose(b.transform(m).evaluate(p), box_sdf(local, half), atol=1e-12)
    np.testing.assert_allclose(
        lg.sphere(1).offset(0.25).evaluate(p), np.linalg.norm(p, axis=1) - 1.25, atol=1e-14
    )
    np.testing.assert_allclose(
        lg.sphere(1).shell(0.2).evaluate(p), np.abs(np.linalg.norm(p, axis=1) - 1) - 0.1, atol=1e-14
    )
    with pytest.raises(ValueError, match=r"matrix: expected shape \(4, 4\), got \(3, 3\)"):
        b.transform(np.eye(3))
    with pytest.raises(ValueError, match="Solid::transform: the last row must be"):
        b.transform(np.ones((4, 4)))
    with pytest.raises(ValueError, match="quaternion: expected 4 numbers"):
        b.rotate_quaternion([1, 0, 0])
    with pytest.raises(ValueError, match="Solid::rotate: the axis must not be zero"):
        b.rotate([0, 0, 0], 1.0)
    with pytest.raises(ValueError, match="Solid::scale: the factors must be positive"):
        b.scale([1, -1, 1])
    with pytest.raises(ValueError, match="factor: expected 3 numbers"):
        b.scale([1, 2])
    with pytest.raises(ValueError, match="offset: expected 3 numbers"):
        b.translate([1, 2])


def test_csg_operators_truth_tables_and_de_morgan():
    A = lg.sphere(1.0, center=[-0.5, 0, 0])
    B = lg.sphere(1.0, center=[0.5, 0, 0])
    labelled = np.array([[-1.2, 0, 0], [1.2, 0, 0], [0, 0, 0], [0, 2, 0]])
    ina, inb = np.array([1, 0, 1, 0], bool), np.array([0, 1, 1, 0], bool)
    np.testing.assert_array_equal((A | B).contains(labelled), ina | inb)
    np.testing.assert_array_equal((A & B).contains(labelled), ina & inb)
    np.testing.assert_array_equal((A - B).contains(labelled), ina & ~inb)
    np.testing.assert_array_equal((~A).contains(labelled), ~ina)
    np.testing.assert_array_equal(lg.union(A, B).contains(labelled), ina | inb)
    np.testing.assert_array_equal(lg.union([A, B]).contains(labelled), ina | inb)
    np.testing.assert_array_equal(lg.intersection(A, B).contains(labelled), ina & inb)
    np.testing.assert_array_equal(lg.difference(A, B).contains(labelled), ina & ~inb)
    np.testing.assert_array_equal(lg.complement(A).contains(labelled), ~ina)
    p = pts(2000)
    np.testing.assert_array_equal((~(A | B)).evaluate(p), (~A & ~B).evaluate(p))
    np.testing.assert_array_equal((~(A & B)).evaluate(p), (~A | ~B).evaluate(p))
    np.testing.assert_array_equal((A - B).evaluate(p), (A & ~B).evaluate(p))
    fa, fb = A.evaluate(p), B.evaluate(p)
    np.testing.assert_array_equal((A | B).evaluate(p), np.minimum(fa, fb))
    np.testing.assert_array_equal((A & B).evaluate(p), np.maximum(fa, fb))
    r = 0.3
    h = np.clip(0.5 + (fb - fa) / (2 * r), 0, 1)
    smin = fb + (fa - fb) * h - r * h * (1 - h)
    np.testing.assert_allclose(lg.smooth_union(A, B, r).evaluate(p), smin, atol=1e-14)
    assert np.all(lg.smooth_intersection(A, B, r).evaluate(p) >= np.maximum(fa, fb) - 1e-14)
    assert np.all(lg.smooth_difference(A, B, r).evaluate(p) >= np.maximum(fa, -fb) - 1e-14)
    with pytest.raises(TypeError, match="Solid has no truth value"):
        bool(A)
    with pytest.raises(TypeError, match="Solid has no truth value"):
        A and B  # noqa: B018
    with pytest.raises(TypeError):
        A | 1
    with pytest.raises(TypeError, match="union: argument 1 is not a Solid but float"):
        lg.union(A, 1.0)
    with pytest.raises(ValueError, match="intersection: needs at least one solid"):
        lg.intersection()
    with pytest.raises(
        ValueError, match="smooth_union: the blend radius must be a positive number, got 0"
    ):
        lg.smooth_union(A, B, 0)


def test_arrays_and_solid_from_expr():
    la = lg.linear_array(lg.sphere(0.2), 4, step=[1, 0, 0])
    centers = np.array([[i, 0, 0] for i in range(4)], float)
    np.testing.assert_allclose(la.evaluate(centers), -0.2, atol=1e-15)
    pa = lg.polar_array(lg.sphere(0.2, center=[1, 0, 0]), 6)
    ang = np.arange(6) * np.pi / 3
    np.testing.assert_allclose(
        pa.evaluate(np.c_[np.cos(ang), np.sin(ang), 0 * ang]), -0.2, atol=1e-12
    )
    s = lg.solid(lg.sqrt(lg.x**2 + lg.y**2) - 1)
    assert s.contains([[0.5, 0, 7], [1.5, 0, 0]]).tolist() == [True, False]
    assert isinstance(lg.Solid(lg.x - 1).field, lg.Expr)
    assert repr(lg.sphere(1)).startswith("Solid((sqrt(")
    assert "hint [-1, -1, -1] .. [1, 1, 1]" in repr(lg.sphere(1))
    lo, _hi = lg.sphere(1, center=[1, 0, 0]).bounds_hint
    np.testing.assert_array_equal(lo, [0, -1, -1])
    with pytest.raises(TypeError, match="solid: expected an Expr or a number, got str"):
        lg.solid("x")


def test_builder_errors_are_value_errors_naming_the_condition():
    with pytest.raises(ValueError, match="sphere: radius must be a positive number, got -1"):
        lg.sphere(-1)
    with pytest.raises(ValueError, match="center: expected 3 numbers"):
        lg.sphere(1, center=[0, 0])
    with pytest.raises(ValueError, match="box: size must be positive"):
        lg.box([1, 0, 1])
    with pytest.raises(
        ValueError, match="torus: the minor radius must be smaller than the major radius"
    ):
        lg.torus(1, 2)
    with pytest.raises(ValueError, match="cone: give either half_angle"):
        lg.cone(1, 2, half_angle=0.3)
    with pytest.raises(ValueError, match="cone: needs radius and height"):
        lg.cone(1)
    with pytest.raises(
        ValueError, match="tpms: kind must be 'gyroid', 'schwarz_p' or 'diamond', got 'lidinoid'"
    ):
        lg.tpms("lidinoid", 1.0)
    with pytest.raises(ValueError, match=r"m: expected shape \(3, 3\), got \(2, 2\)"):
        lg.quadric(np.eye(2))
    with pytest.raises(ValueError, match=r"polar_array: count must be in \[1, 100000\], got 10000000"):
        lg.polar_array(lg.sphere(1), 10**7, [0, 0, 1])
    with pytest.raises(ValueError, match=r"linear_array: count must be in \[1, 100000\], got 0"):
        lg.linear_array(lg.sphere(1), 0, [1, 0, 0])


# --------------------------------------------------------------- queries ---


def test_ray_hit_against_analytic_sphere():
    s = lg.sphere(1.0, center=[0.5, 0, 0])
    n = 300
    o = RNG.uniform(-4, 4, (n, 3)) + [0, 0, 6]
    target = [0.5, 0, 0] + RNG.uniform(-0.5, 0.5, (n, 3))
    d = target - o
    oc = o - [0.5, 0, 0]
    A, B, C = np.sum(d * d, 1), 2 * np.sum(oc * d, 1), np.sum(oc * oc, 1) - 1
    t_ref = (-B - np.sqrt(B * B - 4 * A * C)) / (2 * A)
    t, hit_pts, normals = s.ray_hit(o, d)
    assert t.shape == (n,) and hit_pts.shape == (n, 3) and normals.shape == (n, 3)
    np.testing.assert_allclose(t, t_ref, atol=1e-9)
    np.testing.assert_allclose(hit_pts, o + t[:, None] * d, atol=1e-12)
    np.testing.assert_allclose(
        normals,
        (hit_pts - [0.5, 0, 0]) / np.linalg.norm(hit_pts - [0.5, 0, 0], axis=1)[:, None],
        atol=1e-8,
    )
    # Misses give inf and NaN; inside starts give the exit; tangents touch.
    t2, p2, n2 = s.ray_hit([[-5, 2, 0], [0.5, 0, 0], [-5, 1, 0]], [[1, 0, 0], [0, 1, 0], [1, 0, 0]])
    assert t2[0] == math.inf and np.all(np.isnan(p2[0])) and np.all(np.isnan(n2[0]))
    assert t2[1] == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(p2[2], [0.5, 1, 0], atol=1e-4)
    t3, _, _ = s.ray_hit([[-5, 0, 0]], [[1, 0, 0]], t_max=3.0)
    assert t3[0] == math.inf
    with pytest.raises(
        ValueError, match=r"directions: expected shape \(3, 3\) to match origins, got \(2, 3\)"
    ):
        s.ray_hit(np.zeros((3, 3)), np.ones((2, 3)))
    with pytest.raises(ValueError, match=r"origins: expected shape \(n, 3\), got \(3,\)"):
        s.ray_hit(np.zeros(3), np.ones((1, 3)))
    with pytest.raises(ValueError, match=r"origins: coordinates must be finite \(row 1: 0, nan, 0\)"):
        s.ray_hit([[-5, 0, 0], [0, np.nan, 0]], [[1, 0, 0], [1, 0, 0]])
    with pytest.raises(ValueError, match="tolerance must be positive and finite"):
        s.ray_hit([[-5, 0, 0]], [[1, 0, 0]], tolerance=0.0)
    with pytest.raises(ValueError, match="needs finite t_min <= t_max"):
        s.ray_hit([[-5, 0, 0]], [[1, 0, 0]], t_max=-1.0)
    t4, _, _ = s.ray_hit([[-5, 0, 0]], [[1, 0, 0]], tolerance=1e-17)  # below the spacing of doubles at t
    assert t4[0] == pytest.approx(4.5, abs=1e-12)  # the sphere's near side, x = -0.5


def test_volume_mass_properties_and_bounds_against_closed_forms():
    assert lg.sphere(0.8).volume() == pytest.approx(4 / 3 * math.pi * 0.8**3, rel=1e-3)
    assert lg.torus(1.0, 0.3).volume() == pytest.approx(2 * math.pi**2 * 0.09, rel=1e-3)
    steinmetz = lg.cylinder(1.0) & lg.cylinder(1.0).rotate([1, 0, 0], math.pi / 2)
    assert steinmetz.volume() == pytest.approx(16 / 3, rel=1e-3)
    mp = lg.cylinder(0.6, 1.5).translate([1, 2, 3]).mass_properties(tolerance=1e-4)
    V = math.pi * 0.36 * 1.5
    assert set(mp) == {"volume", "centroid", "inertia", "volume_error", "depth"}
    assert mp["volume"] == pytest.approx(V, rel=1e-3)
    np.testing.assert_allclose(mp["centroid"], [1, 2, 3], atol=1e-4)
    I = mp["inertia"]
    assert I.shape == (3, 3)
    np.testing.assert_allclose(
        np.diag(I), [V * (3 * 0.36 + 2.25) / 12] * 2 + [V * 0.36 / 2], rtol=3e-3
    )
    assert abs(I[0, 1]) < 1e-3 * np.trace(I)
    lo, hi, bounded = lg.box([2, 1, 0.5]).bounds()
    assert bounded
    assert np.all(lo <= [-1, -0.5, -0.25]) and np.all(hi >= [1, 0.5, 0.25])
    np.testing.assert_allclose(lo, [-1, -0.5, -0.25], atol=1e-3)
    lo, hi, bounded = lg.cylinder(0.5).bounds()
    assert not bounded and lo[2] == -math.inf and hi[2] == math.inf and 0.5 <= hi[0] < 0.6
    lo, hi, bounded = lg.plane([0, 0, 1], -1).bounds()
    assert not bounded and 1.0 <= hi[2] < 1.01
    lo, hi, bounded = (lg.sphere(1) & lg.sphere(1, center=[5, 0, 0])).bounds()
    assert np.all(np.isnan(lo))
    with pytest.raises(ValueError, match="mass_properties: the solid is unbounded"):
        lg.plane([0, 0, 1]).volume()
    with pytest.raises(ValueError, match="mass_properties: tolerance must be positive"):
        lg.sphere(1).volume(tolerance=0)


def test_contains_and_gradient_of_solids():
    s = lg.box(2) - lg.sphere(1.3) | lg.cylinder(0.4, 3)
    p = pts(4000, -1.6, 1.6)
    X, Y, Z = p.T
    ref = ((np.abs(p).max(axis=1) < 1) & (np.linalg.norm(p, axis=1) > 1.3)) | (
        (np.hypot(X, Y) < 0.4) & (np.abs(Z) < 1.5)
    )
    np.testing.assert_array_equal(s.contains(p), ref)
    assert s.contains(p).dtype == np.bool_
    g = lg.sphere(1).gradient(p)
    np.testing.assert_allclose(g, p / np.linalg.norm(p, axis=1)[:, None], atol=1e-14)
    lo, hi = lg.sphere(1).interval([1, 1, 1], [2, 2, 2])
    assert lo <= math.sqrt(3) - 1 and hi >= math.sqrt(12) - 1 and lo > 0


# ------------------------------------------------------------------ Tape ---


def test_compile_and_simplify():
    centers = RNG.uniform(-3, 3, (60, 3))
    part = lg.union(*[lg.sphere(0.3, center=c) for c in centers])
    tape = lg.compile(part)
    assert len(tape) > 60 * 5 and tape.num_choices == 59
    assert repr(tape) == f"Tape(size={len(tape)}, slots={tape.num_slots}, choices=59)"
    lo, hi = centers[0] - 0.05, centers[0] + 0.05
    small = tape.simplify(lo, hi)
    assert len(small) < len(tape) // 10
    q = RNG.uniform(lo, hi, (5000, 3))
    np.testing.assert_array_equal(small.evaluate(q), tape.evaluate(q))
    np.testing.assert_array_equal(tape.evaluate(q), part.evaluate(q))
    np.testing.assert_array_equal(small.gradient(q), tape.gradient(q))
    ilo, _ihi = small.interval(lo, hi)
    assert ilo <= small.evaluate(q).min()
    assert len(lg.compile(lg.x * 2)) == 1
    with pytest.raises(ValueError, match="Tape.simplify: needs lo <= hi"):
        tape.simplify(hi, lo)
    with pytest.raises(TypeError, match="compile: expected an Expr or a number"):
        lg.compile("sphere")


def test_evaluate_releases_the_gil():
    import threading

    s = lg.sphere(1)
    p = pts(200000)
    out = {}

    def work(k):
        out[k] = s.evaluate(p, threads=1)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    np.testing.assert_array_equal(out[0], out[1])


# --------------------------------------------------------------- samples ---


def test_sample_parts_program(tmp_path):
    import importlib.util
    from pathlib import Path

    from scipy.integrate import dblquad

    path = Path(__file__).resolve().parents[2] / "samples" / "implicit" / "parts.py"
    spec = importlib.util.spec_from_file_location("implicit_parts", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "parts.png"
    result = mod.main(str(out), tile=32, tolerance=2e-2)
    data = out.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n") and b"IEND" in data[-12:]
    assert set(result) == {"part", "bracket", "molecule", "gyroid_ball", "ring", "twisted"}
    # The part: box minus sphere (box ∩ sphere by scipy quadrature) plus the
    # pin, which lies inside the sphere where it crosses the box.
    inter, _ = dblquad(
        lambda y, x: 2 * min(1.0, math.sqrt(max(0.0, 1.69 - x * x - y * y))),
        -1,
        1,
        -1,
        1,
        epsabs=1e-10,
    )
    expected = 8 - inter + math.pi * 0.16 * 3
    assert result["part"][1] == pytest.approx(expected, rel=2e-2)
    for name, (solid, volume) in result.items():
        assert volume > 0.2, name
        lo, hi, bounded = solid.bounds()
        assert bounded and np.all(hi - lo < 4), name


def test_exprs_and_solids_are_hashable_by_identity():
    a = lg.sphere(1)
    assert {a: 1}[a] == 1 and len({lg.x, lg.x, lg.y}) == 2
