"""Tests of the mesh module from Python: Mesh, checks, I/O, decimation,
polygon triangulation; trimesh and scipy as independent references."""

import math
import os

import numpy as np
import pytest
import scipy.spatial

import libgeom as lg

trimesh = pytest.importorskip("trimesh")

SHARED = os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "testdata", "meshes")


def cube_mesh():
    v = np.array([[(i & 1), (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], dtype=float)
    f = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
                  [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])
    return lg.Mesh(v, f)


def icosphere(subdivisions=4, radius=1.0):
    t = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return lg.Mesh(t.vertices, t.faces), t


def test_mesh_properties_match_trimesh():
    m, t = icosphere(3, 1.5)
    assert m.num_vertices == len(t.vertices) and m.num_faces == len(t.faces)
    assert m.area == pytest.approx(t.area, rel=1e-12)
    assert m.volume == pytest.approx(t.volume, rel=1e-12)
    assert m.genus == 0 and m.euler_characteristic == 2
    b = m.bounds
    assert np.allclose(b.min, t.bounds[0]) and np.allclose(b.max, t.bounds[1])
    mp = m.mass_properties()
    assert np.allclose(mp["centroid"], t.center_mass, atol=1e-12)
    assert np.allclose(mp["inertia"], t.moment_inertia, rtol=1e-10, atol=1e-12)
    # The convex hull (scipy) of a convex mesh has the same volume.
    assert m.volume == pytest.approx(scipy.spatial.ConvexHull(m.vertices).volume, rel=1e-12)


def test_arrays_are_zero_copy_views():
    m = cube_mesh()
    v1, v2 = m.vertices, m.vertices
    assert np.shares_memory(v1, v2)
    assert v1.dtype == np.float64 and v1.shape == (8, 3)
    assert m.faces.dtype == np.uint32 and m.faces.shape == (12, 3)
    assert not v1.flags.writeable
    with pytest.raises(ValueError):
        v1[0, 0] = 5
    assert m.normals is None and m.uvs is None
    n = m.with_normals().normals
    assert n.shape == (8, 3)
    assert np.allclose(n[7], np.ones(3) / math.sqrt(3))
    # The view keeps the mesh alive.
    faces = lg.Mesh(np.eye(3), [[0, 1, 2]]).faces
    assert faces.tolist() == [[0, 1, 2]]
    assert repr(m) == "Mesh(vertices=8, faces=12)"


def test_constructor_checks_shapes_and_indices():
    with pytest.raises(ValueError, match=r"vertices: expected shape \(n, 3\), got \(4, 2\)"):
        lg.Mesh(np.zeros((4, 2)), [[0, 1, 2]])
    with pytest.raises(ValueError, match=r"faces: expected shape \(m, 3\), got \(2, 4\)"):
        lg.Mesh(np.zeros((4, 3)), np.zeros((2, 4), dtype=int))
    with pytest.raises(ValueError, match=r"faces: index out of range \(faces\[0, 2\]=7, 4 vertices\)"):
        lg.Mesh(np.zeros((4, 3)), [[0, 1, 7]])
    with pytest.raises(ValueError, match="faces: index out of range"):
        lg.Mesh(np.zeros((4, 3)), [[0, -1, 2]])
    with pytest.raises(ValueError, match="faces: expected an integer array, got dtype float64"):
        lg.Mesh(np.zeros((4, 3)), np.array([[0.0, 1.0, 2.5]]))
    with pytest.raises(ValueError, match=r"normals: expected shape \(4, 3\)"):
        lg.Mesh(np.zeros((4, 3)), [[0, 1, 2]], normals=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="positions must be finite"):
        lg.Mesh(np.array([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]]), [[0, 1, 2]])


