"""Fractal terrain slabs, ready to print, and their pictures.

- terrain_midpoint.stl: recursive midpoint displacement (Fournier, Fussell and
  Carpenter) of a 100 mm square, 7 levels (32768 triangles on top), roughness
  0.55, closed into a watertight slab with its base 4 mm below the lowest point;
- terrain_fbm.stl: the same footprint with fBm (gradient noise, 6 octaves) on a
  128 x 128 grid;
- procedural_terrain.png (when the renderer is built): both slabs side by side,
  rendered by libgeom.

Usage: python samples/procedural/terrain.py [output_folder] [levels] [resolution]
       (default: the current folder, 7, 128; the picture goes to the same folder)
Returns {name: (mesh, report)} so that tests can check the slabs.
"""

import sys
from pathlib import Path

import numpy as np

import libgeom as lg


def make(levels=7, resolution=128):
    size = 100.0  # mm
    mid = lg.terrain("midpoint", size=size, levels=levels, roughness=0.55, amplitude=9.0, seed=7)
    fbm = lg.terrain("fbm", size=size, resolution=resolution, amplitude=14.0, frequency=0.025, octaves=6,
                     gain=0.5, seed=7)
    out = {}
    for name, top in (("terrain_midpoint", mid), ("terrain_fbm", fbm)):
        base = float(top.vertices[:, 2].min()) - 4.0
        slab = lg.terrain_slab(top, base)
        out[name] = (slab, slab.check())
    return out


def picture(slabs, width=480):
    if not hasattr(lg, "render"):
        return None
    h = width * 3 // 4
    tiles = [lg.render(m, width=width, height=h, view="three-quarter", ground_shadow=True) for m, _ in slabs.values()]
    return np.concatenate(tiles, axis=1)


def main(folder=".", levels=7, resolution=128, with_picture=True):
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    slabs = make(levels, resolution)
    for name, (mesh, report) in slabs.items():
        mesh.save(str(folder / f"{name}.stl"))
        print(f"{name}.stl: {report.summary()}")
    if with_picture:
        img = picture(slabs)
        if img is not None:
            lg.save_image(img, str(folder / "procedural_terrain.png"))
    return slabs


if __name__ == "__main__":
    args = sys.argv[1:]
    main(args[0] if args else ".", int(args[1]) if len(args) > 1 else 7, int(args[2]) if len(args) > 2 else 128)
