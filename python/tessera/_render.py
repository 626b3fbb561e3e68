"""render, check and repair: numpy arrays out of the native renderer and mesh tools."""

import json

import numpy as np

from . import _tessera
from ._camera import Camera
from ._scene import Scene

# How each output variable comes back: its channels and its dtype.
_AOV_DTYPES = {"instance": np.int32, "material": np.int32}


def _scene_of(scene_or_arrays):
    if isinstance(scene_or_arrays, Scene):
        return scene_or_arrays
    if isinstance(scene_or_arrays, (tuple, list)) and len(scene_or_arrays) == 2:
        return Scene.from_arrays(*scene_or_arrays)
    if hasattr(scene_or_arrays, "vertices") and hasattr(scene_or_arrays, "faces"):
        return Scene.from_trimesh(scene_or_arrays)
    if hasattr(scene_or_arrays, "graph") and hasattr(scene_or_arrays, "geometry"):
        return Scene.from_trimesh(scene_or_arrays)
    raise TypeError("expected a tessera.Scene, (vertices, faces) or a trimesh object")


def render(scene, width, height, camera=None, spp=1, shading=None, filter=None, backend=None,
           aov=None, linear=False, environment=None, env_intensity=1.0, **options):
    """Renders `scene` at `width` × `height`.

    Returns an (H, W, 3) uint8 array, sRGB-encoded: the same bytes `tessera render` writes to
    a PNG for the same settings (with `linear=True`, float32 linear radiance instead). With
    `aov=[...]` ("depth", "normal", "position", "uv", "instance", "material", "mask" or
    "coverage"), a dict with "color" and each of them: depth (H, W) float32 is the distance
    along the view axis, +inf where nothing is; normal and position (H, W, 3); uv (H, W, 2);
    instance and material (H, W) int32, −1 where nothing is; mask (H, W), the share of the
    pixel's samples a surface covers.

    `camera` is a `tessera.Camera` (default: the scene's own, else one that frames the scene
    for this image); `shading`, `filter` and `backend` are the command line's words;
    `environment` is a latitude–longitude image or "sky". Other keyword options: exposure,
    tonemap, normals, interpolation, cull, lines, line_width, crease_angle, shadows,
    shadow_resolution, max_aniso, background, ambient, threads, seed, max_depth, env_samples.
    The interpreter is released while rendering.
    """
    scene = _scene_of(scene)
    native = scene._build()
    if environment is not None:
        key = (environment, float(env_intensity))
        cache = scene.__dict__.setdefault("_env_variants", {})
        if key not in cache:
            variant = Scene()
            variant._steps = list(scene._steps)
            variant.set_environment(environment, env_intensity)
            cache[key] = variant._build()
        native = cache[key]
    spec = None
    if camera is not None:
        if not isinstance(camera, Camera):
            raise TypeError("camera: a tessera.Camera")
        spec = camera._spec(scene.bounds)
    width, height = int(width), int(height)
    aovs = None if aov is None else [aov] if isinstance(aov, str) else list(aov)
    color, layers = _tessera.render(native, width, height, spec, int(spp), shading, filter,
                                    backend, aovs, bool(linear), options or None)
    if linear:
        image = np.frombuffer(color, dtype="<f4").reshape(height, width, 3).copy()
    else:
        image = np.frombuffer(color, dtype=np.uint8).reshape(height, width, 3).copy()
    if aovs is None:
        return image
    out = {"color": image}
    for name, data, channels in layers:
        a = np.frombuffer(data, dtype="<f4").reshape(height, width, channels)
        if channels == 1:
            a = a[:, :, 0]
        dtype = _AOV_DTYPES.get(name)
        out[name] = a.astype(dtype) if dtype is not None else a.copy()
    return out


def check(scene_or_arrays, weld=False):
    """The topology report of `tessera check --json` (§12.1.1): counts, boundary and
    non-manifold edges and vertices, components, boundary loops, Euler characteristic, genus,
    watertight, manifold, orientation, self-intersections, surface area. `weld` merges
    vertices at equal positions first (what STL files need)."""
    scene = _scene_of(scene_or_arrays)
    report = json.loads(_tessera.check(scene._build(), bool(weld)))
    steps = scene._steps
    if steps and steps[0][0] == "load":
        report["path"] = steps[0][1]["path"]
    return report


def repair(scene_or_arrays, weld=True, split_nonmanifold=False, fill_holes=False,
           max_hole_edges=None):
    """`tessera repair` on the scene's meshes taken as one: returns (vertices (n, 3) float32,
    faces (m, 3) uint32, report dict)."""
    scene = _scene_of(scene_or_arrays)
    positions, faces, report = _tessera.repair(scene._build(), bool(weld), bool(split_nonmanifold),
                                               bool(fill_holes), max_hole_edges)
    v = np.frombuffer(positions, dtype="<f4").reshape(-1, 3).copy()
    f = np.frombuffer(faces, dtype="<u4").reshape(-1, 3).copy()
    return v, f, json.loads(report)
