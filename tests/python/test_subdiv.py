"""Tests of libgeom.SubdivisionSurface from Python, against independent
references: scipy's B-splines for regular regions, trimesh for mesh checks,
closed forms for the cube and the icosahedron."""

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import scipy.interpolate
import scipy.spatial
import trimesh

import libgeom as lg

SAMPLES = pathlib.Path(__file__).resolve().parents[2] / "samples" / "subdiv"

CUBE_V = np.array(
    [[2 * (i & 1) - 1, 2 * ((i >> 1) & 1) - 1, 2 * ((i >> 2) & 1) - 1] for i in range(8)], float
)
CUBE_F = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
CUBE_EDGES = [(a, a | (1 << b)) for a in range(8) for b in range(3) if not a & (1 << b)]


def icosahedron():
    p = (1 + 5**0.5) / 2
    v = np.array(
        [
            [-1, p, 0],
            [1, p, 0],
            [-1, -p, 0],
            [1, -p, 0],
            [0, -1, p],
            [0, 1, p],
            [0, -1, -p],
            [0, 1, -p],
            [p, 0, -1],
            [p, 0, 1],
            [-p, 0, -1],
            [-p, 0, 1],
        ],
        float,
    )
    hull = scipy.spatial.ConvexHull(v)
    faces = []
    for f in hull.simplices:
        a, b, c = v[f]
        faces.append(
            list(f) if np.dot(np.cross(b - a, c - a), a + b + c) > 0 else [f[0], f[2], f[1]]
        )
    return v, np.array(faces)


def to_trimesh(mesh):
    return trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)


def test_cube_counts_follow_v_plus_e_plus_f():
    s = lg.SubdivisionSurface(CUBE_V, CUBE_F)
    assert (s.num_vertices, s.num_edges, s.num_faces) == (8, 12, 6)
    v, e, f = 8, 12, 6
    for level in range(1, 5):
        r = s.refine_cage(level)
        v, e, f = v + e + f, 2 * e + 4 * f, 4 * f
        assert (r.num_vertices, r.num_edges, r.num_faces) == (v, e, f)
    m = s.refine(2)
    assert m.vertices.shape == (98, 3) and m.faces.shape == (192, 3)
    verts, sizes, idx = s.refine_polygons(2)
    assert (
        verts.shape == (98, 3)
        and sizes.shape == (96,)
        and np.all(sizes == 4)
        and idx.shape == (384,)
    )
    t = to_trimesh(m)
    assert t.is_watertight and t.is_winding_consistent and t.volume > 0


def test_cube_limit_is_inside_and_symmetric():
    s = lg.SubdivisionSurface(CUBE_V, CUBE_F)
    m = s.refine(3, limit=True)
    p = m.vertices
    assert np.all(np.abs(p).max(axis=1) < 1.0)
    tree = scipy.spatial.cKDTree(p)
    count = 0
    for perm in ([0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]):
        for signs in range(8):
            flip = np.array([-1 if signs >> k & 1 else 1 for k in range(3)])
            d, _ = tree.query(p[:, perm] * flip)
            assert d.max() < 1e-12
            count += 1
    assert count == 48
    # corner limit from the Catmull-Clark limit mask: (9 + 4 - 1) / 24 = 1/2
    corners = s.refine(0, limit=True).vertices
    np.testing.assert_allclose(np.abs(corners), 0.5, rtol=1e-12)
    # limit normals point outward
    assert np.all(np.einsum("ij,ij->i", m.normals, p) > 0)


