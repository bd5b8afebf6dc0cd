"""Pictures for the docs, made by libgeom's own renderer (lg.render).

- render_implicit.png: the six parts of samples/implicit/parts.py, ray cast
  directly from their compiled tapes (shadows on, 4x4 samples, Lanczos-3);
- render_mesh.png: the benchmark part meshed with lg.mesh, rasterized with
  the wireframe drawn over Phong shading and a ground shadow;
- render_subdiv.png: Catmull-Clark limit surfaces of sample cages, cage
  level 0 (flat, wireframe) beside the limit mesh;
- render_curves.png: NURBS curves (circle, interpolated space curve) as tubes.

Each group is made only when the Python API it needs is built.
Usage: python samples/render/gallery.py [output_folder] [tile_width]
       (default docs/images, 320: tiles are tile_width x 3/4 tile_width)
Returns {file name: (H, W, 3) uint8 array} so that tests can check them.
"""

import sys
from pathlib import Path

import numpy as np

import libgeom as lg

ROOT = Path(__file__).resolve().parents[2]


def grid(images, cols):
    """Tile equally sized pictures into rows of `cols`."""
    h, w, c = images[0].shape
    rows = (len(images) + cols - 1) // cols
    out = np.full((rows * h, cols * w, c), 255, np.uint8)
    for i, im in enumerate(images):
        r, k = divmod(i, cols)
        out[r * h:(r + 1) * h, k * w:(k + 1) * w] = im
    return out


def tube(points, radius, segments=16):
    """Triangle mesh of a tube of `radius` around a polyline (parallel-transport frames)."""
    p = np.asarray(points, float)
    t = np.gradient(p, axis=0)
    t /= np.linalg.norm(t, axis=1)[:, None]
    n = np.cross(t[0], [0.0, 0.0, 1.0] if abs(t[0][2]) < 0.9 else [1.0, 0.0, 0.0])
    n /= np.linalg.norm(n)
    normals = [n]
    for i in range(1, len(p)):
        n = n - np.dot(n, t[i]) * t[i]
        n /= np.linalg.norm(n)
        normals.append(n)
    normals = np.array(normals)
    binormals = np.cross(t, normals)
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.cos(a)[None, :, None] * normals[:, None, :] + np.sin(a)[None, :, None] * binormals[:, None, :]
    verts = (p[:, None, :] + radius * ring).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(len(p) - 1), np.arange(segments), indexing="ij")
    v00 = i * segments + j
    v01 = i * segments + (j + 1) % segments
    v10 = (i + 1) * segments + j
    v11 = (i + 1) * segments + (j + 1) % segments
    faces = np.concatenate([np.stack([v00, v10, v11], -1).reshape(-1, 3),
                            np.stack([v00, v11, v01], -1).reshape(-1, 3)])
    return verts, faces


def implicit_parts(tw, th):
    sys.path.insert(0, str(ROOT / "samples" / "implicit"))
    from parts import sample_parts

    return [lg.render(s, width=tw, height=th, view="three-quarter") for s in sample_parts().values()]


def meshed_part(tw, th):
    part = (lg.box(2.0) - lg.sphere(1.3)) | lg.cylinder(0.4, 3.0)
    m = lg.mesh(part, resolution=24)
    return [lg.render(m, width=2 * tw, height=2 * th, view="iso", wireframe=True, ground_shadow=True)]


def subdivision(tw, th):
    pics = []
    for name in ("cube.obj", "creased_cube.obj", "torus.obj"):
        path = ROOT / "samples" / "subdiv" / name
        if not path.exists():
            continue
        surf = lg.SubdivisionSurface.from_file(str(path))
        cage = surf.tessellate(1)
        pics.append(lg.render(cage, width=tw, height=th, shading="flat", wireframe=True))
        pics.append(lg.render(surf.tessellate(12), width=tw, height=th))
    return pics


def curves(tw, th):
    pics = []
    c = lg.circle([0, 0, 0], 1.0)
    pts, _ = c.polyline(1e-3)
    v, f = tube(pts, 0.08)
    pics.append(lg.render((v, f), width=tw, height=th, color=(0.85, 0.45, 0.2)))
    t = np.linspace(0, 4 * np.pi, 9)
    knots = np.stack([np.cos(t), np.sin(t), 0.15 * t], 1)
    spline = lg.interpolate(knots, degree=3)
    pts, _ = spline.polyline(1e-3)
    v, f = tube(pts, 0.06)
    pics.append(lg.render((v, f), width=tw, height=th, color=(0.25, 0.5, 0.85), ground_shadow=True))
    return pics


def main(out_dir=None, tile=320):
    out = Path(out_dir) if out_dir else ROOT / "docs" / "images"
    out.mkdir(parents=True, exist_ok=True)
    tw, th = tile, tile * 3 // 4
    made = {}
    groups = [
        ("render_implicit.png", ("sphere", "solid"), implicit_parts, 3),
        ("render_mesh.png", ("mesh", "box"), meshed_part, 1),
        ("render_subdiv.png", ("SubdivisionSurface",), subdivision, 2),
        ("render_curves.png", ("circle", "interpolate"), curves, 2),
    ]
    for name, needs, make, cols in groups:
        if not all(hasattr(lg, n) for n in needs):
            print(f"skipped {name}: needs lg.{', lg.'.join(needs)}")
            continue
        pics = make(tw, th)
        if not pics:
            continue
        img = grid(pics, cols)
        lg.save_image(img, str(out / name))
        made[name] = img
        print(f"wrote {out / name}: {img.shape[1]}x{img.shape[0]}")
    return made


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None, int(sys.argv[2]) if len(sys.argv) > 2 else 320)