def test_components_and_genus():
    torus = trimesh.creation.torus(major_radius=2, minor_radius=0.5)
    t2 = torus.copy()
    t2.apply_translation([10, 0, 0])
    both = trimesh.util.concatenate([torus, t2, trimesh.creation.box()])
    m = lg.Mesh(both.vertices, both.faces)
    parts = m.components()
    assert len(parts) == 3
    assert [p.genus for p in parts] == [1, 1, 0]
    assert m.genus == 2
    assert sum(p.num_faces for p in parts) == m.num_faces
    assert np.bincount(m.component_labels()).tolist() == [p.num_faces for p in parts]
    assert parts[2].volume == pytest.approx(1.0)
    assert parts[0].volume == pytest.approx(torus.volume, rel=1e-12)


def test_check_reports_defects():
    good = cube_mesh().check()
    assert good.is_valid_solid and good.closed and good.manifold and good.outward
    assert good.summary().startswith("closed, manifold, oriented, outward")
    assert "MeshReport(closed" in repr(good)
    with pytest.raises(TypeError, match="ambiguous"):
        bool(good)
    c = cube_mesh()
    opened = lg.Mesh(c.vertices, c.faces[2:])
    r = opened.check()
    assert not r.closed and r.num_boundary_edges == 4
    assert sorted(map(tuple, r.boundary_edges.tolist())) == [(0, 1), (0, 2), (1, 3), (2, 3)]
    f = np.array(c.faces)
    f[5] = f[5][[0, 2, 1]]
    r = lg.Mesh(c.vertices, f).check()
    assert not r.oriented and r.num_misoriented_edges == 3
    tri = lg.Mesh(np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0], [0.5, 0.5, -1], [0.5, 0.5, 1], [3, 3, 0.5]]),
                  [[0, 1, 2], [3, 4, 5]])
    r = tri.check()
    assert r.self_intersecting and r.intersecting_pairs.tolist() == [[0, 1]]
    fast = tri.check(self_intersections=False)
    assert not fast.self_intersections_checked


@pytest.mark.parametrize("ext,fmt", [("stl", None), ("stl", "stl_ascii"), ("obj", None), ("ply", None),
                                     ("ply", "ply_ascii"), ("ply", "ply_be"), ("off", None), ("glb", None),
                                     ("gltf", None), ("3mf", None)])
def test_round_trip_and_trimesh_reads_our_files(tmp_path, ext, fmt):
    m = icosphere(2, 1.25)[0].with_normals()
    path = str(tmp_path / f"sphere.{ext}")
    m.save(path, format=fmt)
    back = lg.load(path)
    single = ext in ("glb", "gltf", "3mf") or (ext == "stl" and fmt is None)
    tol = 1e-5 if single else 0.0
    assert back.num_faces == m.num_faces
    assert back.num_vertices == m.num_vertices
    assert np.allclose(back.vertices[back.faces], m.vertices[m.faces], atol=tol, rtol=0)
    assert back.volume == pytest.approx(m.volume, rel=1e-5)
    if ext == "3mf":
        return  # trimesh needs extra packages (networkx, lxml) for 3MF
    other = trimesh.load(path, force="mesh", process=False)
    ow = trimesh.Trimesh(other.vertices, other.faces, process=True)  # merges STL corners
    assert len(ow.faces) == m.num_faces
    assert ow.volume == pytest.approx(m.volume, rel=1e-5)
    assert ow.area == pytest.approx(m.area, rel=1e-5)


def test_we_read_trimesh_files(tmp_path):
    t = trimesh.creation.torus(major_radius=1.5, minor_radius=0.4)
    for ext in ("stl", "obj", "ply", "off", "glb"):
        path = str(tmp_path / f"torus.{ext}")
        t.export(path)
        m = lg.load(path)
        assert m.num_faces == len(t.faces), ext
        assert m.volume == pytest.approx(t.volume, rel=1e-6), ext
        assert m.genus == 1, ext
        assert m.check().is_valid_solid, ext


