"""Render benchmark: 800x600 previews with 4x4 supersampling and Lanczos-3.

1. The C++ benchmark bench_render_bench_render ($LIBGEOM_BENCH_BIN): a
   1M-triangle mesh rasterized (plain; with wireframe and ground shadow) and a
   compiled CSG part ray cast (adaptive; all 16 rays per pixel).
2. The same mesh job from Python, lg.render((vertices, faces)), numpy in and
   out (the conversion of the arrays is included).

No library among the benchmark references renders pictures, so the figures
are absolute and compared with the issue's target (mesh under 1 s).
Usage: PYTHONPATH=<build>/python python bench/render/bench_render.py [--runs N]
"""

import argparse
import os
import subprocess
import time

import numpy as np

import libgeom as lg


def bumpy_torus(nu, nv, R=1.0, r=0.35):
    u = np.linspace(0, 2 * np.pi, nu, endpoint=False)
    v = np.linspace(0, 2 * np.pi, nv, endpoint=False)
    U, V = np.meshgrid(u, v, indexing="ij")
    rr = r * (1 + 0.08 * np.sin(7 * U) * np.sin(5 * V))
    P = np.stack([(R + rr * np.cos(V)) * np.cos(U), (R + rr * np.cos(V)) * np.sin(U), rr * np.sin(V)], -1)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a, b = i * nv + j, ((i + 1) % nu) * nv + j
    c, d = ((i + 1) % nu) * nv + (j + 1) % nv, i * nv + (j + 1) % nv
    F = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return P.reshape(-1, 3), F


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    exe = os.path.join(os.environ.get("LIBGEOM_BENCH_BIN", ""), "bench_render_bench_render")
    if os.path.exists(exe):
        print(subprocess.run([exe, str(args.runs), "--phases"], capture_output=True, text=True, check=True).stdout)
    else:
        print(f"(C++ benchmark not found at {exe}; build with -DLIBGEOM_BUILD_BENCH=ON)")
    P, F = bumpy_torus(1000, 500)
    times = []
    for _ in range(args.runs):
        t = time.perf_counter()
        img = lg.render((P, F), width=800, height=600, samples=4, filter="lanczos3")
        times.append(time.perf_counter() - t)
    assert img.shape == (600, 800, 3)
    med = sorted(times)[len(times) // 2]
    print("| case | input | median s | target | ratio |")
    print("|---|---|---:|---:|---:|")
    print(f"| Python lg.render, 800x600, 4x4, lanczos3 | {len(F):,} triangles | {med:.3f} | 1.0 | {1.0 / med:.2f}x |")


if __name__ == "__main__":
    main()
