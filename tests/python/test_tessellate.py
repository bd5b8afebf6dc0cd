"""libgeom.mesh and libgeom.marching_cubes: watertight meshes, checked with
libgeom's own check and independently with trimesh."""

import math

import numpy as np
import pytest
import trimesh

import libgeom as lg


def part_b():
    return (lg.box([2, 2, 2]) - lg.sphere(1.3)) | lg.cylinder(0.4, 3)


def part_b_volume():
    r, h = 1.3, 0.3
    cap = math.pi * h * h * (3 * r - h) / 3
    return 8 - (4 / 3 * math.pi * r**3 - 6 * cap) + math.pi * 0.16 * 3


def gyroid_ball():
    return lg.gyroid(2.0, 0.3) & lg.sphere(3.0)


def spheres50():
    rng = np.random.default_rng(50)
    c = rng.uniform(-1, 1, (50, 3))
    r = rng.uniform(0.1, 0.4, 50)
    return lg.union(*[lg.sphere(float(ri), center=ci) for ci, ri in zip(c, r)])


def inside_by_parity(point, tri):
    """Point-in-solid by counting crossings of the +x ray with triangles (n, 3, 3)."""
    d = np.array([1.0, 0.37, 0.11])  # generic direction: no ray along mesh edges
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    ok = np.abs(det) > 1e-300
    inv = np.where(ok, 1 / np.where(ok, det, 1), 0)
    s = point - tri[:, 0]
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    v = (q @ d) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return int(hit.sum()) % 2 == 1


def independent_check(m):
    t = trimesh.Trimesh(m.vertices, m.faces, process=False)
    assert t.is_watertight
    assert t.is_winding_consistent
    assert t.volume > 0
    return t


@pytest.mark.parametrize("res", [64, 128])
def test_sphere_quality_bar(res):
    m = lg.mesh(lg.sphere(1.0), resolution=res)
    rep = m.check()
    assert rep.is_valid_solid
    assert rep.components == 1 and rep.genus == 0
    assert rep.volume == pytest.approx(4 / 3 * math.pi, rel=0.005 if res == 128 else 0.02)
    t = independent_check(m)
    assert t.volume == pytest.approx(rep.volume, rel=1e-12)
    # vertices on the unit sphere to ~1e-9 of the cell
    r = np.linalg.norm(m.vertices, axis=1)
    assert np.max(np.abs(r - 1)) < 1e-8
    # normals are the exact gradient
    np.testing.assert_allclose(m.normals, m.vertices / r[:, None], atol=1e-9)


@pytest.mark.parametrize("res", [64, 128])
def test_part_quality_bar(res):
    m = lg.mesh(part_b(), resolution=res)
    rep = m.check()
    assert rep.is_valid_solid, rep
    assert rep.components == 2 and rep.genus == 5
    assert rep.volume == pytest.approx(part_b_volume(), rel=0.005 if res == 128 else 0.02)
    independent_check(m)


@pytest.mark.parametrize("res", [64, 128])
def test_gyroid_and_spheres(res):
    g, st = lg.mesh(gyroid_ball(), resolution=res, return_stats=True)
    rg = g.check()
    assert rg.is_valid_solid, rg
    assert not rg.has_degenerate
    # One body: the pieces of the slivers where the sphere grazes the sheet
    # are removed (without that, many small components).
    assert rg.components == 1
    assert st["fragments_removed"] > 0
    pieces = lg.mesh(gyroid_ball(), resolution=res, remove_fragments=False)
    assert pieces.check().components == 1 + st["fragments_removed"]
    independent_check(g)
    s = lg.mesh(spheres50(), resolution=res)
    rs = s.check()
    assert rs.is_valid_solid  # cavities count as correctly oriented when inward
    # The 50 overlapping spheres enclose small pockets of empty space: those
    # components are cavities, correctly oriented inward, inside the others.
    t = independent_check(s)
    parts = t.split(only_watertight=True)
    outer = [p for p in parts if p.volume > 0]
    for cavity in (p for p in parts if p.volume < 0):
        point = cavity.vertices[0]
        assert any(inside_by_parity(point, o.triangles) for o in outer)
    if res == 128:
        # The true number of separate bodies: the clusters of the spheres'
        # overlap graph (exact). At 64 cells one nearly tangent pair fuses.
        from scipy.sparse.csgraph import connected_components

        rng = np.random.default_rng(50)
        c = rng.uniform(-1, 1, (50, 3))
        r = rng.uniform(0.1, 0.4, 50)
        overlap = np.linalg.norm(c[:, None] - c[None], axis=2) < r[:, None] + r[None]
        clusters, _ = connected_components(overlap, directed=False)
        assert len(outer) == clusters == 7


