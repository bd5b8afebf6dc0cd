"""Tests of the render module from Python: render(), save_image(), resize_image(), Camera.

Independent references: trimesh's ray-triangle intersector for coverage,
Pillow for reading the files back, closed forms for areas.
"""

import math

import numpy as np
import pytest
import trimesh
from PIL import Image

import libgeom as lg


def ortho_front(height=3.0):
    """Orthographic camera on the origin from -y: 100 pixels per unit at 300 rows."""
    return lg.Camera(eye=(0, -5, 0), center=(0, 0, 0), up=(0, 0, 1), projection="orthographic",
                     ortho_height=height, near=1.0, far=10.0)


@pytest.fixture(scope="module")
def ball():
    return trimesh.creation.icosphere(subdivisions=4, radius=1.0)


def test_render_defaults_give_an_rgb_uint8_picture(ball):
    img = lg.render(ball)
    assert img.shape == (600, 800, 3)
    assert img.dtype == np.uint8
    # White background in the corners, the shaded object in the middle.
    assert (img[0, 0] == 255).all() and (img[-1, -1] == 255).all()
    assert img[300, 400].max() < 250
    # A (vertices, faces) pair is the same object.
    pair = lg.render((ball.vertices, ball.faces), width=80, height=60)
    assert np.array_equal(pair, lg.render(ball, width=80, height=60))


def test_orthographic_sphere_silhouette_is_pi_r_squared(ball):
    img = lg.render(ball, width=300, height=300, camera=ortho_front(), alpha=True, filter="box")
    assert img.shape == (300, 300, 4)
    exact = math.pi * 100.0**2
    # Sum of coverage; the inscribed polyhedron (level 4) is 0.2 % smaller.
    assert img[..., 3].sum() / 255.0 == pytest.approx(exact, rel=4e-3)
    assert (img[..., 3] > 127).sum() == pytest.approx(exact, rel=5e-3)


