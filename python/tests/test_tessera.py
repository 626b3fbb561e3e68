"""The Python package against the command line, analytic answers and itself across processes.

Run by `scripts/test` (in the virtual environment it makes), with TESSERA_BIN naming the
command-line binary the Rust tests built.
"""

import json
import os
import pickle
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

import tessera

ROOT = Path(__file__).resolve().parents[2]
MODELS = Path(os.environ.get("TESSERA_MODELS", "/usr/share/assimp/models"))
BOX = MODELS / "glTF2/BoxTextured-glTF/BoxTextured.gltf"
ENGINE = MODELS / "glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb"


def cli():
    named = os.environ.get("TESSERA_BIN")
    if named:
        return named
    for p in (ROOT / "target/release/tessera", ROOT / "target/debug/tessera"):
        if p.exists():
            return str(p)
    pytest.skip("no tessera binary: set TESSERA_BIN or build the workspace")


def png(path):
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"))


@pytest.mark.parametrize("model", [BOX, ENGINE], ids=["BoxTextured", "2CylinderEngine"])
def test_render_of_a_gltf_is_the_command_lines_png(model, tmp_path):
    out = tmp_path / "cli.png"
    subprocess.run([cli(), "render", str(model), "--width", "320", "--height", "240",
                    "--spp", "4", "-q", "-o", str(out)], check=True)
    image = tessera.render(tessera.load(model), 320, 240, spp=4)
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    assert np.array_equal(image, png(out))


def test_the_same_options_as_the_command_line(tmp_path):
    out = tmp_path / "cli.png"
    subprocess.run([cli(), "render", str(BOX), "--width", "200", "--height", "150", "--shading",
                    "lambert", "--filter", "nearest", "--exposure", "1", "-q", "-o", str(out)],
                   check=True)
    image = tessera.render(tessera.load(BOX), 200, 150, shading="lambert", filter="nearest",
                           exposure=1.0)
    assert np.array_equal(image, png(out))


def sphere_depth(width, height, yfov, eye_z, radius):
    """Distance along the view axis to a sphere at the origin seen from (0, 0, eye_z) looking
    down −z, per pixel centre (+inf where the ray misses), and the cosine between the ray and
    the surface normal there."""
    t = np.tan(yfov / 2)
    ys, xs = np.mgrid[0:height, 0:width] + 0.5
    dx = (2 * xs / width - 1) * t * width / height
    dy = (1 - 2 * ys / height) * t
    d = np.stack([dx, dy, -np.ones_like(dx)], axis=-1)
    o = np.array([0.0, 0.0, eye_z])
    a = (d * d).sum(-1)
    b = 2 * (d @ o)
    c = o @ o - radius * radius
    disc = b * b - 4 * a * c
    s = (-b - np.sqrt(np.maximum(disc, 0))) / (2 * a)
    hit = o + s[..., None] * d
    cos = np.abs((hit * d).sum(-1)) / (radius * np.sqrt(a))
    # d has unit z, so s is the distance along the view axis.
    return np.where(disc > 0, s, np.inf), cos


def test_depth_of_a_trimesh_icosphere_is_the_analytic_depth():
    trimesh = pytest.importorskip("trimesh")
    ico = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
    scene = tessera.Scene.from_trimesh(ico)
    cam = tessera.Camera.look_at((0, 0, 4), (0, 0, 0), yfov_deg=40)
    out = tessera.render(scene, 160, 120, camera=cam, aov=["depth", "mask"])
    exact, cos = sphere_depth(160, 120, np.radians(40), 4.0, 1.0)
    # Where the surface faces the camera: the flat faces lie inside the sphere by at most
    # 1 − cos(half an edge's angle) ≈ 3e-4 along the normal, which the slant magnifies.
    facing = (out["mask"] == 1) & np.isfinite(exact) & (cos > 0.5)
    assert facing.sum() > 2000
    err = np.abs(out["depth"][facing] - exact[facing])
    assert err.max() < 1e-3, err.max()
    assert abs(out["depth"][60, 80] - 3.0) < 5e-4, "the nearest point, 3 in front"
    assert np.isinf(out["depth"][out["mask"] == 0]).all()
    assert np.isinf(exact[out["mask"] == 0]).all()
    assert out["depth"].dtype == np.float32 and out["depth"].shape == (120, 160)


