"""Randomized stress of the feature and adaptive modes of the tessellator.

Random CSG trees (boxes, spheres, capped cylinders, tori, cones, rounded
boxes and capsules, most of them rotated, joined by unions, intersections,
differences and smooth unions) are meshed in the feature mode or the adaptive
mode (max_error 0.2-1 cell, with or without max_cell) at cells of 0.04-0.1,
and every mesh is checked: closed, manifold, oriented outward, free of
self-intersections. A failing case is printed with its seed; rerun it with
--case SEED (it prints the field, the settings and the report).

The test suite keeps the cases this found (tests/data/adaptive_regressions.txt,
test_adaptive.cpp); this is for looking further. It runs until the time is up.

Usage (after bash scripts/build.sh):
  PYTHONPATH=build/tree/python .venv/bin/python scripts/stress_tessellate.py --minutes 10 [--seed 1] [--mixed] [--wide]
  PYTHONPATH=build/tree/python .venv/bin/python scripts/stress_tessellate.py --case 421479233
"""

import argparse
import math
import random
import time

import libgeom as lg

REGION = ([-2.2] * 3, [2.2] * 3)
VALID = "closed, manifold, oriented, outward, no self-intersections"


def primitive(rng):
    kind = rng.choice(["box", "sphere", "cylinder", "torus", "cone", "rounded_box", "capsule"])
    if kind == "box":
        s = lg.box([rng.uniform(0.3, 1.5) for _ in range(3)])
    elif kind == "sphere":
        s = lg.sphere(rng.uniform(0.2, 0.9))
    elif kind == "cylinder":
        s = lg.cylinder(rng.uniform(0.1, 0.6)) & lg.box([2, 2, rng.uniform(0.4, 1.6)])
    elif kind == "torus":
        s = lg.torus(rng.uniform(0.4, 0.8), rng.uniform(0.08, 0.3))
    elif kind == "cone":
        s = lg.cone(rng.uniform(0.2, 0.6), rng.uniform(0.5, 1.5))
    elif kind == "rounded_box":
        s = lg.rounded_box([rng.uniform(0.4, 1.5) for _ in range(3)], rng.uniform(0.02, 0.15))
    else:
        s = lg.capsule((0, 0, -0.5), (0, 0, 0.5), rng.uniform(0.1, 0.4))
    if rng.random() < 0.6:
        s = s.rotate((rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)), rng.uniform(0, math.pi))
    return s.translate((rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)))


def wide_primitive(rng):
    """primitive() and four more kinds: superellipsoids, ellipsoids (not
    distance fields), half-spaces cut by a box, gyroid slabs."""
    kind = rng.choice(["classic", "classic", "superellipsoid", "ellipsoid", "half_space", "gyroid"])
    if kind == "classic":
        return primitive(rng)
    if kind == "superellipsoid":
        s = lg.superellipsoid([rng.uniform(0.3, 0.9) for _ in range(3)], rng.uniform(0.3, 4.0))
    elif kind == "ellipsoid":
        s = lg.ellipsoid([rng.uniform(0.2, 0.9) for _ in range(3)])
    elif kind == "half_space":
        n = (rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1))
        s = lg.half_space(n, rng.uniform(-0.3, 0.3)) & lg.box([rng.uniform(0.5, 1.5) for _ in range(3)])
    else:
        s = lg.gyroid(rng.uniform(0.5, 1.5), rng.uniform(0.05, 0.3)) & lg.sphere(rng.uniform(0.5, 1.0))
    if rng.random() < 0.6:
        s = s.rotate((rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)), rng.uniform(0, math.pi))
    return s.translate((rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)))


def wide_tree(rng, depth):
    """tree() over wide_primitive(), with smooth differences and intersections."""
    if depth == 0 or rng.random() < 0.3:
        return wide_primitive(rng)
    a, b = wide_tree(rng, depth - 1), wide_tree(rng, depth - 1)
    op = rng.choice(["union", "intersection", "difference", "smooth_union", "smooth_difference",
                     "smooth_intersection"])
    if op == "union":
        return a | b
    if op == "intersection":
        return a & b
    if op == "difference":
        return a - b
    return getattr(lg, op)(a, b, rng.uniform(0.05, 0.2))


def tree(rng, depth):
    if depth == 0 or rng.random() < 0.3:
        return primitive(rng)
    a, b = tree(rng, depth - 1), tree(rng, depth - 1)
    op = rng.choice(["union", "intersection", "difference", "difference", "smooth_union"])
    if op == "union":
        return a | b
    if op == "intersection":
        return a & b
    if op == "smooth_union":
        return lg.smooth_union(a, b, rng.uniform(0.05, 0.2))
    return a - b


def case(seed, mixed=False, wide=False):
    """The solid and the mesh settings of one case (mixed: a quarter of the
    adaptive cases without features, a quarter of the others in plain mode;
    wide: wide_tree())."""
    rng = random.Random(seed)
    solid = wide_tree(rng, 3) if wide else tree(rng, 3)
    cell = rng.choice([0.04, 0.05, 0.07, 0.1])
    mode = rng.choice(["features", "adaptive", "adaptive with max_cell"])
    kw = {"features": True}
    if mode != "features":
        kw["max_error"] = rng.choice([0.2, 0.5, 1.0]) * cell
    if mode == "adaptive with max_cell":
        kw["max_cell"] = 4 * cell
    if mixed and rng.random() < 0.25:
        kw["features"] = False
    return solid, cell, kw


def run(seed, mixed=False, wide=False):
    """(mesh or None, report text or error text)."""
    solid, cell, kw = case(seed, mixed, wide)
    try:
        mesh = lg.mesh(solid, cell=cell, bounds=REGION, **kw)
    except Exception as e:  # a failure to report, whatever it is
        return None, f"{type(e).__name__}: {e}"
    return mesh, repr(mesh.check()) if mesh.num_faces else "empty"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=5.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--case", type=int, help="rerun one case and print it")
    ap.add_argument("--mixed", action="store_true", help="some cases without features (see case())")
    ap.add_argument("--wide", action="store_true", help="more kinds of primitive and operation (wide_tree())")
    args = ap.parse_args()
    if args.case is not None:
        solid, cell, kw = case(args.case, args.mixed, args.wide)
        print(f"cell {cell}, {kw}\nfield: {solid.field}")
        print(run(args.case, args.mixed, args.wide)[1])
        return
    rng = random.Random(args.seed)
    end = time.time() + 60 * args.minutes
    meshed = failed = 0
    while time.time() < end:
        seed = rng.randrange(1 << 30)
        mesh, report = run(seed, args.mixed, args.wide)
        meshed += 1
        if report != "empty" and VALID not in report:
            failed += 1
            flags = (" --mixed" if args.mixed else "") + (" --wide" if args.wide else "")
            print(f"FAILED case {seed}{flags}: {case(seed, args.mixed, args.wide)[1:]} {report}", flush=True)
    print(f"{meshed} meshes, {failed} failed")
    raise SystemExit(1 if failed else 0)


if __name__ == "__main__":
    main()