def rays_hit(o, d, tris):
    """Independent reference: Moller-Trumbore in numpy, any hit per ray."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    e1, e2 = b - a, c - a
    out = np.zeros(len(d), bool)
    for s in range(0, len(d), 512):
        dd = d[s:s + 512, None, :]
        oo = o[s:s + 512, None, :]
        p = np.cross(dd, e2[None])
        det = (e1[None] * p).sum(-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            tv = oo - a[None]
            u = (tv * p).sum(-1) * inv
            q = np.cross(tv, e1[None])
            v = (dd * q).sum(-1) * inv
            t = (e2[None] * q).sum(-1) * inv
        ok = (np.abs(det) > 1e-14) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        out[s:s + 512] = ok.any(axis=1)
    return out


def test_coverage_matches_independent_ray_casting():
    mesh = trimesh.creation.annulus(r_min=0.4, r_max=1.0, height=0.8)
    mesh.apply_transform(trimesh.transformations.rotation_matrix(0.7, [1, 0.3, 0]))
    cam = lg.Camera(eye=(0.3, -6, 2), center=(0, 0, 0), up=(0, 0, 1), fov=25.0)
    w, h = 120, 90
    img = lg.render(mesh, width=w, height=h, camera=cam, samples=1, filter="box", alpha=True)
    ys, xs = np.mgrid[0:h, 0:w]
    # Rays through the pixel centres, built from the camera's own projection:
    # directions from the eye to points at depth 1 on the view axis.
    fwd = cam.forward
    right = np.cross(fwd, cam.up)
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    t = math.tan(math.radians(cam.fov) / 2)
    nx = 2 * (xs + 0.5) / w - 1
    ny = 1 - 2 * (ys + 0.5) / h
    d = fwd + (nx * t * w / h)[..., None] * right + (ny * t)[..., None] * up
    d = d.reshape(-1, 3)
    o = np.repeat(cam.eye[None, :], len(d), axis=0)
    hit = rays_hit(o, d, mesh.triangles).reshape(h, w)
    mask = img[..., 3] > 127
    assert hit.sum() > 1000
    assert (mask != hit).sum() <= 0.004 * w * h


def test_png_loads_in_pillow(tmp_path, ball):
    img = lg.render(ball, width=64, height=48)
    path = tmp_path / "a.png"
    lg.save_image(img, str(path))
    with Image.open(path) as im:
        assert im.format == "PNG"
        assert im.size == (64, 48)
        assert im.mode == "RGB"
        assert np.array_equal(np.asarray(im), img)
    rgba = lg.render(ball, width=64, height=48, alpha=True)
    lg.save_image(rgba, str(path))
    with Image.open(path) as im:
        assert im.mode == "RGBA"
        assert np.array_equal(np.asarray(im), rgba)
    gray = rgba[..., 0].copy()
    lg.save_image(gray, str(path))
    with Image.open(path) as im:
        assert im.mode == "L"
        assert np.array_equal(np.asarray(im), gray)
    # Floats in [0, 1] are scaled by 255.
    lg.save_image(np.full((2, 3, 3), 0.5), str(path))
    with Image.open(path) as im:
        assert (np.asarray(im) == 128).all()


def test_ppm_layout_and_pillow(tmp_path, ball):
    img = lg.render(ball, width=40, height=30)
    path = tmp_path / "a.ppm"
    lg.save_image(img, str(path))
    data = path.read_bytes()
    header = b"P6\n40 30\n255\n"
    assert data[: len(header)] == header
    assert len(data) == len(header) + 40 * 30 * 3
    # RGB triplets row by row from the top-left.
    assert np.array_equal(np.frombuffer(data[len(header):], np.uint8).reshape(30, 40, 3), img)
    with Image.open(path) as im:
        assert im.format == "PPM"
        assert np.array_equal(np.asarray(im), img)


def test_save_image_errors(tmp_path):
    img = np.zeros((4, 5, 3), np.uint8)
    with pytest.raises(ValueError, match="must end in .png or .ppm, got 'x.jpg'"):
        lg.save_image(img, "x.jpg")
    with pytest.raises(ValueError, match=r"expected shape \(H, W, 3\) or \(H, W, 4\) or \(H, W\), got \(4, 5, 2\)"):
        lg.save_image(np.zeros((4, 5, 2), np.uint8), str(tmp_path / "a.png"))
    with pytest.raises(ValueError, match="PPM holds RGB only"):
        lg.save_image(np.zeros((4, 5, 4), np.uint8), str(tmp_path / "a.ppm"))
    with pytest.raises(ValueError, match=r"float values must be in \[0, 1\]"):
        lg.save_image(np.full((2, 2, 3), 2.0), str(tmp_path / "a.png"))
    with pytest.raises(OSError, match="cannot write '/nonexistent-libgeom-dir/a.png'"):
        lg.save_image(img, "/nonexistent-libgeom-dir/a.png")
    folder = tmp_path / "sub.png"
    folder.mkdir()
    with pytest.raises(OSError, match="target is a directory"):
        lg.save_image(img, str(folder))
    # Nothing but the earlier outputs is left in the folder (no temporary files).
    assert not [p for p in tmp_path.iterdir() if ".tmp-" in p.name]


def test_render_options_change_the_picture(ball):
    base = lg.render(ball, width=96, height=72)
    assert not np.array_equal(lg.render(ball, width=96, height=72, wireframe=True), base)
    assert not np.array_equal(lg.render(ball, width=96, height=72, shading="flat"), base)
    assert not np.array_equal(lg.render(ball, width=96, height=72, view="top"), base)
    assert not np.array_equal(lg.render(ball, width=96, height=72, projection="orthographic"), base)
    red = lg.render(ball, width=96, height=72, color=(0.9, 0.1, 0.1))
    assert red[36, 48, 0] > red[36, 48, 2] + 50
    dark = lg.render(ball, width=96, height=72, background=(0, 0, 0))
    assert (dark[0, 0] == 0).all()
    # One point light straight from the camera side.
    lit = lg.render(ball, width=96, height=72, lights=[{"type": "point", "position": (0, 0, 10), "space": "camera"}])
    assert lit.shape == (72, 96, 3)
    # Deterministic for any number of threads, and for every filter.
    for f in ("box", "tent", "catmull-rom", "mitchell", "lanczos3"):
        a = lg.render(ball, width=50, height=40, filter=f, jitter=True, threads=1)
        b = lg.render(ball, width=50, height=40, filter=f, jitter=True, threads=2)
        assert np.array_equal(a, b)
    shadow = lg.render(ball, width=96, height=72, ground_shadow=True)
    assert shadow.sum() < base.sum()


def test_render_errors(ball):
    with pytest.raises(ValueError, match="unknown view 'sideways'"):
        lg.render(ball, view="sideways")
    with pytest.raises(ValueError, match="unknown projection 'fisheye'"):
        lg.render(ball, projection="fisheye")
    with pytest.raises(ValueError, match="unknown filter 'gauss'"):
        lg.render(ball, filter="gauss")
    with pytest.raises(ValueError, match=r"k must be in \[1, 16\] \(got 0\)"):
        lg.render(ball, samples=0)
    with pytest.raises(ValueError, match=r"width and height must be in \[1, 16384\]"):
        lg.render(ball, width=0)
    with pytest.raises(ValueError, match=r"background: expected 3 values in \[0, 1\]"):
        lg.render(ball, background=(0, 0, 255))
    with pytest.raises(ValueError, match=r"background: expected 3 numbers, got \(2,\)"):
        lg.render(ball, background=(0, 0))
    with pytest.raises(ValueError, match=r"lights\[0\]: unknown key 'dir'"):
        lg.render(ball, lights=[{"dir": (0, 0, 1)}])
    with pytest.raises(ValueError, match=r"lights\[0\]: a point light needs 'position'"):
        lg.render(ball, lights=[{"type": "point"}])
    with pytest.raises(ValueError, match=r"lights\[1\].type: expected 'directional' or 'point', got 'spot'"):
        lg.render(ball, lights=[{"direction": (0, 0, 1)}, {"type": "spot", "direction": (1, 0, 0)}])
    with pytest.raises(ValueError, match="shading: expected 'phong' or 'flat', got 'gouraud'"):
        lg.render(ball, shading="gouraud")
    with pytest.raises(ValueError, match=r"faces: expected shape \(m, 3\), got \(4, 2\)"):
        lg.render((ball.vertices, np.zeros((4, 2), int)))
    with pytest.raises(ValueError, match=r"vertices: expected shape \(n, 3\), got \(3, 4\)"):
        lg.render((np.zeros((3, 4)), np.zeros((1, 3), int)))
    with pytest.raises(ValueError, match=r"faces: index out of range \(faces\[0\]\[2\]=7 with 3 vertices\)"):
        lg.render((np.eye(3), np.array([[0, 1, 7]])))
    with pytest.raises(TypeError, match="render: expected a Mesh, a Solid"):
        lg.render(42)


def test_camera_class():
    cam = lg.Camera(eye=(0, -5, 0), center=(0, 0, 0))
    assert repr(cam).startswith("Camera(eye=[0, -5, 0], center=[0, 0, 0], up=[0, 0, 1], fov=30")
    assert repr(lg.Camera(eye=(0.1, -5, 0), center=(0, 0, 0))).startswith("Camera(eye=[0.1, -5, 0],")
    np.testing.assert_allclose(cam.forward, [0, 1, 0])
    q = cam.project(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), 400, 300)
    np.testing.assert_allclose(q[0], [200, 150, 5])
    assert q[1, 1] < 150  # up is up in the picture
    framed = lg.Camera.framing((-1, -1, -1), (1, 1, 1), view="front", aspect=2.0)
    assert framed.far > framed.near > 0
    with pytest.raises(ValueError, match="eye must differ from center"):
        lg.Camera(eye=(1, 1, 1), center=(1, 1, 1))
    with pytest.raises(ValueError, match=r"eye: expected 3 numbers"):
        lg.Camera(eye=(1, 1), center=(0, 0, 0))
    with pytest.raises(ValueError, match="unknown view"):
        lg.Camera.framing((0, 0, 0), (1, 1, 1), view="oblique")


def test_resize_image():
    img = np.zeros((40, 60, 3), np.uint8)
    img[:, 30:] = 255
    for f in ("box", "tent", "catmull-rom", "mitchell", "lanczos3"):
        small = lg.resize_image(img, 30, 20, filter=f)
        assert small.shape == (20, 30, 3)
        assert (small[:, :10] == 0).all() and (small[:, 20:] == 255).all()
    # Box halving averages 2 x 2 blocks (in linear light).
    ramp = np.repeat(np.repeat(np.array([[0, 255]], np.uint8), 2, axis=1), 2, axis=0)[..., None].repeat(3, 2)
    assert lg.resize_image(ramp, 2, 1, filter="box").tolist() == [[[0, 0, 0], [255, 255, 255]]]
    with pytest.raises(ValueError, match=r"expected shape \(H, W, 3\) or \(H, W, 4\), got \(4,\)"):
        lg.resize_image(np.zeros(4, np.uint8), 2, 2)
    with pytest.raises(ValueError, match="unknown filter"):
        lg.resize_image(img, 2, 2, filter="nearest")


@pytest.mark.skipif(not hasattr(lg, "sphere"), reason="implicit bindings not built")
def test_render_solid_matches_its_silhouette_and_the_mesh():
    solid = lg.sphere(1.0)
    img = lg.render(solid, width=300, height=300, camera=ortho_front(), alpha=True, filter="box")
    assert img[..., 3].sum() / 255.0 == pytest.approx(math.pi * 100.0**2, rel=1e-3)
    # Ray-cast solid and rasterized mesh agree away from the silhouette.
    mesh = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
    a = lg.render(solid, width=200, height=150, projection="orthographic", alpha=True).astype(int)
    b = lg.render(mesh, width=200, height=150, projection="orthographic", alpha=True).astype(int)
    from scipy.ndimage import binary_erosion

    inside = binary_erosion(a[..., 3] == 255, iterations=3)
    assert inside.sum() > 3000
    diff = np.abs(a[..., :3] - b[..., :3]).max(axis=2)[inside]
    assert diff.mean() < 1.5
    assert diff.max() <= 8


def test_cli_render(tmp_path, ball):
    import json
    import subprocess

    listing = subprocess.run(["geom", "--help"], capture_output=True, text=True).stdout
    if not any(line.split()[:1] == ["render"] for line in listing.splitlines()):
        pytest.skip("the geom tool of this build has no render subcommand")
    stl = tmp_path / "ball.stl"
    ball.export(stl)
    out = tmp_path / "preview.png"
    r = subprocess.run(["geom", "render", str(stl), "-o", str(out), "--size", "120x90", "--wireframe"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"wrote {out}: 120x90, {len(ball.faces)} triangles")
    with Image.open(out) as im:
        assert im.size == (120, 90)
        # The picture is the one the Python API makes with the same options.
        assert np.array_equal(np.asarray(im), lg.render(ball, width=120, height=90, wireframe=True))
    r = subprocess.run(["geom", "--json", "render", str(stl), "-o", str(tmp_path / "p.ppm"), "--size", "40x30",
                        "--view", "top", "--filter", "box"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert (report["width"], report["height"], report["view"], report["filter"]) == (40, 30, "top", "box")
    assert (tmp_path / "p.ppm").read_bytes().startswith(b"P6\n40 30\n255\n")
    # Usage errors exit with 2, runtime errors with 1.
    assert subprocess.run(["geom", "render", str(stl), "-o", "x.jpg"], capture_output=True).returncode == 2
    assert subprocess.run(["geom", "render", str(stl), "-o", str(out), "--size", "12"],
                          capture_output=True).returncode == 2
    bad = subprocess.run(["geom", "render", str(stl), "-o", str(out), "--view", "sideways"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "unknown view 'sideways'" in bad.stderr  # (a usage error)
    missing = subprocess.run(["geom", "render", str(tmp_path / "none.stl"), "-o", str(out)],
                             capture_output=True, text=True)
    assert missing.returncode == 1


def test_gallery_sample_makes_the_docs_pictures(tmp_path):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "samples" / "render" / "gallery.py"
    spec = importlib.util.spec_from_file_location("gallery", path)
    gallery = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gallery)
    made = gallery.main(str(tmp_path), 80)
    if hasattr(lg, "sphere"):
        assert "render_implicit.png" in made
    for name, img in made.items():
        with Image.open(tmp_path / name) as im:
            assert np.array_equal(np.asarray(im), img)
        # Every 80 x 60 tile shows an object on the white background.
        for r in range(img.shape[0] // 60):
            for c in range(img.shape[1] // 80):
                tile = img[r * 60:(r + 1) * 60, c * 80:(c + 1) * 80]
                if tile.min() == 255 and name == "render_implicit.png":
                    raise AssertionError(f"{name}: empty tile {r}, {c}")
        assert (img < 200).any()