def test_regular_region_is_the_bicubic_bspline():
    n = 5
    ii, jj = np.meshgrid(np.arange(n + 1), np.arange(n + 1))
    z = np.sin(1.3 * ii) * np.cos(0.7 * jj) + 0.1 * ii * jj
    verts = np.stack([ii.ravel(), jj.ravel(), z.ravel()], axis=1).astype(float)
    idx = lambda i, j: j * (n + 1) + i
    faces = [
        [idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)]
        for j in range(n)
        for i in range(n)
    ]
    s = lg.SubdivisionSurface(verts, faces)
    # face (2, 2) = the uniform bicubic B-spline over control rows/cols 1..4:
    # with knots 0..7 on the 4 local control points, [3, 4] is the span of face (2, 2).
    ctrl = verts.reshape(n + 1, n + 1, 3)[1:5, 1:5]  # [j, i]
    knots = np.arange(8.0)
    us, vs = np.meshgrid(np.linspace(0, 1, 9), np.linspace(0, 1, 9))
    us, vs = us.ravel(), vs.ravel()
    pos, nrm, du, dv = s.limit_points(np.full(us.size, 2 * n + 2), us, vs, derivatives=True)
    for k, (u, v) in enumerate(zip(us, vs)):
        bu = np.array(
            [
                scipy.interpolate.BSpline.basis_element(knots[i : i + 5], extrapolate=False)(3 + u)
                for i in range(4)
            ]
        )
        bv = np.array(
            [
                scipy.interpolate.BSpline.basis_element(knots[j : j + 5], extrapolate=False)(3 + v)
                for j in range(4)
            ]
        )
        bu, bv = np.nan_to_num(bu), np.nan_to_num(bv)
        want = np.einsum("j,i,jic->c", bv, bu, ctrl)
        np.testing.assert_allclose(pos[k], want, atol=1e-12)
    # derivatives: central differences of the positions
    h = 1e-6
    p1, _ = s.limit_points(np.full(1, 12), np.array([0.4 + h]), np.array([0.3]))
    p0, _ = s.limit_points(np.full(1, 12), np.array([0.4 - h]), np.array([0.3]))
    _, n1, du1, dv1 = s.limit_points([12], [0.4], [0.3], derivatives=True)
    np.testing.assert_allclose((p1 - p0)[0] / (2 * h), du1[0], atol=1e-6)
    np.testing.assert_allclose(
        n1[0], np.cross(du1[0], dv1[0]) / np.linalg.norm(np.cross(du1[0], dv1[0]))
    )
    assert nrm.shape == pos.shape == du.shape == dv.shape == (81, 3)


def test_sharp_cube_stays_a_cube_and_semi_sharp_is_sharp_for_s_levels():
    sharp = lg.SubdivisionSurface(CUBE_V, CUBE_F, creases=[(a, b, np.inf) for a, b in CUBE_EDGES])
    t = sharp.tessellate(per_face=6)
    np.testing.assert_allclose(np.abs(t.vertices).max(axis=1), 1.0, atol=1e-12)
    assert to_trimesh(t).volume == pytest.approx(8.0, rel=1e-12)
    for s_value in (1, 2):
        semi = lg.SubdivisionSurface(
            CUBE_V, CUBE_F, creases=[(a, b, s_value) for a, b in CUBE_EDGES]
        )
        for level in range(1, s_value + 2):
            d = np.abs(semi.refine(level).vertices - sharp.refine(level).vertices).max()
            assert (d < 1e-14) if level <= s_value else (d > 1e-3)


def test_loop_icosahedron_converges_toward_a_sphere():
    v, f = icosahedron()
    s = lg.SubdivisionSurface(v, f, scheme="loop")
    assert s.scheme == "loop"

    def spread(m):
        pts = np.vstack([m.vertices, m.vertices[m.faces].mean(axis=1)])
        r = np.linalg.norm(pts, axis=1)
        return (r.max() - r.min()) / r.mean()

    spreads = [spread(s.refine(level)) for level in range(6)]
    assert all(b < a for a, b in zip(spreads, spreads[1:]))
    limit = s.tessellate(per_face=16)
    r = np.linalg.norm(limit.vertices, axis=1)
    assert (r.max() - r.min()) / r.mean() < spreads[-1] < 0.012
    t = to_trimesh(limit)
    assert t.is_watertight and t.is_winding_consistent and t.euler_number == 2


