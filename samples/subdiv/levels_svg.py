"""Picture of subdivision levels: a cage and its Catmull-Clark (or Loop)
refinements, drawn as orthographic shaded wireframes side by side in an SVG.

    python samples/subdiv/levels_svg.py [-o docs/images/subdiv_levels.svg]
                                        [--cage samples/subdiv/creased_cube.obj]

Each panel projects the mesh orthographically along a fixed view direction,
culls back faces, sorts the rest back to front (painter's algorithm: enough
for these convex-ish shapes) and shades each face by its normal. The last
panel is the limit surface (SubdivisionSurface.tessellate), drawn without
edges.
"""

import argparse
import pathlib

import numpy as np

import libgeom as lg

HERE = pathlib.Path(__file__).resolve().parent


def view_matrix(azimuth=35.0, elevation=25.0):
    a, e = np.radians(azimuth), np.radians(elevation)
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, np.cos(e), -np.sin(e)], [0, np.sin(e), np.cos(e)]])
    # camera looks along -y after the rotation; screen x = world x, screen y = z
    return rx @ rz


def polygons_of(vertices, sizes, indices):
    out, off = [], 0
    for n in sizes:
        out.append(indices[off : off + n])
        off += n
    return out


def panel(vertices, faces, origin, scale, edges=True):
    """SVG polygons of one mesh; faces is a list of index arrays."""
    R = view_matrix()
    p = vertices @ R.T
    light = np.array([-0.4, -0.8, 0.5])
    light /= np.linalg.norm(light)
    items = []
    for f in faces:
        q = p[f]
        n = np.cross(q[1] - q[0], q[2] - q[0])
        if len(f) > 3:
            n = sum(np.cross(q[k] - q[0], q[k + 1] - q[0]) for k in range(1, len(f) - 1))
        if n[1] >= 0:  # facing away (the camera looks along +y)
            continue
        n = n / np.linalg.norm(n)
        shade = 0.35 + 0.6 * max(0.0, float(n @ light))
        depth = q[:, 1].mean()
        items.append((depth, q, shade))
    items.sort(key=lambda t: -t[0])  # far first
    out = []
    for _, q, shade in items:
        pts = " ".join(f"{origin[0] + scale * x:.2f},{origin[1] - scale * z:.2f}" for x, _, z in q)
        g = int(255 * shade)
        fill = f"rgb({int(g * 0.85)},{int(g * 0.9)},{g})"
        stroke = (
            'stroke="#223" stroke-width="0.6"' if edges else f'stroke="{fill}" stroke-width="0.3"'
        )
        out.append(f'<polygon points="{pts}" fill="{fill}" {stroke}/>')
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "-o", "--output", default=str(HERE.parents[1] / "docs" / "images" / "subdiv_levels.svg")
    )
    ap.add_argument("--cage", default=str(HERE / "creased_cube.obj"))
    ap.add_argument("--scheme", default="catmark")
    ap.add_argument("--levels", type=int, default=3)
    args = ap.parse_args()

    s = lg.SubdivisionSurface.from_file(args.cage, scheme=args.scheme)
    meshes = []
    for level in range(args.levels + 1):
        v, sizes, idx = s.refine_polygons(level)
        meshes.append((f"level {level}" if level else "cage", v, polygons_of(v, sizes, idx), True))
    lim = s.tessellate(per_face=16)
    meshes.append(("limit surface", lim.vertices, list(lim.faces), False))

    size, pad = 200, 10
    extent = max(np.abs(m[1] @ view_matrix().T).max() for m in meshes)
    scale = (size / 2 - pad) / extent
    width = size * len(meshes)
    body = []
    for k, (title, v, faces, edges) in enumerate(meshes):
        cx, cy = size * k + size / 2, size / 2 + 8
        body += panel(v, faces, (cx, cy), scale, edges)
        body.append(
            f'<text x="{cx:.1f}" y="{size + 14}" text-anchor="middle" font-family="sans-serif" '
            f'font-size="13">{title}</text>'
        )
    svg = (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{size + 24}" '
        f'viewBox="0 0 {width} {size + 24}">\n<rect width="100%" height="100%" fill="white"/>\n'
        + "\n".join(body)
        + "\n</svg>\n"
    )
    out = pathlib.Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(svg)
    print(
        f"wrote {out}: {len(meshes)} panels, {sum(1 for line in body if line.startswith('<polygon'))} polygons"
    )


if __name__ == "__main__":
    main()
