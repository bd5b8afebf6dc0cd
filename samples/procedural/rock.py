"""A rock by hypertexture (Perlin and Hoffert 1989): a squashed sphere carved
by turbulence, and a soft-sphere density grown by fBm. Noise is part of the
field, so the octree still prunes by interval bounds and the normals are the
exact gradients.

    python samples/procedural/rock.py [OUT_DIR] [CELL]

writes rock.stl, boulder.stl and (with the renderer) procedural_rock.png.
main() returns the meshes and their checks so that tests can verify them.
"""

import sys
from pathlib import Path

import numpy as np

import libgeom as lg


def rock_solid(seed=7):
    body = lg.sphere(1.0).scale([1.3, 1.0, 0.75])
    p = (lg.x * 1.6, lg.y * 1.6, lg.z * 1.6)
    return lg.displace(body, 0.18 * lg.turbulence(*p, octaves=3, seed=seed))


def boulder_solid(seed=3):
    density = lg.soft_sphere((0, 0, 0), inner=0.4, outer=1.3)
    lumps = lg.fbm(lg.x * 2.5, lg.y * 2.5, lg.z * 2.5, octaves=4, lacunarity=2.1, gain=0.5, seed=seed)
    return lg.displace(lg.threshold(density, 0.5, bounds=([-1.3] * 3, [1.3] * 3)), -0.12 * lumps)


def main(out=".", cell=0.02, render=True):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    result = {}
    for name, solid in (("rock", rock_solid()), ("boulder", boulder_solid())):
        mesh = lg.mesh(solid, cell=cell)
        mesh.save(str(out / f"{name}.stl"))
        result[name] = (mesh, mesh.check())
    if render and hasattr(lg, "render"):
        left = lg.render(result["rock"][0], width=480, height=360, view="iso", ground_shadow=True,
                         color=(0.62, 0.58, 0.52))
        right = lg.render(result["boulder"][0], width=480, height=360, view="iso", ground_shadow=True,
                          color=(0.55, 0.52, 0.47))
        image = np.concatenate([left, right], axis=1)
        lg.save_image(image, str(out / "procedural_rock.png"))
        result["image"] = image
    return result


if __name__ == "__main__":
    args = sys.argv[1:]
    r = main(args[0] if args else ".", float(args[1]) if len(args) > 1 else 0.02)
    for name in ("rock", "boulder"):
        print(f"{name}: {r[name][1].summary()}")