def test_tessellation_of_samples_is_watertight():
    for name, scheme, euler in (
        ("cube.obj", "catmark", 2),
        ("torus.obj", "catmark", 0),
        ("prism.obj", "catmark", 2),
        ("creased_cube.obj", "catmark", 2),
        ("icosahedron.obj", "loop", 2),
    ):
        s = lg.SubdivisionSurface.from_file(str(SAMPLES / name), scheme=scheme)
        for mesh in (s.tessellate(per_face=4), s.refine(2, limit=True)):
            t = to_trimesh(mesh)
            assert t.is_watertight and t.is_winding_consistent, name
            assert t.volume > 0 and t.euler_number == euler, name
    creased = lg.SubdivisionSurface.from_file(str(SAMPLES / "creased_cube.obj"))
    assert creased.creases.shape == (8, 3) and creased.corners.shape == (1, 2)


def test_face_formats_and_tags():
    sizes = np.full(6, 4)
    a = lg.SubdivisionSurface(CUBE_V, (sizes, np.ravel(CUBE_F)))
    b = lg.SubdivisionSurface(CUBE_V, np.array(CUBE_F))
    c = lg.SubdivisionSurface(CUBE_V, CUBE_F)
    for s in (a, b):
        np.testing.assert_array_equal(s.refine(2).vertices, c.refine(2).vertices)
    np.testing.assert_array_equal(a.face_sizes, sizes)
    np.testing.assert_array_equal(a.face_indices, np.ravel(CUBE_F))
    d = lg.SubdivisionSurface(CUBE_V, CUBE_F, corners=[(7, 10.0)], holes=[0])
    assert d.refine(1).faces.shape == (5 * 4 * 2, 3)
    np.testing.assert_allclose(d.limit_points([1], [1.0], [1.0])[0][0], [1, 1, 1], atol=1e-12)
    with pytest.raises(ValueError, match="face 0 .* has no limit surface"):
        d.limit_points([0], [0.5], [0.5])
    assert "SubdivisionSurface(scheme='catmark', vertices=8, faces=6, edges=12" in repr(c)
    assert "Mesh(" in repr(c.refine(1))


def test_uvs_are_face_varying():
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    s = lg.SubdivisionSurface(v, [[0, 1, 2, 3]], uvs=v[:, :2], uv_interpolation="all")
    m = s.refine(2)
    assert m.uvs.shape == (25, 2)
    np.testing.assert_allclose(np.sort(np.unique(np.round(m.uvs[:, 0] * 4))), np.arange(5))


def test_from_mesh():
    v, f = icosahedron()
    tm = lg.SubdivisionSurface(v, f, scheme="loop").refine(0)
    s = lg.SubdivisionSurface.from_mesh(tm, scheme="loop")
    assert s.num_faces == 20 and s.num_edges == 30


