"""Draws a bicubic Bezier patch (iso-curves), its control mesh and one level
of subdivision at (0.5, 0.5) (four sub-patches and their control meshes), in
an oblique projection, as SVG.

Usage: python samples/surfaces/patch_figure.py [output.svg]   (default docs/surfaces.svg)
Returns the patch and its four sub-patches so tests can check them.
"""

import sys
from pathlib import Path

import numpy as np

import libgeom as lg

W, H = 760, 380
COLORS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd"]


def control_grid():
    i, j = np.meshgrid(np.arange(4.0), np.arange(4.0), indexing="ij")
    z = np.array([[0.0, 0.6, 0.6, 0.0], [0.4, 1.8, 1.2, 0.3], [0.2, 1.0, 1.6, 0.5], [0.0, 0.3, 0.7, 0.1]])
    return np.stack([i, j, z], axis=-1)


def project(p, offset):
    # Oblique view: x to the right and down, y to the right and up, z up.
    x = 40 + offset + 60 * p[..., 0] + 36 * p[..., 1]
    y = H - 70 - 15 * p[..., 0] - 25 * p[..., 1] - 70 * p[..., 2]
    return np.stack([x, y], axis=-1)


def polyline(q, color, width=1.5, dash=None):
    d = " ".join(f"{'M' if k == 0 else 'L'}{x:.2f},{y:.2f}" for k, (x, y) in enumerate(q))
    extra = f' stroke-dasharray="{dash}"' if dash else ""
    return f'<path d="{d}" fill="none" stroke="{color}" stroke-width="{width}"{extra}/>'


def net(grid, color, offset, dash="4,3"):
    els = []
    q = project(grid, offset)
    for i in range(q.shape[0]):
        els.append(polyline(q[i], color, 1.0, dash))
    for j in range(q.shape[1]):
        els.append(polyline(q[:, j], color, 1.0, dash))
    els += [f'<circle cx="{x:.2f}" cy="{y:.2f}" r="2.5" fill="{color}"/>' for x, y in q.reshape(-1, 2)]
    return els


def isolines(patch, color, offset, k=9, width=1.6):
    t = np.linspace(0, 1, 41)
    els = []
    for s in np.linspace(0, 1, k):
        els.append(polyline(project(patch.evaluate(np.full_like(t, s), t), offset), color, width))
        els.append(polyline(project(patch.evaluate(t, np.full_like(t, s)), offset), color, width))
    return els


def main(out="docs/surfaces.svg"):
    p = lg.BezierPatch(control_grid())
    subs = p.subdivide(0.5, 0.5)
    els = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}">',
           '<rect width="100%" height="100%" fill="white"/>']
    els += net(p.control_grid, "#777777", 0)
    els += isolines(p, "#333333", 0)
    els.append('<text x="20" y="20" font-family="sans-serif" font-size="14">bicubic Bezier patch and its control mesh</text>')
    off = W / 2
    for sub, color in zip(subs, COLORS):
        els += net(sub.control_grid, color, off, dash="2,2")
        els += isolines(sub, color, off, k=5, width=1.4)
    els.append(f'<text x="{20 + off}" y="20" font-family="sans-serif" font-size="14">'
               'subdivided at (0.5, 0.5): four sub-patches</text>')
    els.append("</svg>")
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Path(out).write_text("\n".join(els) + "\n")
    return p, subs


if __name__ == "__main__":
    main(*(sys.argv[1:2] or []))
