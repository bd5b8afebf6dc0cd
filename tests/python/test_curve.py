"""Tests of the curve bindings against independent references (scipy)."""

import math

import numpy as np
import pytest
from scipy.interpolate import BPoly, BSpline, make_lsq_spline

import libgeom as lg


def helix(n):
    a = 0.7 * np.arange(n)
    return np.column_stack([np.cos(a) * (1 + 0.1 * np.arange(n)), np.sin(a), 0.3 * np.arange(n)])


def test_basis_nurbs_book_example_2_3():
    U = [0, 0, 0, 1, 2, 3, 4, 4, 5, 5, 5]
    assert lg.find_span(2, U, 2.5) == 4
    np.testing.assert_allclose(lg.basis_functions(2, U, 2.5), [1 / 8, 3 / 4, 1 / 8], atol=1e-15)
    d = lg.basis_function_derivatives(2, U, 2.5, 2)
    assert d.shape == (3, 3)
    np.testing.assert_allclose(d[1], [-0.5, 0.0, 0.5], atol=1e-14)
    assert lg.knot_multiplicity(U, 4.0) == 2


def test_basis_matches_scipy():
    U = np.array([0, 0, 0, 0, 0.2, 0.5, 0.5, 0.8, 1, 1, 1, 1.0])
    n = len(U) - 4
    for u in [0.0, 0.1, 0.5, 0.77, 1.0]:
        span = lg.find_span(3, U, u)
        N = lg.basis_functions(3, U, u)
        for j in range(4):
            e = np.zeros(n)
            e[span - 3 + j] = 1.0
            assert N[j] == pytest.approx(float(BSpline(U, e, 3)(u)), abs=1e-14)


@pytest.mark.parametrize("degree", [1, 2, 3, 5])
def test_bspline_matches_scipy(degree):
    P = helix(12)
    c = lg.BSplineCurve(P, degree)
    s = BSpline(c.knots, P, degree)
    t = np.linspace(0, 1, 1001)
    np.testing.assert_allclose(c.evaluate(t), s(t), atol=1e-13)
    np.testing.assert_allclose(c.evaluate(t, parallel=False), s(t), atol=1e-13)
    np.testing.assert_allclose(c.derivative(t), s(t, nu=1), rtol=1e-11, atol=1e-10)
    d = c.derivatives(t, 2)
    assert d.shape == (1001, 3, 3)
    np.testing.assert_allclose(d[:, 0], s(t), atol=1e-13)
    if degree >= 2:
        np.testing.assert_allclose(d[:, 2], s(t, nu=2), rtol=1e-10, atol=1e-8)
    # Unsorted and 2-d parameter arrays keep their shape.
    ts = np.random.default_rng(1).random((40, 25))
    out = c.evaluate(ts)
    assert out.shape == (40, 25, 3)
    np.testing.assert_allclose(out, s(ts), atol=1e-13)
    assert c.evaluate(0.5).shape == (3,)
    assert c(0.25) == pytest.approx(s(0.25), abs=1e-14)


def test_bspline_properties_and_repr():
    P = helix(7)
    c = lg.BSplineCurve(P, 3, weights=np.linspace(1, 2, 7))
    assert c.degree == 3 and c.is_rational and not c.is_periodic
    assert c.domain == (0.0, 1.0)
    assert c.control_points.shape == (7, 3)
    assert c.knots.shape == (11,)
    assert c.weights.shape == (7,)
    assert lg.BSplineCurve(P, 3).weights is None
    assert repr(c) == "BSplineCurve(degree=3, control_points=7, domain=(0, 1), rational=True, periodic=False)"
    assert "BezierCurve(degree=2" in repr(lg.BezierCurve(P[:3]))


def test_2d_points_are_z_zero():
    c = lg.BSplineCurve([[0, 0], [1, 2], [3, 1], [4, 0]], 3)
    assert np.all(c.control_points[:, 2] == 0)
    b = lg.BezierCurve(np.array([[0.0, 0.0], [1.0, 1.0]]))
    np.testing.assert_allclose(b.evaluate(0.5), [0.5, 0.5, 0.0])