def test_an_intrinsics_camera_puts_a_known_point_on_its_pixel():
    fx, fy, cx, cy, w, h = 500.0, 420.0, 171.0, 117.0, 320, 240
    # A small sphere at camera-space (0.3, −0.2, −4): OpenCV's (x, y, z) = (0.3, 0.2, 4).
    trimesh = pytest.importorskip("trimesh")
    dot = trimesh.creation.icosphere(subdivisions=3, radius=0.03)
    dot.apply_translation([0.3, -0.2, -4.0])
    scene = tessera.Scene.from_trimesh(dot)
    cam = tessera.Camera.from_intrinsics(fx, fy, cx, cy, w, h)
    mask = tessera.render(scene, w, h, camera=cam, spp=16, aov=["mask"])["mask"]
    v, u = np.mgrid[0:h, 0:w]
    total = mask.sum()
    assert total > 5
    centroid = ((u * mask).sum() / total, (v * mask).sum() / total)
    expected = (fx * 0.3 / 4 + cx, fy * 0.2 / 4 + cy)
    assert np.allclose(centroid, expected, atol=0.05), (centroid, expected)
    with pytest.raises(ValueError, match="intrinsics are for 320×240"):
        tessera.render(scene, 200, 100, camera=cam)


@pytest.mark.parametrize("model", [MODELS / "PLY/Wuson.ply", MODELS / "OBJ/spider.obj", BOX,
                                   MODELS / "PLY/cube.ply"],
                         ids=["Wuson", "spider", "BoxTextured", "cube without normals"])
def test_check_agrees_with_the_command_line(model):
    cli_report = json.loads(subprocess.run([cli(), "check", "--json", str(model)], check=True,
                                           capture_output=True, text=True).stdout)
    report = tessera.check(tessera.load(model))
    for key in ["vertices", "faces", "edges", "boundary_edges", "nonmanifold_edges",
                "nonmanifold_vertices", "components", "boundary_loops", "euler_characteristic",
                "genus", "is_manifold", "is_watertight", "is_consistently_oriented",
                "is_orientable", "self_intersections"]:
        assert report[key] == cli_report[key], key
    assert abs(report["surface_area"] - cli_report["surface_area"]) < 1e-6 * cli_report["surface_area"]
    if model.name == "cube.ply":
        # Eight shared vertices, no normals: one closed surface (the normals a render makes
        # would split each vertex at the cube's creases).
        assert (report["vertices"], report["euler_characteristic"], report["is_watertight"]) == (8, 2, True)


def test_arrays_any_dtype_and_order_and_repair():
    # A cube of 12 triangles, given as float64 Fortran-ordered vertices and int64 faces, with
    # one face duplicated and one triangle wound the wrong way.
    v = np.asfortranarray(np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)],
                                   dtype=np.float64))
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], dtype=np.int64)
    bad = np.vstack([f, f[:1]])
    bad[1] = bad[1][::-1]
    report = tessera.check((v, bad))
    assert report["faces"] == 13 and not report["is_consistently_oriented"]
    fixed_v, fixed_f, what = tessera.repair((v, bad))
    assert what["duplicates_removed"] == 1 and fixed_f.shape == (12, 3)
    r = tessera.check((fixed_v, fixed_f))
    assert r["is_watertight"] and r["is_consistently_oriented"] and r["genus"] == 0
    with pytest.raises(ValueError, match="faces"):
        tessera.Scene.from_arrays(v, np.array([[0, 1, 99]]))
    with pytest.raises(ValueError, match="vertices"):
        tessera.Scene.from_arrays(np.zeros((3, 2)), np.array([[0, 1, 2]]))
    with pytest.raises(ValueError, match="not finite|NaN"):
        tessera.Scene.from_arrays(np.full((3, 3), np.nan), np.array([[0, 1, 2]]))