def test_gyroid_in_a_box_has_the_same_topology_at_every_resolution():
    # The gyroid sheet cut by a box (the bounds): genus 200 and three
    # components (the lattice body and two small pieces the box cuts off at
    # two corners, real ones: kept) at 48, 64, 96, 128, 256 and 512 cells;
    # at 40 the sheet (0.3 thick in field units) is too thin for the cell
    # and breaks into holes. Tested at two resolutions.
    for res in (48, 96):
        m, st = lg.mesh(lg.gyroid(2.0, 0.3), bounds=([-3.05] * 3, [3.05] * 3), resolution=res,
                        return_stats=True)
        rep = m.check()
        assert rep.is_valid_solid, rep
        assert rep.components == 3 and rep.genus == 200
        assert st["fragments_removed"] == 0


def test_threads_give_identical_meshes():
    a = lg.mesh(part_b(), resolution=80, threads=1)
    b = lg.mesh(part_b(), resolution=80, threads=2)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.faces, b.faces)


def test_bounds_cut_and_close():
    m, st = lg.mesh(lg.sphere(1.0), bounds=([-2, -2, -2], [2, 2, 0]), resolution=64,
                    return_stats=True)
    assert st["clipped"]
    assert m.check().is_valid_solid
    assert m.volume == pytest.approx(2 / 3 * math.pi, rel=0.01)


def test_progress_and_cancel():
    seen = []
    lg.mesh(lg.sphere(1), resolution=64, progress=lambda phase, f: seen.append(phase) or True)
    assert "marching cubes" in seen
    with pytest.raises(lg.Cancelled):
        lg.mesh(lg.sphere(1), resolution=64, progress=lambda phase, f: f < 0.3)

    def boom(phase, f):
        raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        lg.mesh(lg.sphere(1), resolution=64, progress=boom)


def test_errors():
    with pytest.raises(ValueError, match="unbounded"):
        lg.mesh(lg.gyroid(1.0, 0.1))
    with pytest.raises(ValueError, match="either cell or resolution"):
        lg.mesh(lg.sphere(1), cell=0.1, resolution=10)
    with pytest.raises(ValueError, match="bounds: expected"):
        lg.mesh(lg.sphere(1), bounds=[1, 2, 3])
    with pytest.raises(ValueError, match="volume: expected a 3-D array"):
        lg.marching_cubes(np.zeros((4, 4)))
    with pytest.raises(ValueError, match="NaN"):
        lg.marching_cubes(np.full((4, 4, 4), np.nan))
    # Given but unusable: an error, not "not given" (the default bounds, 128 cells).
    s = lg.sphere(1)
    with pytest.raises(ValueError, match=r"lo <= hi on every axis and no NaN, got \(1, 1, 1\) - \(0, 0, 0\)"):
        lg.mesh(s, bounds=([1, 1, 1], [0, 0, 0]))
    with pytest.raises(ValueError, match=r"no NaN, got \(nan, 0, 0\)"):
        lg.mesh(s, bounds=([np.nan, 0, 0], [1, 1, 1]))
    with pytest.raises(ValueError, match="cell must be a positive number, got 0"):
        lg.mesh(s, cell=0)
    with pytest.raises(ValueError, match="min_cell must be a positive number, got nan"):
        lg.mesh(s, min_cell=float("nan"))
    with pytest.raises(ValueError, match=r"resolution must be in \[4, 2\^24\], got 0"):
        lg.mesh(s, resolution=0)
    with pytest.raises(TypeError, match="resolution must be an integer, got 2.5"):
        lg.mesh(s, resolution=2.5)
    with pytest.raises(ValueError, match="resolution is out of range"):
        lg.mesh(s, resolution=10**20)
    assert lg.mesh(s, resolution=np.int64(8)).num_faces == lg.mesh(s, resolution=8).num_faces


def test_marching_cubes_matches_numpy_axes():
    n = 48
    ax = np.linspace(-1.5, 1.5, n)
    x, y, z = np.meshgrid(ax, ax, ax, indexing="ij")
    vol = np.sqrt((x / 1.2) ** 2 + y**2 + (z / 0.6) ** 2) - 1  # ellipsoid 1.2 x 1 x 0.6
    step = ax[1] - ax[0]
    m = lg.marching_cubes(vol, spacing=(step,) * 3, origin=(-1.5,) * 3)
    rep = m.check()
    assert rep.is_valid_solid
    lo, hi = m.vertices.min(0), m.vertices.max(0)
    np.testing.assert_allclose(hi, [1.2, 1.0, 0.6], atol=step)
    np.testing.assert_allclose(lo, [-1.2, -1.0, -0.6], atol=step)
    assert rep.volume == pytest.approx(4 / 3 * math.pi * 1.2 * 0.6, rel=0.02)
    independent_check(m)