def test_real_world_stl_files():
    for sub in ("stl_ascii", "stl_binary"):
        folder = os.path.join(SHARED, sub)
        for name in sorted(os.listdir(folder)):
            path = os.path.join(folder, name)
            m = lg.load(path)
            try:
                ref = trimesh.load(path, force="mesh")
            except (ImportError, ValueError, trimesh.exchange.stl.HeaderError):
                # trimesh rejects two of the quirks: the non-UTF-8 header of
                # CubeInvalidUnicode.stl (without charset_normalizer) and the
                # byte after HalfDonut.stl's last triangle. The same shapes
                # in clean files are the references.
                fallback = {"CubeInvalidUnicode.stl": os.path.join(folder, "Cube.stl"),
                            "HalfDonut.stl": os.path.join(SHARED, "stl_ascii", "HalfDonut.stl")}
                assert sub == "stl_binary" and name in fallback, path
                ref = trimesh.load(fallback[name], force="mesh")
            assert m.num_faces == len(ref.faces), path
            assert m.area == pytest.approx(ref.area, rel=1e-6), path
            assert np.allclose(m.bounds.to_array(), ref.bounds), path


def test_load_and_save_errors(tmp_path):
    with pytest.raises(OSError, match="nothing.stl: cannot open"):
        lg.load(str(tmp_path / "nothing.stl"))
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(OSError, match="bad.obj: line 4: vertex index 9 out of range"):
        lg.load(str(bad))
    with pytest.raises(ValueError, match="unknown name 'wrl'"):
        cube_mesh().save(str(tmp_path / "x.stl"), format="wrl")
    with pytest.raises(ValueError, match="from its extension"):
        cube_mesh().save(str(tmp_path / "x.xyz"))
    with pytest.raises(OSError, match="cannot create a file in its folder"):
        cube_mesh().save(str(tmp_path / "missing" / "x.stl"))
    assert os.listdir(tmp_path) == ["bad.obj"]


def test_decimate_keeps_closed_manifold():
    m, _ = icosphere(5, 1.0)
    d = m.decimate(max_error=2e-3)
    assert d.num_faces < m.num_faces / 4
    r = d.check()
    assert r.is_valid_solid and r.genus == 0
    assert d.volume == pytest.approx(m.volume, rel=0.02)
    t = m.decimate(max_error=float("inf"), target_faces=100)
    assert t.num_faces <= 102 and t.check().closed
    with pytest.raises(ValueError, match="max_error must be >= 0"):
        m.decimate(max_error=-1.0)


def test_smooth():
    m, _ = icosphere(3)
    s = m.smooth(iterations=5)
    assert s.num_faces == m.num_faces and s.check().is_valid_solid
    with pytest.raises(ValueError, match="method: expected 'taubin' or 'laplacian'"):
        m.smooth(method="bilateral")


def test_to_trimesh_and_back():
    m = cube_mesh().with_normals()
    t = m.to_trimesh()
    assert isinstance(t, trimesh.Trimesh)
    assert t.is_watertight and t.volume == pytest.approx(1.0)
    assert np.array_equal(t.faces, m.faces)
    back = lg.Mesh.from_trimesh(t)
    assert np.array_equal(back.vertices, m.vertices)


def test_triangulate_polygon():
    outer = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], dtype=float)
    hole = np.array([[1, 1], [1, 3], [3, 3], [3, 1]], dtype=float)
    island = np.array([[1.5, 1.5], [2.5, 1.5], [2.5, 2.5], [1.5, 2.5]])
    m = lg.triangulate_polygon(outer, holes=[hole])
    assert m.area == pytest.approx(12.0)
    assert m.num_vertices == 8 and m.num_faces == 8
    v, f = m.vertices, m.faces
    cross = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    assert np.all(cross[:, 2] > 0)
    # Centroids of the triangles lie outside the hole.
    c = v[f].mean(axis=1)
    assert not np.any((c[:, 0] > 1) & (c[:, 0] < 3) & (c[:, 1] > 1) & (c[:, 1] < 3))
    assert lg.triangulate_polygon(outer, holes=[hole, island]).area == pytest.approx(13.0)
    # In 3D, on a tilted plane.
    rot = scipy.spatial.transform.Rotation.from_euler("xyz", [30, 40, 50], degrees=True).as_matrix()
    o3 = np.c_[outer, np.zeros(4)] @ rot.T
    h3 = np.c_[hole, np.zeros(4)] @ rot.T
    m3 = lg.triangulate_polygon(o3, holes=[h3])
    assert m3.area == pytest.approx(12.0)
    with pytest.raises(ValueError, match="the loops intersect"):
        lg.triangulate_polygon(np.array([[0, 0], [1, 1], [1, 0], [0, 1.0]]))
    with pytest.raises(ValueError, match=r"holes\[0\]: expected shape \(k, 2\) like outer, got \(4, 3\)"):
        lg.triangulate_polygon(outer, holes=[h3])
    with pytest.raises(ValueError, match=r"outer: expected shape \(n, 2\) or \(n, 3\), got \(4,\)"):
        lg.triangulate_polygon(np.zeros(4))