def test_errors_name_the_argument_and_values():
    with pytest.raises(ValueError, match=r"vertices: expected shape \(n, 3\), got \(8, 2\)"):
        lg.SubdivisionSurface(CUBE_V[:, :2], CUBE_F)
    with pytest.raises(
        ValueError, match="scheme: expected one of 'catmark', 'loop', 'bilinear', got 'doo'"
    ):
        lg.SubdivisionSurface(CUBE_V, CUBE_F, scheme="doo")
    with pytest.raises(ValueError, match="boundary: expected one of"):
        lg.SubdivisionSurface(CUBE_V, CUBE_F, boundary="sharp")
    with pytest.raises(
        ValueError, match=r"face index out of range \(face_indices\[3\] = 9 >= 8 positions\)"
    ):
        lg.SubdivisionSurface(CUBE_V, [[0, 1, 2, 9]])
    with pytest.raises(
        ValueError, match=r"every face needs at least 3 vertices \(face_sizes\[0\] = 2\)"
    ):
        lg.SubdivisionSurface(CUBE_V, [[0, 1]])
    with pytest.raises(ValueError, match="positions must be finite"):
        lg.SubdivisionSurface(np.full((4, 3), np.nan), [[0, 1, 2, 3]])
    with pytest.raises(
        ValueError, match=r"the Loop scheme needs a triangle cage \(face 0 has 4 vertices\)"
    ):
        lg.SubdivisionSurface(CUBE_V, CUBE_F, scheme="loop")
    with pytest.raises(ValueError, match=r"creases: expected shape \(n, 3\), got \(1, 2\)"):
        lg.SubdivisionSurface(CUBE_V, CUBE_F, creases=[(0, 1)])
    with pytest.raises(
        ValueError, match=r"a crease must be an edge of the cage \(creases\[0\] = \(0, 7\) is not\)"
    ):
        lg.SubdivisionSurface(CUBE_V, CUBE_F, creases=[(0, 7, 1.0)])
    with pytest.raises(ValueError, match="faces: expected a list of index lists"):
        lg.SubdivisionSurface(CUBE_V, 5)
    with pytest.raises(ValueError, match="uvs: without uv_faces, expected one uv per vertex"):
        lg.SubdivisionSurface(CUBE_V, CUBE_F, uvs=np.zeros((3, 2)))
    s = lg.SubdivisionSurface(CUBE_V, CUBE_F)
    with pytest.raises(ValueError, match=r"u: expected shape \(2,\) like face_ids, got \(3,\)"):
        s.limit_points([0, 1], [0.1, 0.2, 0.3], [0.1, 0.2])
    with pytest.raises(
        ValueError, match=r"\(u, v\) must lie in \[0, 1\]\^2 \(point 1: u = 2, v = 0.5\)"
    ):
        s.limit_points([0, 1], [0.1, 2.0], [0.1, 0.5])
    with pytest.raises(ValueError, match=r"face_ids: indices must be in \[0, 2\^32 - 1\), got -1"):
        s.limit_points([-1], [0.1], [0.1])
    with pytest.raises(ValueError, match=r"refine: level must be in \[0, 10\] \(got 11\)"):
        s.refine(11)
    with pytest.raises(ValueError, match=r"per_face must be >= 1 \(got 0\)"):
        s.tessellate(per_face=0)
    with pytest.raises(OSError, match="cannot open"):
        lg.SubdivisionSurface.from_file("/nonexistent/cage.obj")