def test_rational_derivative_finite_difference():
    c = lg.BSplineCurve(helix(8), 3, weights=[1, 2, 0.5, 1, 3, 1, 0.7, 1])
    t = np.array([0.1, 0.45, 0.7])  # away from knots (C''' jumps there)
    h = 1e-6
    fd = (c.evaluate(t + h) - c.evaluate(t - h)) / (2 * h)
    np.testing.assert_allclose(c.derivative(t), fd, rtol=1e-6)
    fd2 = (c.derivative(t + h) - c.derivative(t - h)) / (2 * h)
    np.testing.assert_allclose(c.derivative(t, 2), fd2, rtol=1e-5)


def test_edits_preserve_shape():
    c = lg.BSplineCurve(helix(9), 3, weights=np.linspace(0.5, 2, 9))
    t = np.linspace(0, 1, 201)
    ref = c.evaluate(t)
    for e in [c.insert_knot(0.3, 2), c.refine_knots([0.1, 0.2, 0.2, 0.9]), c.elevate_degree(2), c.clamped()]:
        np.testing.assert_allclose(e.evaluate(t), ref, atol=1e-12)
    a, b = c.split(0.4)
    np.testing.assert_allclose(a.evaluate(0.2), c.evaluate(0.2), atol=1e-13)
    np.testing.assert_allclose(b.evaluate(0.7), c.evaluate(0.7), atol=1e-13)
    r, removed = c.insert_knot(0.3).remove_knot(0.3, tol=1e-10)
    assert removed == 1 and len(r.knots) == len(c.knots)
    segs = c.to_bezier()
    assert len(segs) == 6 and all(isinstance(s, lg.BezierCurve) for s in segs)
    np.testing.assert_allclose(c.reverse().evaluate(1 - t), ref, atol=1e-13)
    np.testing.assert_allclose(c.reparametrize(2, 4).evaluate(2 + 2 * t), ref, atol=1e-13)
    m = np.eye(4)
    m[:3, 3] = [1, 2, 3]
    np.testing.assert_allclose(c.transform(m).evaluate(t), ref + [1, 2, 3], atol=1e-13)
    poly = lg.BSplineCurve(helix(9), 3)
    s = BSpline(poly.knots, poly.control_points, 3)
    dc = poly.derivative_curve()
    np.testing.assert_allclose(dc.evaluate(t), s(t, nu=1), atol=1e-11)


def test_bezier_matches_bpoly():
    P = helix(6)
    b = lg.BezierCurve(P)
    bp = BPoly(P[:, None, :], [0, 1])
    t = np.linspace(0, 1, 501)
    np.testing.assert_allclose(b.evaluate(t), bp(t), atol=1e-13)
    np.testing.assert_allclose(b.derivatives(t, 2)[:, 2], bp.derivative(2)(t), rtol=1e-11, atol=1e-10)
    left, right = b.subdivide(0.3)
    arr = b.de_casteljau(0.3)
    assert [a.shape[0] for a in arr] == [6, 5, 4, 3, 2, 1]
    np.testing.assert_allclose(left.control_points, np.array([a[0] for a in arr]), atol=1e-15)
    np.testing.assert_allclose(right.control_points, np.array([a[-1] for a in arr[::-1]]), atol=1e-15)
    assert len(b.split(3)) == 3
    np.testing.assert_allclose(b.elevate_degree(2).evaluate(t), bp(t), atol=1e-13)
    box = b.bounding_box()
    pts = bp(np.linspace(0, 1, 20001))
    np.testing.assert_allclose(box.min, pts.min(axis=0), atol=1e-8)
    np.testing.assert_allclose(box.max, pts.max(axis=0), atol=1e-8)


