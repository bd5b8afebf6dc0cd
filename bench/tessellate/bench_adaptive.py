"""Adaptive tessellation (docs/benchmarks.md, "Adaptive tessellation").

For each part, plain marching cubes at a cell h gives a mesh with maximum
error E (measured: |f| / |grad f| at the vertices, edge midpoints and 12
random points of every triangle, leaving out points where the gradient is
degenerate, below a fifth of its median). Against it, at the same finest cell h:
- libgeom features + max_error = E (adaptive coarsening against the field);
- plain marching cubes decimated by OpenMesh's quadric decimater with the
  same bound (Mesh.decimate, max_error = E) -- the usual "mesh, then simplify"
  pipeline.
Reported: triangles, measured maximum error, time (for the libgeom runs:
best of at least 3 rounds, more until they have taken 2 s per configuration,
each round running plain, adaptive and feature-only in turn so that a slow
spell of the machine hits all three; one run of the decimater), and the
ratios.

--reference: instead, check the drill's error estimate against a reference
(the plain mesh at h/4): the distance from each sample point whose estimate
exceeds E to the reference's vertices.

--rounds: instead, the drill at one max_error (0.0492, E at a cell of 0.1)
and cells from 0.1 to 0.4: time, flat-node time and rounds (a failing flat
node can make its neighbours fail in turn, one round each).

Usage: python bench/tessellate/bench_adaptive.py [--quick | --reference | --rounds]
"""

import argparse
import os
import time

# numpy's OpenBLAS threads spin after each call and would take the cores from
# the libgeom run timed right after an error measurement.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import libgeom as lg


def max_error(solid, mesh, random_points=12, seed=1):
    f = lg.compile(solid)
    pts = samples(mesh, random_points, seed)
    g = np.linalg.norm(f.gradient(pts), axis=1)
    # |f| / |grad f| is the distance to first order only where the gradient is
    # not degenerate (the drill's quadric fields vanish at the cone apex):
    # points whose gradient is below a fifth of the median are left out.
    ok = g > 0.2 * np.median(g)
    e = np.abs(f.evaluate(pts[ok])) / g[ok]
    return float(np.max(e)), float(np.quantile(e, 0.999))


def samples(mesh, random_points=12, seed=1):
    V, F = mesh.vertices, mesh.faces
    rng = np.random.default_rng(seed)
    w = rng.dirichlet([1, 1, 1], size=(len(F), random_points))
    return np.concatenate([V, np.einsum("fkc,fcd->fkd", w, V[F]).reshape(-1, 3),
                           0.5 * (V[F[:, 0]] + V[F[:, 1]]), 0.5 * (V[F[:, 1]] + V[F[:, 2]]),
                           0.5 * (V[F[:, 2]] + V[F[:, 0]])])


def reference_check(drill, bounds, h=0.1):
    from scipy.spatial import cKDTree

    f = lg.compile(drill)
    E, _ = max_error(drill, lg.mesh(drill, cell=h, bounds=bounds))
    ad = lg.mesh(drill, cell=h, bounds=bounds, features=True, max_error=E)
    pts = samples(ad)
    g = np.linalg.norm(f.gradient(pts), axis=1)
    ok = g > 0.2 * np.median(g)
    e = np.abs(f.evaluate(pts[ok])) / g[ok]
    over = pts[ok][e > E]
    ref = lg.mesh(drill, cell=h / 4, bounds=bounds)
    d, _ = cKDTree(ref.vertices).query(over)
    print(f"drill at {h}: E = {E:.4g}; {ok.sum()} sample points of the adaptive mesh, {len(over)} with an estimate "
          f"above E (largest {e.max():.3g}); their distance to the vertices of the plain mesh at h/4 "
          f"({ref.num_faces} triangles): max {d.max():.4g}, median {np.median(d):.4g}")


def timed(fn, repeat=1):
    """Best time of `repeat` runs; with repeat > 1, more runs (up to 15) until
    they add up to 2 s: runs of a few milliseconds differ by 20 % here."""
    (best,), (out,) = timed_together([fn], repeat)
    return best, out


