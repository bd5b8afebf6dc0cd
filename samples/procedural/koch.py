"""The von Koch snowflake at levels 0-4 as an SVG picture, with the curve's
similarity dimension.

Usage: python samples/procedural/koch.py [output.svg]   (default koch.svg)
Returns {level: (n, 2) polyline} so that tests can check them.
"""

import sys

import numpy as np

import libgeom as lg


def snowflakes(levels=range(5), side=1.0):
    return {n: lg.koch(n, side=side) for n in levels}


def svg(flakes, cell=180, margin=12):
    width = cell * len(flakes)
    head = (f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{cell + 28}" '
            f'viewBox="0 0 {width} {cell + 28}">')
    parts = [head, '<rect width="100%" height="100%" fill="white"/>']
    scale = (cell - 2 * margin) / (2 / np.sqrt(3))  # the level-1 star spans 2/sqrt(3) sides
    for k, (n, p) in enumerate(flakes.items()):
        cx, cy = k * cell + cell / 2, cell / 2 + 4
        pts = " ".join(f"{cx + scale * x:.3f},{cy - scale * y:.3f}" for x, y in p[:-1])
        parts.append(f'<polygon points="{pts}" fill="#cfe3f7" stroke="#1f4e79" stroke-width="0.8"/>')
        parts.append(f'<text x="{cx}" y="{cell + 20}" font-family="sans-serif" font-size="13" '
                     f'text-anchor="middle">level {n}: {len(p) - 1} segments</text>')
    parts.append("</svg>")
    return "\n".join(parts)


def main(path="koch.svg"):
    flakes = snowflakes()
    with open(path, "w", encoding="utf-8") as f:
        f.write(svg(flakes))
    d = lg.similarity_dimension(4, 1 / 3)
    print(f"wrote {path}; similarity dimension log 4 / log 3 = {d:.7f}")
    return flakes


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "koch.svg")
