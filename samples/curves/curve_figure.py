"""Draws a cubic Bezier curve, its control polygon and one de Casteljau
subdivision at t = 0.4 (the two halves and their control polygons, taken
from the legs of the triangular array), plus a NURBS circle, as SVG.

Usage: python samples/curves/curve_figure.py [output.svg]   (default docs/curves.svg)
Returns the libgeom objects it drew so tests can check them.
"""

import sys
from pathlib import Path

import numpy as np

import libgeom as lg

W, H = 720, 360


def to_svg_xy(p, box):
    (x0, y0), (x1, y1) = box
    s = min((W / 2 - 40) / (x1 - x0), (H - 60) / (y1 - y0))
    return [(20 + (x - x0) * s, H - 30 - (y - y0) * s) for x, y in p]


def path(points, color, width=2.0, dash=None, offset=0.0):
    d = " ".join(f"{'M' if i == 0 else 'L'}{x + offset:.2f},{y:.2f}" for i, (x, y) in enumerate(points))
    extra = f' stroke-dasharray="{dash}"' if dash else ""
    return f'<path d="{d}" fill="none" stroke="{color}" stroke-width="{width}"{extra}/>'


def dots(points, color, r=4.0, offset=0.0):
    return "".join(f'<circle cx="{x + offset:.2f}" cy="{y:.2f}" r="{r}" fill="{color}"/>' for x, y in points)


def main(out="docs/curves.svg"):
    P = np.array([[0.0, 0.0], [1.0, 2.2], [3.0, 2.4], [4.0, 0.2]])
    b = lg.BezierCurve(P)
    t = 0.4
    left, right = b.subdivide(t)
    tri = b.de_casteljau(t)
    box = ((-0.2, -0.2), (4.2, 2.6))
    els = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}">',
           '<rect width="100%" height="100%" fill="white"/>']
    # Left panel: curve, control polygon, de Casteljau array, halves.
    for level in tri[1:-1]:
        els.append(path(to_svg_xy(level[:, :2], box), "#bbbbbb", 1.0))
        els.append(dots(to_svg_xy(level[:, :2], box), "#999999", 2.5))
    els.append(path(to_svg_xy(P, box), "#888888", 1.2, dash="5,4"))
    els.append(dots(to_svg_xy(P, box), "#444444"))
    ts = np.linspace(0, 1, 200)
    els.append(path(to_svg_xy(left.evaluate(ts)[:, :2], box), "#d62728", 3.0))
    els.append(path(to_svg_xy(right.evaluate(ts)[:, :2], box), "#1f77b4", 3.0))
    els.append(path(to_svg_xy(left.control_points[:, :2], box), "#d62728", 1.0, dash="2,3"))
    els.append(path(to_svg_xy(right.control_points[:, :2], box), "#1f77b4", 1.0, dash="2,3"))
    els.append(dots(to_svg_xy(tri[-1][:, :2], box), "black", 5.0))
    els.append('<text x="20" y="20" font-family="sans-serif" font-size="14">'
               'cubic Bezier, control polygon, de Casteljau at t = 0.4</text>')
    # Right panel: NURBS circle and its control polygon (weights 1, sqrt(2)/2).
    c = lg.circle([2.0, 1.2, 0.0], 1.1)
    cbox = box
    off = W / 2
    els.append(path(to_svg_xy(c.control_points[:, :2], cbox), "#888888", 1.2, dash="5,4", offset=off))
    els.append(dots(to_svg_xy(c.control_points[:, :2], cbox), "#444444", offset=off))
    pts, _ = c.polyline(1e-4)
    els.append(path(to_svg_xy(pts[:, :2], cbox), "#2ca02c", 3.0, offset=off))
    els.append(f'<text x="{20 + off}" y="20" font-family="sans-serif" font-size="14">'
               'exact NURBS circle (9 control points)</text>')
    els.append("</svg>")
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Path(out).write_text("\n".join(els) + "\n")
    return b, left, right, c


if __name__ == "__main__":
    main(*(sys.argv[1:2] or []))
