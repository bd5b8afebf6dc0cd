"""Curve evaluation: libgeom against scipy.interpolate (BSpline, BPoly) and geomdl.

Single-thread figures (parallel=False) are what the targets measure; the
parallel figure is printed for information. Times are the best of several
runs, per point, in nanoseconds. Run: bench/run_all.sh curve
"""

import time

import numpy as np
from scipy.interpolate import BPoly, BSpline

import libgeom as lg


def best(f, repeat=5):
    f()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def row(name, n, t_lg, t_ref, ref_name):
    print(f"| {name} | {t_lg / n * 1e9:.1f} | {ref_name} {t_ref / n * 1e9:.1f} | {t_ref / t_lg:.1f}x |")


def main():
    rng = np.random.default_rng(42)
    n = 1_000_000
    P = rng.random((1000, 3))
    c = lg.BSplineCurve(P, 3)
    s = BSpline(c.knots, P, 3)
    t = np.linspace(0.0, 1.0, n)
    tu = rng.random(n)
    assert np.allclose(c.evaluate(t), s(t), atol=1e-12)
    assert np.allclose(c.derivative(t), s(t, nu=1), atol=1e-9)

    print("| case | libgeom ns/pt | reference ns/pt | ratio |")
    print("|---|---|---|---|")
    t_lg = best(lambda: c.evaluate(t, parallel=False))
    t_sp = best(lambda: s(t))
    row("cubic B-spline, 1000 ctrl, 1M sorted t", n, t_lg, t_sp, "scipy BSpline")
    t_lg1 = best(lambda: c.derivative(t, 1, parallel=False))
    t_sp1 = best(lambda: s(t, nu=1))
    row("first derivative, 1M sorted t", n, t_lg1, t_sp1, "scipy BSpline(nu=1)")
    t_lgu = best(lambda: c.evaluate(tu, parallel=False))
    t_spu = best(lambda: s(tu))
    row("cubic B-spline, 1M unsorted t", n, t_lgu, t_spu, "scipy BSpline")
    t_par = best(lambda: c.evaluate(t))
    row("cubic B-spline, 1M sorted t, TBB parallel", n, t_par, t_sp, "scipy BSpline")

    # geomdl is pure Python: time 20,000 points and compare per point.
    try:
        from geomdl import BSpline as GBSpline

        g = GBSpline.Curve()
        g.degree = 3
        g.ctrlpts = P.tolist()
        g.knotvector = c.knots.tolist()
        m = 20_000
        tg = t[:: n // m][:m].tolist()
        t_g = best(lambda: g.evaluate_list(tg), repeat=1)
        assert np.allclose(np.array(g.evaluate_list(tg[:100])), c.evaluate(np.array(tg[:100])), atol=1e-12)
        row("cubic B-spline vs geomdl (per point)", m, t_lg / n * m, t_g, "geomdl evaluate_list")
        gd = [g.derivatives(u, order=1)[1] for u in tg[:2000]]
        t_gd = best(lambda: [g.derivatives(u, order=1) for u in tg[:2000]], repeat=1)
        assert np.allclose(np.array(gd), c.derivative(np.array(tg[:2000])), atol=1e-8)
        row("first derivative vs geomdl (per point)", 2000, t_lg1 / n * 2000, t_gd, "geomdl derivatives")
    except ImportError:
        print("| geomdl not installed (scripts/setup.sh --bench) | | | |")

    Q = rng.random((6, 3))
    b = lg.BezierCurve(Q)
    bp = BPoly(Q[:, None, :], [0.0, 1.0])
    assert np.allclose(b.evaluate(t), bp(t), atol=1e-12)
    t_b = best(lambda: b.evaluate(t, parallel=False))
    t_bp = best(lambda: bp(t))
    row("degree-5 Bezier, 1M t", n, t_b, t_bp, "scipy BPoly")


if __name__ == "__main__":
    main()