def test_polygon_cage(tmp_path):
    p = tmp_path / "quad.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nf 1 2 3 4\nf 2 5 6 3\n")
    cage = lg.load_polygons(str(p))
    assert cage.face_sizes.tolist() == [4, 4]
    assert cage.face_indices.tolist() == [0, 1, 2, 3, 1, 4, 5, 2]
    assert cage.triangulate().area == pytest.approx(2.0)
    assert "PolygonMesh(vertices=6, faces=2)" == repr(cage)


def test_gltf_with_external_buffers(tmp_path):
    t = trimesh.creation.torus(major_radius=1.5, minor_radius=0.4)
    files = trimesh.exchange.gltf.export_gltf(t)
    assert any(name.endswith(".bin") for name in files)
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    m = lg.load(str(tmp_path / "model.gltf"))
    assert m.num_faces == len(t.faces)
    assert m.volume == pytest.approx(t.volume, rel=1e-6)
    assert m.genus == 1


@pytest.mark.parametrize("ext", ["obj", "glb", "gltf", "3mf"])
def test_save_parts_one_file_several_parts(tmp_path, ext):
    a = icosphere(2, 1.0)[0]
    b = lg.Mesh(a.vertices + [3.0, 0, 0], a.faces)
    path = str(tmp_path / f"parts.{ext}")
    lg.save_parts(path, {"left": a, "right": b})
    back = lg.load(path)
    assert back.num_faces == 2 * a.num_faces
    assert back.volume == pytest.approx(2 * a.volume, rel=1e-5)
    assert back.check().components == 2
    if ext != "3mf":  # trimesh sees two named geometries
        scene = trimesh.load(path, process=False)
        if hasattr(scene, "geometry"):
            assert len(scene.geometry) == 2
    lg.save_parts(str(tmp_path / "list.obj"), [("one", a), ("two", b)])
    assert "o two" in (tmp_path / "list.obj").read_text()


def test_save_parts_errors(tmp_path):
    a = icosphere(1, 1.0)[0]
    with pytest.raises(ValueError, match="holds one mesh per file"):
        lg.save_parts(str(tmp_path / "x.ply"), {"a": a})
    with pytest.raises(ValueError, match="used by an earlier part"):
        lg.save_parts(str(tmp_path / "x.obj"), [("a", a), ("a", a)])
    with pytest.raises(TypeError, match="dict"):
        lg.save_parts(str(tmp_path / "x.obj"), [a])
    assert not any(tmp_path.iterdir())


def test_bad_paths_and_contents_are_os_errors(tmp_path):
    # A folder opens on Linux (its size reads as 2^63 - 1): named, not a MemoryError.
    for ext in ("stl", "obj", "ply", "gltf", "3mf"):
        folder = tmp_path / f"d.{ext}"
        folder.mkdir()
        with pytest.raises(OSError, match="is a directory"):
            lg.load(str(folder))
    # Bytes of a malformed file that are not UTF-8 stay in the message (escaped).
    bad = tmp_path / "bad.gltf"
    bad.write_bytes(b'{"asset": \xe9}')
    with pytest.raises(OSError, match="malformed glTF"):
        lg.load(str(bad))


