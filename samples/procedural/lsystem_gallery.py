"""Classic L-systems of ABOP (Prusinkiewicz & Lindenmayer, The Algorithmic
Beauty of Plants) drawn by libgeom's turtle and meshed as swept tubes:

- 1.24 (b): bracketed edge rewriting F -> F[+F]F[-F][F], 5 steps, 20 degrees;
- 1.24 (d): node rewriting X -> F[+X]F[-X]+X, F -> FF, 7 steps, 20 degrees;
- 1.27: a stochastic variant of 1.24 (a) (three productions for F, seeded);
- 1.31 (a): a context-sensitive plant (signals through a bracketed word, +-F ignored), 30 steps;
- 2.6: the parametric monopodial tree (constants r1, r2, a0, a2, d, wr), 10 steps;

Usage: python samples/procedural/lsystem_gallery.py [output.png]
       (default docs/images/lsystem_gallery.png; nothing is rendered when the
       renderer is not built). main() returns {name: (system, mesh)}.
"""

import sys
from pathlib import Path

import numpy as np

import libgeom as lg

ROOT = Path(__file__).resolve().parents[2]

SYSTEMS = {
    "edge rewriting (1.24b)": (
        lg.LSystem("F", ["F -> F[+F]F[-F][F]"]),
        5,
        {"angle": 20, "step": 1, "width": 0.35},
    ),
    "node rewriting (1.24d)": (
        lg.LSystem("X", ["X -> F[+X]F[-X]+X", "F -> FF"]),
        7,
        {"angle": 20, "step": 1, "width": 1.2},
    ),
    "stochastic (1.27)": (
        lg.LSystem(
            "F", ["F ->(0.33) F[+F]F[-F]F", "F ->(0.33) F[+F]F", "F ->(0.34) F[-F]F"], seed=5
        ),
        5,
        {"angle": 25.7, "step": 1, "width": 0.5},
    ),
    "context-sensitive (1.31a)": (
        lg.LSystem(
            "F1F1F1",
            [
                "0 < 0 > 0 -> 0",
                "0 < 0 > 1 -> 1[+F1F1]",
                "0 < 1 > 0 -> 1",
                "0 < 1 > 1 -> 1",
                "1 < 0 > 0 -> 0",
                "1 < 0 > 1 -> 1F1",
                "1 < 1 > 0 -> 0",
                "1 < 1 > 1 -> 0",
                "+ -> -",
                "- -> +",
            ],
            ignore="+-F",
        ),
        30,
        {"angle": 22.5, "step": 1, "width": 0.5},
    ),
    "monopodial tree (2.6)": (
        lg.LSystem(
            "A(1,0.2)",
            [
                "A(l,w) -> !(w)F(l)[&(a0)B(l*r2,w*wr)]/(d)A(l*r1,w*wr)",
                "B(l,w) -> !(w)F(l)[-(a2)$C(l*r2,w*wr)]C(l*r1,w*wr)",
                "C(l,w) -> !(w)F(l)[+(a2)$B(l*r2,w*wr)]B(l*r1,w*wr)",
            ],
            constants={"r1": 0.9, "r2": 0.6, "a0": 45, "a2": 45, "d": 137.5, "wr": 0.707},
        ),
        10,
        {},
    ),
}


def main(out=None, render=True, scale=1.0):
    """Derive every system (steps scaled down by `scale` < 1 for quick tests)."""
    result = {}
    for name, (system, steps, turtle) in SYSTEMS.items():
        s = system.derive(max(1, round(steps * scale)))
        result[name] = (s, s.tubes(sides=8, **turtle))
    if render and hasattr(lg, "render"):
        tiles = [
            lg.render(mesh, width=300, height=360, view="front", color=(0.5, 0.42, 0.3))
            for _, mesh in result.values()
        ]
        image = np.concatenate(tiles, axis=1)
        out = Path(out) if out else ROOT / "docs" / "images" / "lsystem_gallery.png"
        out.parent.mkdir(parents=True, exist_ok=True)
        lg.save_image(image, str(out))
        result["image"] = image
    return result


if __name__ == "__main__":
    r = main(sys.argv[1] if len(sys.argv) > 1 else None)
    for name, value in r.items():
        if name != "image":
            print(f"{name}: {len(value[0])} modules, {value[1]}")