def test_cli_subdiv(tmp_path):
    out = tmp_path / "smooth.stl"
    r = subprocess.run(
        ["geom", "subdiv", str(SAMPLES / "cube.obj"), "-o", str(out), "--levels", "3", "--limit"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(
        f"wrote {out}: 386 vertices, 768 triangles (catmark, 3 levels, limit), closed, manifold"
    )
    t = trimesh.load(out)
    assert t.is_watertight and len(t.faces) == 768
    r = subprocess.run(
        [
            "geom",
            "--json",
            "subdiv",
            str(SAMPLES / "icosahedron.obj"),
            "-o",
            str(tmp_path / "i.obj"),
            "--scheme",
            "loop",
            "--levels",
            "2",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["result"]["faces"] == 320 and rep["result"]["closed"] and rep["cage"]["edges"] == 30
    r = subprocess.run(
        ["geom", "subdiv", str(SAMPLES / "cube.obj"), "-o", str(out), "--scheme", "loop"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 1 and "the Loop scheme needs a triangle cage" in r.stderr
    r = subprocess.run(
        ["geom", "subdiv", str(SAMPLES / "cube.obj"), "-o", str(out), "--levels", "12"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 2


def grid_cage(n):
    """An n x n grid of unit quads in the plane z = 0 (an open cage)."""
    v = np.array([[i, j, 0.0] for j in range(n + 1) for i in range(n + 1)])
    f = [
        [j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i]
        for j in range(n)
        for i in range(n)
    ]
    return v, f


def test_refined_face_count_matches_refinement():
    # Mixed cage: a square pyramid (one quad, four triangles) under Catmull-Clark.
    pyramid = lg.SubdivisionSurface(
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 1]],
        [[0, 3, 2, 1], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]],
    )
    v, t = icosahedron()
    cases = [
        lg.SubdivisionSurface(CUBE_V, CUBE_F),
        pyramid,
        lg.SubdivisionSurface(v, t, scheme="loop"),
        lg.SubdivisionSurface(*grid_cage(3), scheme="bilinear"),
    ]
    for s in cases:
        for level in range(4):
            _, sizes, _ = s.refine_polygons(level)
            assert s.refined_face_count(level) == len(sizes), (s.scheme, level)
    # Closed forms: 6 * 4^L quads of a cube, 20 * 4^L triangles of an icosahedron.
    assert cases[0].refined_face_count(10) == 6 * 4**10
    assert cases[2].refined_face_count(10) == 20 * 4**10
    with pytest.raises(ValueError, match=r"refined_face_count: level must be in \[0, 10\] \(got 11\)"):
        cases[0].refined_face_count(11)


def test_refinement_too_big_is_refused(tmp_path):
    # 17 x 17 quads make 1156 * 4^9 = 303 M faces at level 10: more than 2^28.
    s = lg.SubdivisionSurface(*grid_cage(17))
    assert s.refined_face_count(10) == 1156 * 4**9
    with pytest.raises(ValueError, match=r"level 10 would make 303038464 faces, more than 268435456 \(2\^28\)"):
        s.refine(10)
    # The CLI refuses it before refining, from the memory it would need.
    v, f = grid_cage(17)
    cage = tmp_path / "grid.obj"
    cage.write_text(
        "".join(f"v {x} {y} {z}\n" for x, y, z in v) + "".join(f"f {' '.join(str(i + 1) for i in q)}\n" for q in f)
    )
    out = tmp_path / "grid.stl"
    r = subprocess.run(
        ["geom", "subdiv", str(cage), "-o", str(out), "--levels", "10"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 1, r.stderr
    assert "10 levels make 303038464 faces and need an estimated" in r.stderr and "use fewer --levels" in r.stderr
    assert not out.exists()


def test_levels_picture_sample(tmp_path):
    out = tmp_path / "levels.svg"
    script = SAMPLES / "levels_svg.py"
    r = subprocess.run(
        [sys.executable, str(script), "-o", str(out)], capture_output=True, text=True, check=False
    )
    assert r.returncode == 0, r.stderr
    import xml.etree.ElementTree as ET

    root = ET.parse(out).getroot()
    polys = root.findall("{http://www.w3.org/2000/svg}polygon")
    texts = [t.text for t in root.findall("{http://www.w3.org/2000/svg}text")]
    assert texts == ["cage", "level 1", "level 2", "level 3", "limit surface"]
    # the visible half of each level: 3 cage faces, then about half of 24, 96, 384 quads
    assert 3 + 12 + 48 + 192 < len(polys) < 3 + 24 + 96 + 384 + 6 * 16 * 16 * 2


@pytest.mark.skipif(
    not hasattr(lg.SubdivisionSurface, "regular_patches"), reason="built without the surface module"
)
def test_regular_patches_are_the_limit_surface():
    n = 5
    ii, jj = np.meshgrid(np.arange(n + 1), np.arange(n + 1))
    z = np.cos(0.9 * ii) * np.sin(0.6 * jj)
    verts = np.stack([ii.ravel(), jj.ravel(), z.ravel()], axis=1).astype(float)
    idx = lambda i, j: j * (n + 1) + i
    faces = [
        [idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)]
        for j in range(n)
        for i in range(n)
    ]
    s = lg.SubdivisionSurface(verts, faces)
    patches = s.regular_patches()
    assert sorted(f for f, _ in patches) == [i + 5 * j for j in (1, 2, 3) for i in (1, 2, 3)]
    knots = np.arange(-3.0, 5.0)
    uv = np.linspace(0, 1, 6)
    for face, patch in patches:
        grid = patch if isinstance(patch, np.ndarray) else np.asarray(patch.control_grid)
        assert grid.shape == (4, 4, 3)
        for u in uv:
            for v in uv:
                bu = np.nan_to_num(
                    [
                        scipy.interpolate.BSpline.basis_element(
                            knots[i : i + 5], extrapolate=False
                        )(u)
                        for i in range(4)
                    ]
                )
                bv = np.nan_to_num(
                    [
                        scipy.interpolate.BSpline.basis_element(
                            knots[j : j + 5], extrapolate=False
                        )(v)
                        for j in range(4)
                    ]
                )
                want = np.einsum("i,j,ijc->c", bu, bv, grid)
                got, _ = s.limit_points([face], [u], [v])
                np.testing.assert_allclose(got[0], want, atol=1e-12)
    cube = lg.SubdivisionSurface(CUBE_V, CUBE_F)
    assert cube.regular_patches() == []
