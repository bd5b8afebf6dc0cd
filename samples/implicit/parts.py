"""Sample implicit parts: builds six solids with the Python API, prints their
volume (adaptive octree integration) and bounds (interval arithmetic), and
renders them by ray casting (libgeom's ray_hit, Lambert shading) into one PNG.

Usage: python samples/implicit/parts.py [output.png] [tile_pixels]
       (default docs/images/implicit_parts.png, 240; volumes to a relative 2e-3)
Returns {name: (solid, volume)} so that tests can check the figures.
"""

import math
import struct
import sys
import zlib
from pathlib import Path

import numpy as np

import libgeom as lg


def sample_parts():
    """The parts, each a libgeom.Solid."""
    # The benchmark part: a box minus a sphere, plus a pin along z.
    part = (lg.box(2.0) - lg.sphere(1.3)) | lg.cylinder(0.4, 3.0)
    # A bracket: two plates blended with a fillet, a hole through the base.
    plate = lg.box([2.0, 1.2, 0.3], center=[0, 0, -0.45])
    wall = lg.box([0.3, 1.2, 1.2], center=[-0.85, 0, 0.15])
    hole = lg.cylinder(0.25).translate([0.35, 0, 0])
    bracket = lg.smooth_union(plate, wall, 0.25) - hole
    # A blobby molecule: point and segment skeletons, Wyvill falloff.
    molecule = lg.blobby(
        [
            ("point", [0, 0, 0], 1.1),
            ("point", [0.9, 0.5, 0], 0.8),
            ("point", [-0.9, 0.5, 0.2], 0.8),
            {"segment": [[0, 0, 0], [0, -1.0, 0.4]], "radius": 0.55},
        ],
        falloff="wyvill",
        iso=0.3,
    )
    # A gyroid sheet clipped by a sphere.
    lattice = lg.gyroid(1.0, 0.25) & lg.sphere(1.2)
    # A polar array of capsules around a torus.
    ring = lg.torus(1.0, 0.18) | lg.polar_array(lg.capsule([1, 0, -0.5], [1, 0, 0.5], 0.12), 8)
    # A user-written field: a twisted superellipsoid-like shape.
    x, y, z = lg.x, lg.y, lg.z
    c, s = lg.cos(0.8 * z), lg.sin(0.8 * z)
    u, v = c * x - s * y, s * x + c * y
    twisted = lg.solid(
        lg.pow(lg.abs(u), 4) + lg.pow(lg.abs(v / 0.6), 4) + lg.pow(lg.abs(z / 1.2), 4) - 1
    ) & lg.box(2.6)
    return {
        "part": part,
        "bracket": bracket,
        "molecule": molecule,
        "gyroid_ball": lattice,
        "ring": ring,
        "twisted": twisted,
    }


def render(solid, size, eye=(3.2, -4.0, 2.6), target=(0, 0, 0), fov=34.0):
    """Grey-level image (size × size, floats in [0, 1]) of a solid by ray casting."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    fwd = target - eye
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, [0, 0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    h = math.tan(math.radians(fov) / 2)
    s = (np.arange(size) + 0.5) / size * 2 - 1
    u, v = np.meshgrid(s * h, -s * h)
    d = fwd + u.reshape(-1, 1) * right + v.reshape(-1, 1) * up
    o = np.broadcast_to(eye, d.shape)
    t, _, n = solid.ray_hit(o, d, tolerance=1e-6)
    light = np.array([0.4, -0.7, 0.6])
    light /= np.linalg.norm(light)
    shade = 0.25 + 0.75 * np.clip(n @ light, 0, 1)
    img = np.where(np.isfinite(t), shade, 1.0)
    return img.reshape(size, size)


def write_png(path, rgb):
    """8-bit RGB PNG from an (h, w, 3) array in [0, 1] (zlib only)."""
    h, w, _ = rgb.shape
    data = (np.clip(rgb, 0, 1) * 255 + 0.5).astype(np.uint8)
    raw = b"".join(b"\x00" + data[r].tobytes() for r in range(h))

    def chunk(kind, payload):
        return (
            struct.pack(">I", len(payload))
            + kind
            + payload
            + struct.pack(">I", zlib.crc32(kind + payload) & 0xFFFFFFFF)
        )

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    Path(path).write_bytes(png)


def main(out="docs/images/implicit_parts.png", tile=240, tolerance=2e-3):
    parts = sample_parts()
    tints = [
        (0.55, 0.7, 0.95),
        (0.95, 0.7, 0.45),
        (0.6, 0.9, 0.6),
        (0.9, 0.6, 0.8),
        (0.85, 0.85, 0.5),
        (0.6, 0.85, 0.9),
    ]
    tiles, result = [], {}
    for (name, solid), tint in zip(parts.items(), tints):
        volume = solid.volume(tolerance=tolerance)
        lo, hi, _bounded = solid.bounds()
        result[name] = (solid, volume)
        print(
            f"{name:12s} volume {volume:8.4f}  bounds {np.round(lo, 3)} .. {np.round(hi, 3)}  "
            f"tape {len(lg.compile(solid))} instructions"
        )
        g = render(solid, tile)
        tiles.append(np.where(g[..., None] < 1.0, g[..., None] * np.array(tint), 1.0))
    rows = [np.concatenate(tiles[i : i + 3], axis=1) for i in range(0, len(tiles), 3)]
    write_png(out, np.concatenate(rows, axis=0))
    print(f"wrote {out}")
    return result


if __name__ == "__main__":
    main(
        sys.argv[1] if len(sys.argv) > 1 else "docs/images/implicit_parts.png",
        int(sys.argv[2]) if len(sys.argv) > 2 else 240,
    )
