"""Pictures for docs/tessellation.md, made by libgeom itself: the four
benchmark models meshed by lg.mesh and rendered with lg.render (wireframe
over shading), and a plain vs feature-preserving comparison of a box minus a
sphere, and of samples/scenes/machined.json (plain, features, features with
adaptive coarsening).

Usage: PYTHONPATH=build/tree/python python samples/tessellate/pictures.py [out_dir]
"""

import os
import sys

import numpy as np

import libgeom as lg


def models():
    rng_state = [50]

    def u():
        rng_state[0] = (rng_state[0] * 6364136223846793005 + 1442695040888963407) % 2**64
        return (rng_state[0] >> 11) / 2.0**53

    spheres = []
    for _ in range(50):
        c = [u() * 2 - 1, u() * 2 - 1, u() * 2 - 1]
        spheres.append(lg.sphere(0.1 + 0.3 * u(), center=c))
    return {
        "sphere": (lg.sphere(1.0), 24),
        "part": ((lg.box([2, 2, 2]) - lg.sphere(1.3)) | lg.cylinder(0.4, 3), 48),
        "gyroid": (lg.gyroid(2.0, 0.3) & lg.sphere(3.0), 64),
        "spheres50": (lg.union(*spheres), 48),
    }


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join("docs", "images")
    os.makedirs(out, exist_ok=True)
    tiles = []
    for name, (solid, res) in models().items():
        mesh = lg.mesh(solid, resolution=res)
        tiles.append(lg.render(mesh, width=320, height=320, view="iso", wireframe=True, samples=3))
        print(name, mesh, mesh.check())
    lg.save_image(np.concatenate(tiles, axis=1), os.path.join(out, "tessellation_models.png"))
    part = lg.box([2, 2, 2]) - lg.sphere(1.3)
    pair = []
    for features in (False, True):
        mesh = lg.mesh(part, resolution=16, features=features)
        pair.append(lg.render(mesh, width=400, height=400, view="iso", wireframe=True, samples=3))
        print("features" if features else "plain", mesh, mesh.check())
    lg.save_image(np.concatenate(pair, axis=1), os.path.join(out, "tessellation_features.png"))
    machined(out)


def machined(out):
    here = os.path.dirname(os.path.abspath(__file__))
    part = lg.Scene.load(os.path.join(here, "..", "scenes", "machined.json")).object("machined").solid
    tiles = []
    for options in ({}, {"features": True}, {"features": True, "max_error": 0.02}):
        mesh = lg.mesh(part, cell=1.25, **options)  # 1/32 of the length
        tiles.append(lg.render(mesh, width=440, height=330, view="iso", wireframe=True, shading="flat", samples=3))
        print(options or "plain", mesh, mesh.check())
    lg.save_image(np.concatenate(tiles, axis=1), os.path.join(out, "tessellation_machined.png"))


if __name__ == "__main__":
    main()