def test_intersections_closest_length_polyline():
    c = lg.circle([0, 0, 0], 2.0)
    ts, pts = c.intersect_plane([0, 0, 0], [1, 0, 0])
    assert len(ts) == 2
    np.testing.assert_allclose(np.sort(pts[:, 1]), [-2, 2], atol=1e-14)
    ts, pts = c.intersect_line([0, 1], [1, 0])
    np.testing.assert_allclose(np.sort(pts[:, 0]), [-math.sqrt(3), math.sqrt(3)], atol=1e-14)
    t, p, d = c.closest_point([3, 4, 0])
    assert d == pytest.approx(3.0, abs=1e-13)
    np.testing.assert_allclose(p, [1.2, 1.6, 0], atol=1e-13)
    assert c.length() == pytest.approx(4 * math.pi, abs=1e-12)
    pts, params = c.polyline(1e-3)
    assert pts.shape == (len(params), 3)
    mids = c.evaluate(0.5 * (params[1:] + params[:-1]))
    chord_mid = 0.5 * (pts[1:] + pts[:-1])
    assert np.max(np.linalg.norm(mids - chord_mid, axis=1)) <= 1e-3


def test_conics_exact():
    c = lg.circle([1, 2, 3], 1.5, normal=[1, 1, 1])
    p = c.evaluate(np.linspace(0, 1, 10001))
    assert np.max(np.abs(np.linalg.norm(p - [1, 2, 3], axis=1) - 1.5)) < 1.5e-14
    a = lg.arc([0, 0, 0], 1.0, 0.0, math.pi)
    np.testing.assert_allclose(a.evaluate(1.0), [-1, 0, 0], atol=1e-15)
    e = lg.ellipse([0, 0, 0], [2, 0, 0], 1.0)
    q = e.evaluate(np.linspace(0, 1, 1001))
    np.testing.assert_allclose(q[:, 0] ** 2 / 4 + q[:, 1] ** 2, 1.0, atol=1e-14)


def test_fitting():
    Q = helix(10)
    c = lg.interpolate(Q, degree=3)
    d = np.r_[0, np.cumsum(np.linalg.norm(np.diff(Q, axis=0), axis=1))]
    np.testing.assert_allclose(c.evaluate(d / d[-1]), Q, atol=1e-12)
    c2 = lg.interpolate(Q, degree=3, start_tangent=[1, 0, 0], end_tangent=[0, 1, 0])
    np.testing.assert_allclose(c2.derivative(0.0), [1, 0, 0], atol=1e-10)
    c3 = lg.interpolate(Q[:, :2], parametrization="centripetal")
    assert np.all(c3.control_points[:, 2] == 0)
    t = np.linspace(0, 1, 300)
    R = np.column_stack([t, np.sin(4 * t), np.zeros_like(t)])
    a = lg.approximate(R, 12)
    assert len(a.control_points) == 12
    np.testing.assert_allclose(a.evaluate(0.0), R[0], atol=1e-14)
    # Least squares with fixed ends: residual close to scipy's unconstrained
    # fit on the same knots and parameters (never below it).
    d = np.r_[0, np.cumsum(np.linalg.norm(np.diff(R, axis=0), axis=1))]
    u = d / d[-1]
    ref = make_lsq_spline(u, R, a.knots, 3)
    rss = np.sum((a.evaluate(u) - R) ** 2)
    rss_ref = np.sum((ref(u) - R) ** 2)
    assert rss_ref <= rss * (1 + 1e-9) and rss <= 1.5 * rss_ref


def test_periodic():
    P = np.array([[math.cos(a), math.sin(a), 0] for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)])
    c = lg.BSplineCurve(P, 3, periodic=True)
    assert c.is_periodic and c.control_points.shape == (11, 3)
    np.testing.assert_allclose(c.evaluate(0.0), c.evaluate(1.0), atol=1e-15)
    np.testing.assert_allclose(c.derivative(0.0, 2), c.derivative(1.0, 2), atol=1e-12)
    np.testing.assert_allclose(c.evaluate(1.25), c.evaluate(0.25), atol=1e-15)
    c2 = lg.BSplineCurve(P, 2, knots=np.arange(9.0), periodic=True)
    assert c2.domain == (0.0, 8.0)