def test_non_finite_normals_and_uvs_are_refused():
    m = cube_mesh()
    n = len(m.vertices)
    with pytest.raises(ValueError, match=r"normals must be finite \(normals\[0\]"):
        lg.Mesh(m.vertices, m.faces, normals=np.full((n, 3), np.nan))
    with pytest.raises(ValueError, match=r"uvs must be finite \(uvs\[0\]"):
        lg.Mesh(m.vertices, m.faces, uvs=np.full((n, 2), np.inf))


def test_empty_mesh_in_formats_that_cannot_hold_one(tmp_path):
    e = lg.Mesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64))
    for ext in ("gltf", "glb", "3mf"):
        with pytest.raises(ValueError, match=f"no triangles, and a {ext} file needs at least one"):
            e.save(str(tmp_path / f"e.{ext}"))
    for ext in ("stl", "obj", "ply", "off"):
        e.save(str(tmp_path / f"e.{ext}"))
        assert lg.load(str(tmp_path / f"e.{ext}")).num_faces == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["e.obj", "e.off", "e.ply", "e.stl"]


def test_volume_and_orientation_far_from_the_origin():
    s = lg.mesh(lg.sphere(1), resolution=32)
    ref = s.mass_properties()["volume"]
    for shift in ([1e6, -7e5, 3e5], [1e8, 1e8, 1e8]):
        far = lg.Mesh(s.vertices + shift, s.faces)
        # (The shift itself rounds the vertices by up to ~1e-8 at 1e8.)
        assert far.volume == pytest.approx(ref, rel=1e-6)
        r = far.check()
        assert r.volume == pytest.approx(ref, rel=1e-6)
        assert r.outward and r.is_valid_solid


def test_save_keeps_permissions_and_follows_links(tmp_path):
    m = cube_mesh()
    private = tmp_path / "private.stl"
    private.write_text("old")
    os.chmod(private, 0o600)
    m.save(str(private))
    assert os.stat(private).st_mode & 0o777 == 0o600
    assert lg.load(str(private)).num_faces == m.num_faces
    (tmp_path / "real").mkdir()
    target = tmp_path / "real" / "target.obj"
    target.write_text("old")
    link = tmp_path / "link.obj"
    os.symlink("real/target.obj", link)
    m.save(str(link))
    assert link.is_symlink() and os.readlink(link) == "real/target.obj"
    assert lg.load(str(target)).num_faces == m.num_faces
    # A dangling link: the file it names is created.
    dangling = tmp_path / "dangling.ply"
    os.symlink("real/new.ply", dangling)
    m.save(str(dangling))
    assert dangling.is_symlink() and (tmp_path / "real" / "new.ply").is_file()


def test_3mf_is_written_in_millimetres(tmp_path):
    # A 0.2 mm sphere modelled in metres: scaled into millimetres (lib3mf's six
    # decimals would otherwise round it to micrometres and break it).
    s = lg.mesh(lg.sphere(0.0002), resolution=40)
    s.save(str(tmp_path / "s.3mf"), units="m")
    back = lg.load(str(tmp_path / "s.3mf"))
    np.testing.assert_allclose(back.vertices, 1000 * s.vertices, atol=2e-6)
    assert back.check().is_valid_solid
    text = __import__("zipfile").ZipFile(tmp_path / "s.3mf").read("3D/3dmodel.model").decode()
    assert 'unit="millimeter"' in text
    cube = cube_mesh()
    cube.save(str(tmp_path / "c.3mf"), units="in")
    assert lg.load(str(tmp_path / "c.3mf")).volume == pytest.approx(25.4**3, rel=1e-6)
    with pytest.raises(ValueError, match="units must be mm, cm, m, um, in, ft or unitless, got 'furlong'"):
        cube.save(str(tmp_path / "x.3mf"), units="furlong")
    assert not (tmp_path / "x.3mf").exists()
