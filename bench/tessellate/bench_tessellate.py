"""Tessellation benchmark: libgeom.mesh against numpy field sampling +
scikit-image marching cubes and + PyMCubes, end to end (field evaluation and
meshing), on the four models of the tessellation issue, in one run.

Also runs the C++ driver (bench_tessellate_models) once per configuration,
in its own process, for single- and two-thread times and peak memory.

Usage: bench/run_all.sh tessellate      (or: python bench_tessellate.py [--quick])
"""

import json
import math
import os
import subprocess
import sys
import time

import numpy as np

import libgeom as lg

QUICK = "--quick" in sys.argv
RES_PY = [64, 128, 256] if QUICK else [64, 128, 256, 512]
RES_CPP = [64, 128, 256, 512] if QUICK else [64, 128, 256, 512, 1024]
BIN = os.path.join(os.environ.get("LIBGEOM_BENCH_BIN", "build/bench/bench"),
                   "bench_tessellate_models")


def spheres50_params():
    # The same 64-bit LCG as bench/tessellate/models.cpp, so both sides mesh
    # the same 50 spheres.
    state = 50
    def u():
        nonlocal state
        state = (state * 6364136223846793005 + 1442695040888963407) % 2**64
        return (state >> 11) / 2.0**53
    c, r = [], []
    for _ in range(50):
        c.append([u() * 2 - 1, u() * 2 - 1, u() * 2 - 1])
        r.append(0.1 + 0.3 * u())
    return np.array(c), np.array(r)


def model(name):
    if name == "sphere":
        return lg.sphere(1.0), 1.5
    if name == "part":
        return (lg.box([2, 2, 2]) - lg.sphere(1.3)) | lg.cylinder(0.4, 3.0), 1.5
    if name == "gyroid":
        return lg.gyroid(2.0, 0.3) & lg.sphere(3.0), 3.1
    c, r = spheres50_params()
    return lg.union(*[lg.sphere(float(ri), center=ci) for ci, ri in zip(c, r)]), 1.5


def numpy_field(name, x, y, z):
    if name == "sphere":
        return np.sqrt(x * x + y * y + z * z) - 1
    if name == "part":
        qx, qy, qz = np.abs(x) - 1, np.abs(y) - 1, np.abs(z) - 1
        box = np.sqrt(np.maximum(qx, 0) ** 2 + np.maximum(qy, 0) ** 2 + np.maximum(qz, 0) ** 2) + \
            np.minimum(np.maximum(qx, np.maximum(qy, qz)), 0)
        ball = np.sqrt(x * x + y * y + z * z) - 1.3
        dx, dz = np.sqrt(x * x + y * y) - 0.4, np.abs(z) - 1.5
        cyl = np.minimum(np.maximum(dx, dz), 0) + np.sqrt(np.maximum(dx, 0) ** 2 + np.maximum(dz, 0) ** 2)
        return np.minimum(np.maximum(box, -ball), cyl)
    if name == "gyroid":
        w = math.pi
        X, Y, Z = x * w, y * w, z * w
        g = np.sin(X) * np.cos(Y) + np.sin(Y) * np.cos(Z) + np.sin(Z) * np.cos(X)
        return np.maximum(np.abs(g) - 0.3, np.sqrt(x * x + y * y + z * z) - 3)
    c, r = spheres50_params()
    f = None
    for ci, ri in zip(c, r):
        d = np.sqrt((x - ci[0]) ** 2 + (y - ci[1]) ** 2 + (z - ci[2]) ** 2) - ri
        f = d if f is None else np.minimum(f, d)
    return f


def grid(half, n):
    ax = np.linspace(-half, half, n + 1)
    return np.meshgrid(ax, ax, ax, indexing="ij", sparse=True)