def test_errors():
    P = helix(5)
    with pytest.raises(ValueError, match=r"control_points: expected shape \(n, 3\) or \(n, 2\), got \(5, 4\)"):
        lg.BSplineCurve(np.zeros((5, 4)), 3)
    with pytest.raises(ValueError, match=r"degree must be >= 1 \(degree=0\)"):
        lg.BSplineCurve(P, 0)
    with pytest.raises(ValueError, match=r"knot count must equal control points \+ degree \+ 1 \(expected 9, got 3\)"):
        lg.BSplineCurve(P, 3, knots=[0, 0.5, 1])
    with pytest.raises(ValueError, match=r"knots: expected a 1-d array of numbers, got \(2, 2\)"):
        lg.BSplineCurve(P, 3, knots=np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"weights must be positive and finite \(weights\[0\]=-1\)"):
        lg.BSplineCurve(P, 3, weights=[-1, 1, 1, 1, 1])
    c = lg.BSplineCurve(P, 3)
    with pytest.raises(ValueError, match=r"t=1.5 outside the domain \[0, 1\]"):
        c.evaluate(np.array([0.5, 1.5]))
    with pytest.raises(ValueError, match=r"t=-1 outside the domain"):
        c.evaluate(-1.0)
    with pytest.raises(ValueError, match=r"order: must be in \[0, 1024\], got -1"):
        c.derivatives(0.5, -1)
    with pytest.raises(ValueError, match=r"order: must be in \[0, 1024\], got 1000000000"):
        c.derivatives(np.zeros(1000), 10**9)
    with pytest.raises(ValueError, match=r"matrix: expected shape \(4, 4\), got \(3, 3\)"):
        c.transform(np.eye(3))
    with pytest.raises(ValueError, match=r"point: expected 3 numbers"):
        c.closest_point([1, 2])
    with pytest.raises(ValueError, match="parametrization: expected 'chord_length', 'centripetal' or 'uniform', got 'x'"):
        lg.interpolate(P, parametrization="x")
    with pytest.raises(ValueError, match="give both end tangents or none"):
        lg.interpolate(P, start_tangent=[1, 0, 0])
    with pytest.raises(ValueError, match=r"circle: radius must be positive and finite \(radius=-1\)"):
        lg.circle([0, 0, 0], -1)
    with pytest.raises(ValueError, match=r"multiplicity of t=0.5 would exceed the degree"):
        c.insert_knot(0.5, 4)
    with pytest.raises(ValueError, match=r"BezierCurve::subdivide: t must satisfy 0 < t < 1 \(t=0\)"):
        lg.BezierCurve(P).subdivide(0.0)
    with pytest.raises(lg.GeomError, match="derivative of a rational curve"):
        lg.BezierCurve(P, weights=[1, 2, 1, 1, 1]).derivative_curve()
    with pytest.raises(ValueError, match=r"direction: expected 2 numbers"):
        c.intersect_line([0, 0], [1, 0, 0])
    with pytest.raises(ValueError, match=r"find_span: u=7 outside the domain \[0, 1\]"):
        lg.find_span(1, [0, 0, 1, 1], 7.0)
    # Non-finite queries and requests no double-precision answer can meet.
    with pytest.raises(ValueError, match="BSplineCurve::closest_point: the point must be finite"):
        c.closest_point([np.nan, 0, 0])
    with pytest.raises(ValueError, match="BezierCurve::closest_point: the point must be finite"):
        lg.BezierCurve(P).closest_point([0, np.inf, 0])
    with pytest.raises(ValueError, match="tolerance 1e-15 is below what double precision resolves"):
        c.polyline(1e-15)
    with pytest.raises(ValueError, match="tolerance 1e-16 is below what double precision resolves"):
        lg.BezierCurve(P).polyline(1e-16)
    with pytest.raises(ValueError, match="the degree would be 1000003, more than 1024"):
        c.elevate_degree(10**6)
    with pytest.raises(ValueError, match=r"pieces must be at most 1048576 \(pieces=1000000000\)"):
        lg.BezierCurve(P).split(10**9)


def test_sample_figure(tmp_path):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "samples" / "curves" / "curve_figure.py"
    spec = importlib.util.spec_from_file_location("curve_figure", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "curves.svg"
    b, left, right, c = mod.main(str(out))
    text = out.read_text()
    assert text.startswith("<svg") and text.rstrip().endswith("</svg>")
    assert text.count("<path") >= 8
    np.testing.assert_allclose(left.control_points[-1], b.evaluate(0.4), atol=1e-15)
    np.testing.assert_allclose(right.control_points[0], b.evaluate(0.4), atol=1e-15)
    assert c.control_points.shape == (9, 3)
