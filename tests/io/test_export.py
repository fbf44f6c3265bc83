"""PLY/STL export: files load in trimesh and Open3D; meshes never bridge gaps or edges."""
import numpy as np
import pytest

from slgui.core.mesh import grid_mesh, grid_normals
from slgui.io.export import export_scan
from slgui.io.pointcloud import read_ply, read_stl, write_ply


def step_map(h=40, w=50):
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    z = 300 + np.where(xx >= 25, 5.0, 0.0)            # a 5 mm step between columns 24 and 25
    P = np.stack([(xx - w / 2) * 0.5, (yy - h / 2) * 0.5, z], -1).astype(np.float32)
    valid = np.ones((h, w), bool)
    valid[10:14, 10:14] = False                         # a masked hole
    P[~valid] = np.nan
    return P, valid


def test_mesh_skips_masked_pixels_and_depth_discontinuities():
    P, valid = step_map()
    v, f = grid_mesh(P, valid)
    assert len(v) == valid.sum()
    tri = v[f]
    edges = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=-1)
    assert edges.max() < 2.0                            # no triangle spans the 5 mm step
    # full grid would be 2*(h-1)*(w-1); the step column and the hole's border cells are gone
    # (the hole removes 25 cells but its two diagonal corner cells keep one triangle each)
    assert len(f) == 2 * 39 * 49 - 2 * 39 - (2 * 25 - 2)
    n = grid_normals(P, valid)
    assert np.nanmax(n[..., 2]) < -0.99                # facing the camera, also beside the step


def test_ply_export_loads_in_trimesh_and_open3d(tmp_path):
    import open3d as o3d
    import trimesh
    P, valid = step_map()
    tex = np.full(valid.shape, 128.0, np.float32)
    q = np.linspace(0, 1, valid.size, dtype=np.float32).reshape(valid.shape)
    out = tmp_path / "scan.ply"
    counts = export_scan(out, P, valid, tex, q)
    assert counts["points"] == valid.sum()
    pc = trimesh.load(out)
    assert len(pc.vertices) == valid.sum()
    assert np.allclose(np.asarray(pc.vertices), P[valid], atol=1e-5)
    o = o3d.io.read_point_cloud(str(out))
    assert len(o.points) == valid.sum() and o.has_colors() and o.has_normals()
    assert np.allclose(np.asarray(o.colors)[0], 128 / 255, atol=1e-3)
    d = read_ply(out)
    assert np.allclose(d["quality"], q[valid])


def test_stl_export_loads_in_trimesh_and_open3d(tmp_path):
    import open3d as o3d
    import trimesh
    P, valid = step_map()
    out = tmp_path / "scan.stl"
    counts = export_scan(out, P, valid)
    m = trimesh.load(out)
    assert len(m.faces) == counts["triangles"] > 0
    mo = o3d.io.read_triangle_mesh(str(out))
    assert len(mo.triangles) == counts["triangles"]
    tri, normals = read_stl(out)
    assert (normals[:, 2] < 0).all()                   # outward towards the sensor


def test_bad_exports_leave_no_file(tmp_path):
    P, valid = step_map()
    with pytest.raises(ValueError, match="use .ply or .stl"):
        export_scan(tmp_path / "x.obj", P, valid)
    with pytest.raises(ValueError, match="no valid points"):
        export_scan(tmp_path / "x.ply", P, np.zeros_like(valid))
    with pytest.raises(ValueError, match="one row per point"):
        write_ply(tmp_path / "y.ply", P[valid], normals=np.zeros((3, 3)))
    assert list(tmp_path.iterdir()) == []
