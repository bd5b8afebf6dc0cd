"""Mesh I/O: write and read a 1M-triangle mesh as binary STL, binary PLY and
OBJ with libgeom, trimesh and numpy-stl in the same run, plus the OpenMesh
conversion and check_mesh timings of the C++ benchmark. Times are the best of
3 runs, in seconds; ratio = reference time / libgeom time (> 1: libgeom is
faster). Run: bench/run_all.sh mesh
"""

import os
import subprocess
import tempfile
import time

import numpy as np
import trimesh
from stl import mesh as npstl

import libgeom as lg


def best(f, repeat=3):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def sphere(rings=501, segments=1000):
    th = np.pi * np.arange(1, rings) / rings
    ph = 2 * np.pi * np.arange(segments) / segments
    T, P = np.meshgrid(th, ph, indexing="ij")
    ring = np.c_[(np.sin(T) * np.cos(P)).ravel(), (np.sin(T) * np.sin(P)).ravel(), np.cos(T).ravel()]
    v = np.vstack([[0, 0, 1], ring, [0, 0, -1]])
    idx = lambda i, j: 1 + (i - 1) * segments + (j % segments)
    j = np.arange(segments)
    faces = [np.c_[np.zeros(segments, int), idx(1, j), idx(1, j + 1)]]
    for i in range(1, rings - 1):
        faces.append(np.c_[idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)])
        faces.append(np.c_[idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)])
    s = len(v) - 1
    faces.append(np.c_[np.full(segments, s), idx(rings - 1, j + 1), idx(rings - 1, j)])
    return v, np.vstack(faces)


def row(case, t_lg, ref, t_ref):
    print(f"| {case} | {t_lg:.3f} | {ref} {t_ref:.3f} | {t_ref / t_lg:.1f}x |")


def main():
    v, f = sphere()
    m = lg.Mesh(v, f)
    tm = trimesh.Trimesh(v, f, process=False)
    ns = npstl.Mesh(np.zeros(len(f), dtype=npstl.Mesh.dtype))
    ns.vectors[:] = v[f]
    print(f"mesh: {m.num_vertices} vertices, {m.num_faces} triangles")
    print("| case | libgeom s | reference s | ratio |")
    print("|---|---|---|---|")
    with tempfile.TemporaryDirectory() as d:
        p = lambda name: os.path.join(d, name)
        # Binary STL.
        t_lg = best(lambda: m.save(p("lg.stl")))
        t_tm = best(lambda: tm.export(p("tm.stl")))
        t_ns = best(lambda: ns.save(p("ns.stl")))
        row("write binary STL", t_lg, "trimesh", t_tm)
        row("write binary STL", t_lg, "numpy-stl", t_ns)
        t_lg = best(lambda: lg.load(p("tm.stl")))
        t_tm = best(lambda: trimesh.load(p("tm.stl")))  # also merges vertices
        t_ns = best(lambda: npstl.Mesh.from_file(p("tm.stl")))
        t_lgr = best(lambda: lg.load(p("tm.stl"), weld=False))
        row("read binary STL + weld", t_lg, "trimesh (merges)", t_tm)
        row("read binary STL, no weld", t_lgr, "numpy-stl (no weld)", t_ns)
        # Binary PLY.
        t_lg = best(lambda: m.save(p("lg.ply")))
        t_tm = best(lambda: tm.export(p("tm.ply")))
        row("write binary PLY", t_lg, "trimesh", t_tm)
        t_lg = best(lambda: lg.load(p("tm.ply")))
        t_tm = best(lambda: trimesh.load(p("tm.ply"), process=False))
        row("read binary PLY", t_lg, "trimesh", t_tm)
        # OBJ.
        t_lg = best(lambda: m.save(p("lg.obj")), repeat=1)
        t_tm = best(lambda: tm.export(p("tm.obj")), repeat=1)
        row("write OBJ", t_lg, "trimesh", t_tm)
        t_lg = best(lambda: lg.load(p("tm.obj")), repeat=1)
        t_tm = best(lambda: trimesh.load(p("tm.obj"), process=False), repeat=1)
        row("read OBJ", t_lg, "trimesh", t_tm)
        t_lg = best(lambda: m.check(self_intersections=False))
        t_tm = best(lambda: (trimesh.Trimesh(v, f, process=False).is_watertight,
                             trimesh.Trimesh(v, f, process=False).is_winding_consistent))
        row("check closed + oriented", t_lg, "trimesh is_watertight+winding", t_tm)
    exe = os.path.join(os.environ.get("LIBGEOM_BENCH_BIN", "build/bench/bench"), "bench_mesh_openmesh_convert")
    if os.path.exists(exe):
        print("\n| C++ case | time |\n|---|---|")
        print(subprocess.run([exe], capture_output=True, text=True, check=True).stdout, end="")


if __name__ == "__main__":
    main()
