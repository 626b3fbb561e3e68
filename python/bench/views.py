"""100 views of a 100 k-triangle mesh at 640 × 480: tessera in one process, tessera on a
two-worker Dask cluster, and pyrender (offscreen through OSMesa) when it can run here.

    python python/bench/views.py [--views N]

Needs tessera (pip install ./python), trimesh and dask[distributed]; pyrender is timed when
`import pyrender` works with PYOPENGL_PLATFORM=osmesa (Debian's libosmesa6, and
PyOpenGL ≥ 3.1.7, newer than the 3.1.0 pyrender pins). Prints a Markdown table; the times are
wall-clock for the whole set of views, after one warm-up view each.
"""

import argparse
import os
import time

import numpy as np
import trimesh

import tessera

W, H = 640, 480


def poses(n):
    out = []
    for k in range(n):
        a = 2 * np.pi * k / n
        out.append(((3.2 * np.sin(a), 1.2, 3.2 * np.cos(a)), (0.0, 0.0, 0.0)))
    return out


def view(scene, eye, target, threads=None):
    cam = tessera.Camera.look_at(eye, target, yfov_deg=40)
    options = {} if threads is None else {"threads": threads}
    return tessera.render(scene, W, H, camera=cam, **options)


def time_serial(scene, views, threads=None):
    view(scene, *views[0], threads=threads)
    t = time.perf_counter()
    images = [view(scene, e, c, threads) for e, c in views]
    return time.perf_counter() - t, images


def time_dask(scene, views):
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        remote = client.scatter(scene, broadcast=True)
        client.gather(client.map(view, [remote] * 2, *zip(*views[:2]), threads=1, pure=False))
        t = time.perf_counter()
        images = client.gather(client.map(view, [remote] * len(views), *zip(*views), threads=1,
                                          pure=False))
        return time.perf_counter() - t, images


def time_pyrender(mesh, views):
    os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
    try:
        import pyrender
    except Exception as e:  # noqa: BLE001 - any failure means "cannot run here"
        return None, f"pyrender did not import: {e}"
    try:
        scene = pyrender.Scene(ambient_light=[0.1, 0.1, 0.1])
        scene.add(pyrender.Mesh.from_trimesh(mesh))
        cam = scene.add(pyrender.PerspectiveCamera(yfov=np.radians(40), aspectRatio=W / H))
        light = scene.add(pyrender.DirectionalLight(intensity=3.0))
        r = pyrender.OffscreenRenderer(W, H)

        def one(eye, target):
            pose = tessera.Camera.look_at(eye, target).pose
            scene.set_pose(cam, pose)
            scene.set_pose(light, pose)
            return r.render(scene)[0]

        one(*views[0])
        t = time.perf_counter()
        for e, c in views:
            one(e, c)
        dt = time.perf_counter() - t
        r.delete()
        return dt, None
    except Exception as e:  # noqa: BLE001
        return None, f"pyrender failed: {e}"


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--views", type=int, default=100)
    args = p.parse_args()
    mesh = trimesh.creation.uv_sphere(radius=1.0, count=[158, 158])
    views = poses(args.views)
    scene = tessera.Scene.from_trimesh(mesh)
    print(f"{len(mesh.faces)} triangles, {args.views} views at {W}×{H}, {os.cpu_count()} CPUs\n")
    rows = []
    t_all, images = time_serial(scene, views)
    rows.append(("tessera, one process, all cores", t_all))
    t_one, _ = time_serial(scene, views, threads=1)
    rows.append(("tessera, one process, one thread", t_one))
    t_dask, dask_images = time_dask(scene, views)
    same = all(np.array_equal(a, b) for a, b in zip(images, dask_images))
    rows.append((f"tessera, Dask LocalCluster, 2 workers × 1 thread (same images: {same})", t_dask))
    t_py, why = time_pyrender(mesh, views)
    if t_py is not None:
        rows.append(("pyrender, OSMesa (Mesa llvmpipe), one process", t_py))
    print("| renderer | total s | ms per view | / tessera one thread |")
    print("|---|---:|---:|---:|")
    for name, t in rows:
        print(f"| {name} | {t:.2f} | {1e3 * t / args.views:.1f} | {t / t_one:.2f} |")
    if why:
        print(f"\n{why}")


if __name__ == "__main__":
    main()
