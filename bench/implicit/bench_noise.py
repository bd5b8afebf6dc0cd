"""Solid noise benchmarks (docs/benchmarks.md, "Noise").

(a) 3-D gradient noise on an n³ grid (default 128³ = 2.1 M points), against
    the Python noise libraries users pick: `noise` (Perlin's improved noise
    in C, called per point), `vnoise` (vectorized numpy Perlin noise) and
    `opensimplex` (numpy grid API). libgeom: lg.noise on the points (one
    thread, scalar kernel) and the compiled field lg.noise().evaluate (the
    tape evaluator, all threads).
(b) fBm with 6 octaves on the same grid: libgeom's fbm field against
    noise.pnoise3(octaves=6) and vnoise's octaves.
(c) Meshing a rock (sphere + 0.18 turbulence, 3 octaves) at 256 cells per
    axis: lg.mesh (octree pruned by the noise's interval bounds) against
    sampling the same libgeom field on the dense grid and scikit-image's
    marching cubes.

Usage: python bench/implicit/bench_noise.py [--n N] [--repeat R]
"""

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import libgeom as lg
from bench_implicit import best_of  # same folder: the timing helper of the implicit benchmarks


def row(name, seconds, points, ref=None):
    ns = seconds / points * 1e9
    ratio = f"{seconds / ref:8.1f}x" if ref else "        "
    print(f"  {name:<46} {seconds * 1e3:10.1f} ms {ns:8.1f} ns/pt {ratio}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=128)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    n, rep = a.n, a.repeat
    ax = np.linspace(0.0, 8.0, n)
    X, Y, Z = np.meshgrid(ax, ax, ax, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    N = len(pts)
    print(f"(a) gradient noise on a {n}^3 grid ({N:,} points); last column: libgeom on ONE thread is that many"
          " times faster than the row (the other libraries use one thread)")
    field = lg.noise()
    t_lgT, vT = best_of(lambda: field.evaluate(pts, threads=1), rep)
    t_lg1, v1 = best_of(lambda: lg.noise(pts), rep)
    t_all, _ = best_of(lambda: field.evaluate(pts), rep)
    assert np.allclose(v1, vT, atol=1e-12)
    rows = [("libgeom lg.noise().evaluate, 1 thread", t_lgT), ("libgeom lg.noise(points), all threads", t_lg1),
            ("libgeom lg.noise().evaluate, all threads", t_all)]
    try:
        import vnoise
        vn = vnoise.Noise(1)
        t, _ = best_of(lambda: vn.noise3(ax, ax, ax, grid_mode=True), rep)
        rows.append(("vnoise noise3 (numpy, grid mode)", t))
    except ImportError:
        pass
    try:
        import opensimplex
        opensimplex.seed(1)
        t, _ = best_of(lambda: opensimplex.noise3array(ax, ax, ax), 1)
        rows.append(("opensimplex noise3array (numpy grid)", t))
    except ImportError:
        pass
    try:
        import noise as pnoise
        sub = pts[:: max(1, N // 200000)]
        t, _ = best_of(lambda: [pnoise.pnoise3(p[0], p[1], p[2]) for p in sub], 1)
        rows.append(("noise.pnoise3 (C, per point; scaled)", t * N / len(sub)))
    except ImportError:
        pass
    for name, t in rows:
        row(name, t, N, None if name.startswith("libgeom") else t_lgT)

    print("(b) fBm, 6 octaves, same grid")
    f6 = lg.fbm(octaves=6)
    t_f, _ = best_of(lambda: f6.evaluate(pts, threads=1), rep)
    t_f2, _ = best_of(lambda: f6.evaluate(pts), rep)
    rows = [("libgeom fbm field .evaluate, 1 thread", t_f), ("libgeom fbm field .evaluate, all threads", t_f2)]
    try:
        import vnoise
        t, _ = best_of(lambda: vnoise.Noise(1).noise3(ax, ax, ax, grid_mode=True, octaves=6), 1)
        rows.append(("vnoise noise3 octaves=6", t))
    except ImportError:
        pass
    try:
        import noise as pnoise
        sub = pts[:: max(1, N // 50000)]
        t, _ = best_of(lambda: [pnoise.pnoise3(p[0], p[1], p[2], octaves=6) for p in sub], 1)
        rows.append(("noise.pnoise3 octaves=6 (per point; scaled)", t * N / len(sub)))
    except ImportError:
        pass
    for name, t in rows:
        row(name, t, N, None if name.startswith("libgeom") else t_f)

    print("(c) meshing a rock: sphere(1) + 0.18 turbulence(1.6 p, 3 octaves), 256 cells per axis")
    rock = lg.displace(lg.sphere(1.0), 0.18 * lg.turbulence(lg.x * 1.6, lg.y * 1.6, lg.z * 1.6, octaves=3))
    lo, hi = -1.05, 1.05
    cells = 256
    h = (hi - lo) / cells
    t_mesh1, _ = best_of(lambda: lg.mesh(rock, cell=h, bounds=([lo] * 3, [hi] * 3), threads=1), rep)
    t_mesh, m = best_of(lambda: lg.mesh(rock, cell=h, bounds=([lo] * 3, [hi] * 3)), rep)
    print(f"  libgeom lg.mesh, 1 thread                       {t_mesh1 * 1e3:10.1f} ms")
    print(f"  libgeom lg.mesh (octree, interval pruning), all threads {t_mesh * 1e3:10.1f} ms  {m.num_faces:,} triangles,"
          f" {m.check().summary()}")
    try:
        from skimage import measure
        g = np.linspace(lo, hi, cells + 1)
        GX, GY, GZ = np.meshgrid(g, g, g, indexing="ij")
        gp = np.stack([GX.ravel(), GY.ravel(), GZ.ravel()], axis=1)
        comp = lg.compile(rock)
        def dense():
            vol = comp.evaluate(gp).reshape(GX.shape)  # all threads
            return measure.marching_cubes(vol, 0.0, spacing=(h, h, h))
        t_sk, (verts, faces, _, _) = best_of(dense, rep)
        print(f"  dense libgeom samples + skimage marching_cubes  {t_sk * 1e3:10.1f} ms  {len(faces):,} triangles"
              f"  -> libgeom {t_sk / t_mesh:.1f}x faster")
    except ImportError:
        pass


if __name__ == "__main__":
    main()
