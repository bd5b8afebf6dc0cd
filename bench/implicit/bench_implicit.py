"""Implicit evaluation benchmarks (docs/benchmarks.md, "Implicit evaluation").

(a) Batch evaluation of the part "box [-1,1]^3 minus sphere r = 1.3, union a
    capped cylinder r = 0.4 along z with |z| <= 1.5" at N points (default
    10,000,000): libgeom from Python (numpy in and out, 1 thread and all
    threads) against numpy evaluating the same exact-distance formula on the
    same points in the same run.
(b) Union of 200 spheres: point evaluation inside a small box with the full
    tape against the tape simplified for that box (interval evaluation +
    simplify); tape lengths and times.

Usage: python bench/implicit/bench_implicit.py [--points N] [--repeat R]
"""

import argparse
import os
import time

# numpy's formula is element-wise (one thread); idle BLAS threads spinning
# would only steal the cores libgeom's threads use.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import libgeom as lg


def best_of(fn, repeat):
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def numpy_part(p):
    """The part's field with numpy: the same exact distances as libgeom."""
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    qx, qy, qz = np.abs(x) - 1.0, np.abs(y) - 1.0, np.abs(z) - 1.0
    box = np.sqrt(
        np.maximum(qx, 0) ** 2 + np.maximum(qy, 0) ** 2 + np.maximum(qz, 0) ** 2
    ) + np.minimum(np.maximum(qx, np.maximum(qy, qz)), 0)
    sphere = np.sqrt(x * x + y * y + z * z) - 1.3
    rho = np.sqrt(x * x + y * y)
    dr, dz = rho - 0.4, np.abs(z) - 1.5
    cyl = np.minimum(np.maximum(dr, dz), 0) + np.sqrt(
        np.maximum(dr, 0) ** 2 + np.maximum(dz, 0) ** 2
    )
    return np.minimum(np.maximum(box, -sphere), cyl)


def bench_part(n, repeat):
    rng = np.random.default_rng(1)
    p = rng.uniform(-1.6, 1.6, (n, 3))
    part = (lg.box(2.0) - lg.sphere(1.3)) | lg.cylinder(0.4, 3.0)
    tape = lg.compile(part)
    t_np, ref = best_of(lambda: numpy_part(p), repeat)
    t1, v1 = best_of(lambda: tape.evaluate(p, threads=1), repeat)
    tn, vn = best_of(lambda: tape.evaluate(p), repeat)
    t_solid, vs = best_of(lambda: part.evaluate(p), repeat)  # includes compile()
    err = max(np.max(np.abs(v1 - ref)), np.max(np.abs(vn - ref)), np.max(np.abs(vs - ref)))
    assert err < 1e-12, err
    threads = os.cpu_count()
    print(
        f"(a) part, {n:,} points, tape of {len(tape)} instructions; "
        f"max |libgeom - numpy| = {err:.1e}"
    )
    print(f"    {'':28s} {'seconds':>9s} {'ns/point':>9s} {'vs numpy':>9s}")
    for name, t in (
        ("numpy (same formula)", t_np),
        ("libgeom, 1 thread", t1),
        (f"libgeom, all threads ({threads})", tn),
        ("Solid.evaluate (+compile)", t_solid),
    ):
        print(f"    {name:28s} {t:9.3f} {t / n * 1e9:9.2f} {t_np / t:8.1f}x")
    return t_np / tn


def bench_simplify(n, repeat):
    rng = np.random.default_rng(2)
    centers = rng.uniform(-5, 5, (200, 3))
    radii = rng.uniform(0.3, 0.6, 200)
    part = lg.union(*[lg.sphere(r, center=c) for c, r in zip(centers, radii)])
    full = lg.compile(part)
    # A small box on the surface of sphere 0.
    c = centers[0] + [radii[0], 0, 0]
    lo, hi = c - 0.05, c + 0.05
    t_simp, small = best_of(lambda: full.simplify(lo, hi), repeat)
    p = rng.uniform(lo, hi, (n, 3))
    t_full, a = best_of(lambda: full.evaluate(p, threads=1), repeat)
    t_small, b = best_of(lambda: small.evaluate(p, threads=1), repeat)
    assert np.array_equal(a, b)
    print(f"(b) union of 200 spheres, {n:,} points in a box of side 0.1 on a surface (1 thread)")
    for name, tp, t in (("full tape:", full, t_full), ("simplified tape:", small, t_small)):
        print(f"    {name:16s} {len(tp):5d} instructions  {t:8.4f} s  {t / n * 1e9:8.2f} ns/point")
    print(
        f"    interval evaluation + simplify: {t_simp * 1e6:.0f} us; "
        f"point evaluation {t_full / t_small:.0f}x cheaper, results bit-identical"
    )
    return t_full / t_small


def main():
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--points", type=int, default=10_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    ra = bench_part(args.points, args.repeat)
    rb = bench_simplify(min(args.points, 1_000_000), args.repeat)
    print(
        f"targets: (a) >= 5x numpy: {'met' if ra >= 5 else 'MISSED'} ({ra:.1f}x); "
        f"(b) >= 20x cheaper: {'met' if rb >= 20 else 'MISSED'} ({rb:.0f}x)"
    )


if __name__ == "__main__":
    main()