def test_cli_features_flag(tmp_path):
    import json
    import subprocess

    scene = tmp_path / "box.json"
    scene.write_text(json.dumps({"libgeom": 1, "objects": [
        {"name": "b", "solid": {"box": {"size": [2, 2, 2]}}, "mesh": {"resolution": 12}}]}))
    out = tmp_path / "b.stl"
    subprocess.run(["geom", "mesh", str(scene), "-o", str(out), "--features"], check=True,
                   capture_output=True)
    m = lg.load(str(out))
    assert m.check().closed
    assert m.volume == pytest.approx(8.0, rel=1e-5)  # exact edges (STL stores float32)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    d = np.linalg.norm(m.vertices[None, :, :] - corners[:, None, :], axis=2).min(axis=1)
    assert d.max() < 1e-6


def test_adaptive_max_error_fewer_triangles_same_error():
    part = lg.difference(lg.box([2, 2, 2]), lg.sphere(1.2, center=(1, 1, 1)))
    b = ([-1.05] * 3, [1.05] * 3)
    plain = lg.mesh(part, cell=1 / 24, bounds=b)
    f = lg.compile(part)
    def err(m):
        V, F = m.vertices, m.faces
        pts = np.concatenate([V, V[F].mean(axis=1), 0.5 * (V[F[:, 0]] + V[F[:, 1]])])
        return np.max(np.abs(f.evaluate(pts)) / np.linalg.norm(f.gradient(pts), axis=1))
    e = err(plain)
    ad, st = lg.mesh(part, cell=1 / 24, bounds=b, features=True, max_error=e, max_cell=0.5, return_stats=True)
    assert ad.check().is_valid_solid
    assert ad.num_faces * 3 <= plain.num_faces
    assert err(ad) <= 1.05 * e
    assert st["triangles_before_coarsening"] > ad.num_faces and st["collapses"] > 0
    assert st["flat_nodes"] > 0  # whole flat bricks re-triangulated before the collapses
    assert st["flatten_rounds"] >= 1
    assert f"in {st['flatten_rounds']} rounds" in st["summary"]
    # (feature bricks too, patch by patch: most triangles are gone before the collapses)
    assert ad.num_faces < st["triangles_after_flattening"] < st["triangles_before_coarsening"] / 4
    edges = np.linalg.norm(ad.vertices[ad.faces] - ad.vertices[np.roll(ad.faces, 1, axis=1)], axis=2)
    assert edges.max() <= 0.5 + 1e-12
    # min_cell is the name for the finest cell: the same setting as cell.
    same = lg.mesh(part, min_cell=1 / 24, bounds=b, features=True, max_error=e, max_cell=0.5)
    assert np.array_equal(same.vertices, ad.vertices) and np.array_equal(same.faces, ad.faces)
    with pytest.raises(ValueError, match="cell or min_cell"):
        lg.mesh(part, cell=0.1, min_cell=0.1)
    # At this cell the sphere's circles clip corners of cells: the chains of
    # feature vertices are closed there by crossings of the cell faces.
    assert st["feature_gap_vertices"] > 0
    with pytest.raises(ValueError, match="max_error must be a number >= 0"):
        lg.mesh(part, cell=0.1, max_error=-1)


def _stress_module():
    """scripts/stress_tessellate.py (the randomized stress), imported from its path."""
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "stress_tessellate.py"
    spec = importlib.util.spec_from_file_location("stress_tessellate", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("wide", [False, True], ids=["classic", "wide"])
def test_stress_slice_every_mesh_is_a_valid_solid(wide):
    """A fixed slice of the randomized stress (seeds 1-300, plain, feature and
    adaptive modes of random CSG trees; --mixed, and --wide for the second
    half): every mesh closed, manifold, outward, free of self-intersections
    (CGAL), and watertight with consistent winding for trimesh too."""
    stress = _stress_module()
    meshed = 0
    seen = set()
    for seed in range(1, 301):
        solid, cell, kw = stress.case(seed, mixed=True, wide=wide)
        mesh = lg.mesh(solid, cell=cell, bounds=stress.REGION, **kw)
        if mesh.num_faces == 0:
            continue
        meshed += 1
        seen.add((kw["features"], "max_error" in kw))
        report = repr(mesh.check())
        assert stress.VALID in report, f"seed {seed} (wide={wide}): {kw} {report}"
        tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        assert tm.is_watertight and tm.is_winding_consistent, f"seed {seed} (wide={wide})"
        assert tm.volume > 0, f"seed {seed} (wide={wide})"
    # The slice is not vacuous: most trees have a surface in the region, and
    # all four combinations of features and max_error occur.
    assert meshed >= 240
    assert seen == {(True, True), (True, False), (False, True), (False, False)}
