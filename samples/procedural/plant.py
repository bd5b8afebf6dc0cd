"""A plant from an L-system, written as swept tubes with leaves and as one
closed solid.

The 3-D bush of ABOP (Prusinkiewicz & Lindenmayer, The Algorithmic Beauty of
Plants, Fig. 1.25): every apex A sprouts three branches rotated about the
stem, internodes grow (F -> S/////F, S -> FL), each branch is thinner than
its parent (!) and every internode carries a leaf L, a polygon drawn with
{ } (the ' colour marks of ABOP are kept; the turtle ignores them). The
turtle's output becomes

- plant_tubes.obj: one swept tube per branch chain (closed, oriented tubes
  that overlap at the branch points) and the leaves as thin closed slabs;
- plant_solid.stl: the blobby solid over the branch segments tessellated by
  lg.mesh, one closed 2-manifold;
- plant.png (when the renderer is built): both, rendered by libgeom.

Usage: python samples/procedural/plant.py [output_folder] [steps] [cell]
       (default: the current folder, 5 steps, cell 0.01)
main() returns a dict of the systems, meshes and checks so tests can verify it.
"""

import sys
from pathlib import Path

import numpy as np

import libgeom as lg

BUSH = [
    "A -> [&FL!A]/////'[&FL!A]///////'[&FL!A]",
    "F -> S/////F",
    "S -> FL",
    "L -> ['''^^{-f+f+f-|-f+f+f}]",
]
TURTLE = {"angle": 22.5, "step": 0.12, "width": 0.06, "width_factor": 0.72}
LEAF_THICKNESS = 0.004


def main(out=".", steps=5, cell=0.01, render=True):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    bush = lg.LSystem("A", BUSH).derive(steps)
    segments = bush.segments(**TURTLE)

    tubes = segments.tubes(sides=10)
    leaves = bush.leaves(thickness=LEAF_THICKNESS, **TURTLE)
    # Tubes and leaves in one file: every part is a closed component.
    plant = lg.Mesh(
        np.r_[tubes.vertices, leaves.vertices],
        np.r_[tubes.faces, leaves.faces + tubes.num_vertices],
    )
    plant.save(str(out / "plant_tubes.obj"))

    solid = segments.solid(min_radius=cell)  # twigs at least one cell thick stay connected
    mesh = lg.mesh(solid, cell=cell)
    mesh.save(str(out / "plant_solid.stl"))
    report = mesh.check()

    result = {
        "system": bush,
        "segments": segments,
        "tubes": tubes,
        "leaves": leaves,
        "plant": plant,
        "mesh": mesh,
        "report": report,
    }
    if render and hasattr(lg, "render"):
        left = lg.render(
            plant, width=480, height=480, view="iso", ground_shadow=True, color=(0.42, 0.58, 0.32)
        )
        right = lg.render(
            mesh, width=480, height=480, view="iso", ground_shadow=True, color=(0.55, 0.42, 0.3)
        )
        image = np.concatenate([left, right], axis=1)
        lg.save_image(image, str(out / "plant.png"))
        result["image"] = image
    return result


if __name__ == "__main__":
    args = sys.argv[1:]
    r = main(
        args[0] if args else ".",
        int(args[1]) if len(args) > 1 else 5,
        float(args[2]) if len(args) > 2 else 0.01,
    )
    print(
        f"{len(r['system'])} modules, {len(r['segments'])} segments; tubes {r['tubes']}; "
        f"leaves {r['leaves']}; solid {r['report'].summary()}"
    )