def timed_together(fns, repeat=1):
    """Best time of each of `fns`, run in turn (one of each per round, so a
    slow spell of the machine hits all of them alike and their ratios stay
    fair): at least `repeat` rounds; with repeat > 1, more (up to 15) until
    they have taken 2 s per function."""
    best, outs, total, n = [float("inf")] * len(fns), [None] * len(fns), 0.0, 0
    while n < repeat or (repeat > 1 and n < 15 and total < 2.0):
        for i, fn in enumerate(fns):
            t = time.perf_counter()
            outs[i] = fn()
            dt = time.perf_counter() - t
            best[i] = min(best[i], dt)
            total += dt / len(fns)
        n += 1
    return best, outs


def rounds(drill, bounds, max_error=0.0492):
    print(f"drill, max_error {max_error}: cell, triangles, best time of 5, flat nodes' time, flat-node rounds")
    for h in [0.1, 0.14, 0.2, 0.28, 0.4]:
        best = None
        for _ in range(5):
            t = time.perf_counter()
            m, st = lg.mesh(drill, cell=h, bounds=bounds, features=True, max_error=max_error, return_stats=True)
            row = (time.perf_counter() - t, st["time_flatten"], st["flatten_rounds"], m.num_faces)
            best = row if best is None or row[0] < best[0] else best
        print(f"{h:5.2f} {best[3]:6d} {best[0]:7.3f}s {best[1]:7.3f}s {best[2]:4d}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--reference", action="store_true")
    ap.add_argument("--rounds", action="store_true")
    a = ap.parse_args()
    drill = lg.Scene.load("samples/scenes/drill.json").object("drill").solid
    if a.reference:
        reference_check(drill, ([-6.5, -6.5, -11], [6.5, 6.5, 61]))
        return
    if a.rounds:
        rounds(drill, ([-6.5, -6.5, -11], [6.5, 6.5, 61]))
        return
    part = lg.difference(lg.box([2, 2, 2]), lg.sphere(1.2, center=(1, 1, 1))) - lg.cylinder(0.4)
    cases = [("box 2x1.5x1", lg.box([2, 1.5, 1]), ([-1.1] * 3, [1.1] * 3), [1 / 32, 1 / 64]),
             ("box - sphere - cylinder", part, ([-1.05] * 3, [1.05] * 3), [1 / 32, 1 / 64]),
             ("drill (samples/scenes/drill.json)", drill, ([-6.5, -6.5, -11], [6.5, 6.5, 61]), [0.1, 0.05])]
    if a.quick:
        cases = [(n, s, b, c[:1]) for n, s, b, c in cases]
    print("columns: triangles, max error, 99.9th percentile of the error, time, reduction against plain;")
    print("libgeom adaptive also: its time over plain's, and (in parentheses) the feature mode alone over plain's")
    print("(the error estimate |f|/|grad f| is pessimistic where a CSG max switches branch, e.g. the drill's caps)")
    print(f"{'part':<36} {'cell':>7} | {'plain MC':>32} | {'libgeom adaptive':>52} | {'MC + OpenMesh decimate':>41}")
    for name, solid, bounds, cells in cases:
        for h in cells:
            plain = lg.mesh(solid, cell=h, bounds=bounds)
            E, E9 = max_error(solid, plain)
            (tp, ta, tf), (plain, ad, _) = timed_together(
                [lambda: lg.mesh(solid, cell=h, bounds=bounds),
                 lambda: lg.mesh(solid, cell=h, bounds=bounds, features=True, max_error=E),
                 lambda: lg.mesh(solid, cell=h, bounds=bounds, features=True)], 3)
            Ea, Ea9 = max_error(solid, ad)
            assert ad.check().is_valid_solid
            td, dec = timed(lambda: plain.decimate(max_error=E))
            Ed, Ed9 = max_error(solid, dec)
            print(f"{name:<36} {h:7.4f} | {plain.num_faces:>8} {E:.2e} {E9:.2e} {tp:6.3f}s | "
                  f"{ad.num_faces:>7} {Ea:.2e} {Ea9:.2e} {ta:6.3f}s {plain.num_faces / ad.num_faces:6.0f}x "
                  f"{ta / tp:4.1f}x ({tf / tp:3.1f}x) | "
                  f"{dec.num_faces:>7} {Ed:.2e} {Ed9:.2e} {td + tp:6.2f}s {plain.num_faces / dec.num_faces:6.0f}x")


if __name__ == "__main__":
    main()