def textured_scene():
    v = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=np.float32)
    f = np.array([[0, 1, 2], [0, 2, 3]])
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=np.float32)
    checker = (np.indices((64, 64)).sum(0) // 8 % 2 * 255).astype(np.uint8)
    s = tessera.Scene.from_arrays(v, f, uvs=uv, texture=checker,
                                  material=tessera.Material(model="unlit", base_color=(1, 1, 1)))
    s.add(tessera.Light.directional((0, 0, -1)))
    return s


def test_scenes_and_cameras_pickle_and_render_the_same():
    cam = tessera.Camera.look_at((0.3, 0.2, 3), (0, 0, 0), yfov_deg=45)
    for scene in (tessera.load(BOX), textured_scene()):
        a = tessera.render(scene, 96, 72, camera=cam, spp=4)
        scene2, cam2 = pickle.loads(pickle.dumps((scene, cam)))
        b = tessera.render(scene2, 96, 72, camera=cam2, spp=4)
        assert np.array_equal(a, b)
        assert len(np.unique(a.reshape(-1, 3), axis=0)) > 4


def test_a_changed_file_is_refused_rather_than_rendered(tmp_path):
    model = tmp_path / "tri.obj"
    model.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    blob = pickle.dumps(tessera.load(model))
    model.write_text("v 0 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(OSError, match="differs"):
        tessera.render(pickle.loads(blob), 32, 32)


def test_bad_input_raises_and_the_interpreter_lives(tmp_path):
    with pytest.raises(OSError):
        tessera.load(tmp_path / "missing.glb")
    broken = tmp_path / "broken.gltf"
    broken.write_text('{"asset": {"version": "2.0"}, "meshes": [{"primitives": [{"attributes": {"POSITION": 7}}]}]}')
    with pytest.raises(ValueError):
        tessera.load(broken)
    with pytest.raises(ValueError, match="spp"):
        tessera.render(textured_scene(), 32, 32, spp=3)
    with pytest.raises(TypeError, match="unexpected keyword"):
        tessera.render(textured_scene(), 32, 32, bogus=1)
    with pytest.raises(ValueError, match="shading"):
        tessera.render(textured_scene(), 32, 32, shading="nope")


def test_renders_run_in_threads_at_once():
    scene = tessera.load(ENGINE)
    results = [None] * 4

    def work(k):
        cam = tessera.Camera.look_at((np.sin(k) * 400, 100, np.cos(k) * 400), (0, 0, 0))
        results[k] = tessera.render(scene, 120, 90, camera=cam)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(4):
        cam = tessera.Camera.look_at((np.sin(k) * 400, 100, np.cos(k) * 400), (0, 0, 0))
        assert np.array_equal(results[k], tessera.render(scene, 120, 90, camera=cam))


def turntable_view(scene, k, n=6):
    a = 2 * np.pi * k / n
    cam = tessera.Camera.look_at((2.5 * np.sin(a), 1.2, 2.5 * np.cos(a)), (0, 0, 0))
    return tessera.render(scene, 80, 60, camera=cam, spp=4)


def test_a_dask_cluster_renders_what_a_serial_loop_renders():
    distributed = pytest.importorskip("dask.distributed")
    scene = tessera.load(BOX)
    serial = [turntable_view(scene, k) for k in range(6)]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        futures = client.map(turntable_view, [scene] * 6, range(6))
        parallel = client.gather(futures)
        workers = {w for w in client.has_what() if client.has_what()[w]}
    assert len(workers) >= 1
    for a, b in zip(serial, parallel):
        assert np.array_equal(a, b)
    assert not np.array_equal(serial[0], serial[3]), "the views differ"