def time_it(fn, repeat=1):
    best = float("inf")
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def python_table():
    try:
        import skimage.measure
    except ImportError:
        skimage = None
    try:
        import mcubes
    except ImportError:
        mcubes = None
    rows = []
    for name in ("sphere", "part", "gyroid", "spheres50"):
        solid, half = model(name)
        for n in RES_PY:
            if n > 256 and name in ("gyroid", "spheres50"):
                continue
            bounds = ([-half] * 3, [half] * 3)
            t1, m = time_it(lambda: lg.mesh(solid, bounds=bounds, resolution=n, threads=1),
                            3 if n <= 256 else 1)
            t2, _ = time_it(lambda: lg.mesh(solid, bounds=bounds, resolution=n, threads=2),
                            3 if n <= 256 else 1)
            rep = m.check()
            row = {"model": name, "n": n, "libgeom_1t": t1, "libgeom_2t": t2,
                   "triangles": m.num_faces, "closed": rep.closed, "degenerate": rep.has_degenerate,
                   "components": rep.components}
            if skimage is not None or mcubes is not None:
                def field():
                    x, y, z = grid(half, n)
                    return numpy_field(name, x, y, z).astype(np.float32)
                tf, vol = time_it(field)
                if skimage is not None:
                    ts, (v, f, *_) = time_it(lambda: skimage.measure.marching_cubes(vol, 0.0))
                    row["skimage"] = tf + ts
                    row["skimage_tris"] = len(f)
                    row["skimage_components"] = components(len(v), f)
                if mcubes is not None:
                    tm, _ = time_it(lambda: mcubes.marching_cubes(vol, 0.0))
                    row["pymcubes"] = tf + tm
                del vol
            rows.append(row)
            print(json.dumps(row), flush=True)
    return rows


def components(nv, faces):
    """Connected components of a triangle mesh (vertices joined by its faces)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    f = np.asarray(faces)
    rows = np.concatenate([f[:, 0], f[:, 1]])
    cols = np.concatenate([f[:, 1], f[:, 2]])
    graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(nv, nv))
    used = np.zeros(nv, bool)
    used[f.ravel()] = True
    count, labels = connected_components(graph, directed=False)
    return len(np.unique(labels[used]))


def cpp_table():
    rows = []
    if not os.path.exists(BIN):
        print(f"(C++ driver {BIN} not built: run through bench/run_all.sh)")
        return rows
    for name in ("sphere", "part", "gyroid", "spheres50"):
        for n in RES_CPP:
            if n > 512 and name in ("gyroid", "spheres50"):
                continue
            for threads in (1, 2):
                out = subprocess.run([BIN, name, str(n), str(threads)], capture_output=True,
                                     text=True, check=True).stdout
                row = json.loads(out)
                rows.append(row)
                print(json.dumps(row), flush=True)
    return rows


def main():
    print("== end to end from Python (seconds; field evaluation + meshing)")
    rows = python_table()
    print()
    print(f"{'model':10} {'n':>5} {'libgeom 1t':>11} {'2t':>8} {'skimage':>9} {'ratio':>6} "
          f"{'PyMCubes':>9} {'ratio':>6} {'triangles':>10} {'components':>10} {'skimage':>8}")
    for r in rows:
        sk, pm = r.get("skimage"), r.get("pymcubes")
        print(f"{r['model']:10} {r['n']:5d} {r['libgeom_1t']:11.3f} {r['libgeom_2t']:8.3f} "
              f"{sk if sk else float('nan'):9.3f} {sk / r['libgeom_1t'] if sk else float('nan'):6.1f} "
              f"{pm if pm else float('nan'):9.3f} {pm / r['libgeom_1t'] if pm else float('nan'):6.1f} "
              f"{r['triangles']:10d} {r['components']:10d} {r.get('skimage_components', -1):8d}")
    print()
    print("== C++ driver, one process per run (seconds, peak RSS)")
    rows = cpp_table()
    peer = {("sphere", 256): 0.92, ("part", 256): 1.03, ("sphere", 512): 3.7, ("part", 512): 3.8,
            ("gyroid", 256): 6.2}
    print(f"{'model':10} {'n':>5} {'1 thread':>9} {'2 threads':>10} {'peer 1t':>8} {'ratio':>6} "
          f"{'triangles':>10} {'MB':>7} {'B/tri':>6}")
    by = {}
    for r in rows:
        by.setdefault((r["model"], r["resolution"]), {})[r["threads"]] = r
    for (name, n), d in by.items():
        one, two = d.get(1), d.get(2)
        p = peer.get((name, n))
        print(f"{name:10} {n:5d} {one['seconds']:9.3f} {two['seconds'] if two else float('nan'):10.3f} "
              f"{p if p else float('nan'):8.2f} {p / one['seconds'] if p else float('nan'):6.1f} "
              f"{one['triangles']:10d} {one['peak_rss_mb']:7.1f} "
              f"{one['peak_rss_mb'] * 2**20 / max(one['triangles'], 1):6.0f}")


if __name__ == "__main__":
    main()
