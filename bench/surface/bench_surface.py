"""Surface evaluation and tessellation: libgeom against scipy (two-pass
tensor BSpline evaluation, NdBSpline) and geomdl.

Single-thread figures (parallel=False) are what the targets measure. Run:
bench/run_all.sh surface
"""

import math
import time

import numpy as np
from scipy.interpolate import BSpline, NdBSpline

import libgeom as lg


def best(f, repeat=3):
    f()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def row(name, n, t_lg, t_ref, ref_name):
    print(f"| {name} | {t_lg / n * 1e9:.2f} | {ref_name} {t_ref / n * 1e9:.2f} | {t_ref / t_lg:.1f}x |")


def scipy_two_pass(ku, kv, P, us, vs):
    nu, nv, _ = P.shape
    a = BSpline(ku, P.reshape(nu, nv * 3), 3)(us).reshape(len(us), nv, 3)  # along u
    b = BSpline(kv, a.transpose(1, 0, 2).reshape(nv, len(us) * 3), 3)(vs)  # along v
    return b.reshape(len(vs), len(us), 3).transpose(1, 0, 2)


def torus_error(m):
    p = m.vertices[m.faces].mean(axis=1)
    d = np.abs(np.hypot(np.hypot(p[:, 0], p[:, 1]) - 2.0, p[:, 2]) - 0.5)
    e = [d.max()]
    for a, b in [(0, 1), (1, 2), (2, 0)]:
        q = 0.5 * (m.vertices[m.faces[:, a]] + m.vertices[m.faces[:, b]])
        e.append(np.abs(np.hypot(np.hypot(q[:, 0], q[:, 1]) - 2.0, q[:, 2]) - 0.5).max())
    return max(e)


def main():
    rng = np.random.default_rng(7)
    P = rng.random((50, 50, 3))
    s = lg.BSplineSurface(P, 3, 3)
    ku, kv = s.knots_u, s.knots_v
    us = np.linspace(0, 1, 1000)
    vs = np.linspace(0, 1, 1000)
    ref = scipy_two_pass(ku, kv, P, us, vs)
    assert np.allclose(s.evaluate_grid(us, vs), ref, atol=1e-12)
    n = len(us) * len(vs)
    print("| case | libgeom ns/pt | reference ns/pt | ratio |")
    print("|---|---|---|---|")
    t_lg = best(lambda: s.evaluate_grid(us, vs, parallel=False))
    t_sp = best(lambda: scipy_two_pass(ku, kv, P, us, vs))
    row("bicubic 50x50, 1000x1000 grid", n, t_lg, t_sp, "scipy two-pass BSpline")
    t_par = best(lambda: s.evaluate_grid(us, vs))
    row("bicubic 50x50, 1000x1000 grid, TBB parallel", n, t_par, t_sp, "scipy two-pass BSpline")

    m = 1_000_000
    u, v = rng.random(m), rng.random(m)
    nd = NdBSpline((ku, kv), P, (3, 3))
    xi = np.column_stack([u, v])
    assert np.allclose(s.evaluate(u[:1000], v[:1000]), nd(xi[:1000]), atol=1e-12)
    t_sc = best(lambda: s.evaluate(u, v, parallel=False))
    t_nd = best(lambda: nd(xi), repeat=1)
    row("1M scattered (u, v)", m, t_sc, t_nd, "scipy NdBSpline")

    try:
        from geomdl import BSpline as GB

        g = GB.Surface()
        g.degree_u = g.degree_v = 3
        g.ctrlpts_size_u = g.ctrlpts_size_v = 50
        g.ctrlpts = P.reshape(-1, 3).tolist()
        g.knotvector_u = ku.tolist()
        g.knotvector_v = kv.tolist()
        k = 60
        gu = np.linspace(0, 1, k)
        pts = [[a, b] for a in gu for b in gu]
        t_g = best(lambda: g.evaluate_list(pts), repeat=1)
        got = np.array(g.evaluate_list(pts[:50]))
        assert np.allclose(got, s.evaluate(np.array(pts[:50])[:, 0], np.array(pts[:50])[:, 1]), atol=1e-10)
        row("bicubic grid vs geomdl (per point, 60x60)", k * k, t_lg / n * k * k, t_g, "geomdl evaluate_list")
    except ImportError:
        print("| geomdl not installed (scripts/setup.sh --bench) | | | |")

    # Adaptive vs uniform tessellation of a torus (R = 2, r = 0.5) at 1e-4.
    prof = lg.ellipse([2, 0, 0], [0.5, 0, 0], 0.5, normal=[0, -1, 0])
    t = lg.revolve(prof)
    tol = 1e-4
    t_ad = best(lambda: t.tessellate(tolerance=tol), repeat=1)
    ma = t.tessellate(tolerance=tol)
    ea = torus_error(ma)
    # Smallest uniform grid (aspect 5:1, as the two circumferences) within the same error.
    lo, hi = 10, 2000
    while lo < hi:
        mid = (lo + hi) // 2
        if torus_error(t.tessellate_uniform(5 * mid, mid)) <= ea:
            hi = mid
        else:
            lo = mid + 1
    t_un = best(lambda: t.tessellate_uniform(5 * lo, lo), repeat=1)
    mu = t.tessellate_uniform(5 * lo, lo)
    print()
    print("| torus R=2 r=0.5, chord tolerance 1e-4 | triangles | max chord error | time |")
    print("|---|---|---|---|")
    print(f"| adaptive tessellate(1e-4) | {len(ma.faces)} | {ea:.2e} | {t_ad * 1e3:.0f} ms |")
    print(f"| uniform {5 * lo}x{lo} at the same max error | {len(mu.faces)} | {torus_error(mu):.2e} | {t_un * 1e3:.0f} ms |")
    assert ma.check(self_intersections=False).is_valid_solid


if __name__ == "__main__":
    main()
