"""Subdivision benchmarks.

1. libgeom's SubdivisionSurface against OpenSubdiv called directly in C++
   (bench_subdiv_overhead, same cage, same process): uniform refinement of a
   10k-face cage to level 3, and limit evaluation of 1M points. Target:
   overhead under 10%.
2. From Python: Loop refinement of a triangle cage, libgeom against
   trimesh.remesh.subdivide_loop (numpy), with the largest distance between
   the two results (the same rules on a closed cage: it should be ~1e-16).

Run: bench/run_all.sh subdiv, or with a built tree
  LIBGEOM_BENCH_BIN=build/<dir>/bench PYTHONPATH=build/<dir>/python python bench/subdiv/bench_subdiv.py
"""

import os
import pathlib
import subprocess
import sys
import time

import numpy as np


def run_overhead():
    exe = (
        pathlib.Path(os.environ.get("LIBGEOM_BENCH_BIN", "build/bench/bench"))
        / "bench_subdiv_overhead"
    )
    if not exe.exists():
        print(f"(skipped: {exe} not built; configure with -DLIBGEOM_BUILD_BENCH=ON)")
        return
    out = subprocess.run([str(exe), "--runs", "5"], capture_output=True, text=True, check=True)
    print(out.stdout, end="")


def best(f, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = f()
        times.append(time.perf_counter() - t0)
    return min(times), r


def run_loop_vs_trimesh():
    try:
        import trimesh
        import trimesh.remesh
    except ImportError:
        print("(skipped: trimesh not installed)")
        return
    import scipy.spatial

    import libgeom as lg

    sphere = trimesh.creation.icosphere(subdivisions=4)  # 5120 triangles, valence 5 and 6
    v, f = np.asarray(sphere.vertices, float), np.asarray(sphere.faces)
    print(f"\nLoop refinement from Python, cage {len(v)} vertices, {len(f)} triangles (best of 5)")
    print(
        f"{'levels':>6} {'triangles':>10} {'libgeom [s]':>12} {'trimesh [s]':>12} {'ratio':>7} {'max |d|':>9}"
    )
    for levels in (1, 2, 3):
        t_lg, m = best(lambda k=levels: lg.SubdivisionSurface(v, f, scheme="loop").refine(k))
        t_tm, (tv, tf) = best(lambda k=levels: trimesh.remesh.subdivide_loop(v, f, iterations=k))
        d, _ = scipy.spatial.cKDTree(tv).query(m.vertices)
        assert len(tf) == len(m.faces)
        print(
            f"{levels:>6} {len(m.faces):>10} {t_lg:>12.4f} {t_tm:>12.4f} {t_tm / t_lg:>7.1f} {d.max():>9.2e}"
        )


if __name__ == "__main__":
    run_overhead()
    run_loop_vs_trimesh()
    sys.exit(0)
