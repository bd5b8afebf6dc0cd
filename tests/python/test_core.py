"""Tests of the core types from Python: Interval, Box3, errors, version."""

import math
import subprocess

import numpy as np
import pytest

import libgeom as lg


def test_version_matches_the_cli():
    assert lg.__version__ == "0.1.0"
    out = subprocess.run(["geom", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.splitlines()[0] == "libgeom 0.1.0"
    for dep in ("OpenMesh", "OpenSubdiv", "CGAL", "GLM"):
        assert dep in lg.build_info()


def test_interval_arithmetic_contains_samples():
    rng = np.random.default_rng(7)
    for _ in range(200):
        a, b = np.sort(rng.uniform(-5, 5, 2)), np.sort(rng.uniform(-5, 5, 2))
        x, y = lg.Interval(*a), lg.Interval(*b)
        xs = np.linspace(a[0], a[1], 9)
        ys = np.linspace(b[0], b[1], 9)
        X, Y = np.meshgrid(xs, ys)
        for iv, vals in ((x + y, X + Y), (x - y, X - Y), (x * y, X * Y)):
            assert np.all(iv.contains(vals))
        assert np.all(x.sin().contains(np.sin(xs)))
        assert np.all(x.square().contains(xs * xs))
        assert np.all((x**3).contains(xs**3))


def test_interval_edge_cases():
    assert (lg.Interval(1, 2) / lg.Interval(-1, 1)) == lg.Interval.whole()
    assert lg.Interval.empty().is_empty()
    assert lg.Interval(-4, -1).sqrt().is_empty()
    lo, hi = lg.Interval(-1, 4).sqrt()
    assert lo == 0.0 and hi == pytest.approx(2.0)
    s = lg.Interval(0.1) + 0.2
    assert s.lo < 0.1 + 0.2 < s.hi
    assert repr(lg.Interval(1, 2)) == "Interval(1, 2)"
    # Numbers in their shortest round-trip form (0.1, not 0.10000000000000001).
    assert repr(lg.Interval(0.1, 0.3)) == "Interval(0.1, 0.3)"
    assert eval(repr(lg.Interval(1 / 3, 2)), {"Interval": lg.Interval}).lo == 1 / 3


def test_interval_rejects_reversed_bounds_and_truth_value():
    with pytest.raises(ValueError, match="expected lo <= hi"):
        lg.Interval(2, 1)
    # Numbers in messages read back as given (not 0.300000 or 0.29999999999999999).
    with pytest.raises(ValueError, match=r"got lo=0\.3 > hi=0\.1$"):
        lg.Interval(0.3, 0.1)
    with pytest.raises(TypeError, match="ambiguous"):
        bool(lg.Interval(0, 1))


def test_box_algebra_and_numpy():
    b = lg.Box3([0, 0, 0], [1, 2, 3])
    assert b.volume == 6.0
    np.testing.assert_array_equal(b.center, [0.5, 1, 1.5])
    np.testing.assert_array_equal(b.to_array(), [[0, 0, 0], [1, 2, 3]])
    pts = np.array([[0.5, 0.5, 0.5], [2, 0, 0], [1, 2, 3]])
    np.testing.assert_array_equal(b.contains(pts), [True, False, True])
    assert b.contains([0.5, 1, 1])
    e = lg.Box3()
    assert e.is_empty() and (e | b) == b and (e & b).is_empty()
    c = lg.Box3.from_points(np.array([[-1, 0, 0], [0, 5, 1]]))
    assert (b & c) == lg.Box3([0, 0, 0], [0, 2, 1])
    assert b.expanded([4, 4, 4]).max.tolist() == [4, 4, 4]
    assert math.isclose(b.padded(1).volume, 3 * 4 * 5)
    assert repr(lg.Box3([0, 0, 0], [0.1, 0.2, 0.3])) == "Box3([0, 0, 0], [0.1, 0.2, 0.3])"
    assert repr(e) == "Box3.empty()"


def test_box_shape_errors_name_the_argument():
    with pytest.raises(ValueError, match=r"lo: expected 3 numbers, got \(2,\)"):
        lg.Box3([0, 0], [1, 1, 1])
    with pytest.raises(ValueError, match=r"points: expected shape \(n, 3\), got \(2, 4\)"):
        lg.Box3.from_points(np.zeros((2, 4)))
    with pytest.raises(ValueError, match="NaN"):
        lg.Box3([0, 0, float("nan")], [1, 1, 1])


def test_error_types_exist():
    assert issubclass(lg.GeomError, RuntimeError)
    assert issubclass(lg.Cancelled, lg.GeomError)
