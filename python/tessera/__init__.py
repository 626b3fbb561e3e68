"""tessera: a CPU renderer with no GPU or display needed.

Meshes in (numpy arrays, trimesh objects, glTF, OBJ, PLY, STL, OFF files, tessera scene files),
images out (numpy arrays: 8-bit sRGB exactly as `tessera render` writes a PNG, or linear float32,
with depth, normals, positions, UVs, ids and coverage on request).

    import tessera
    scene = tessera.load("model.glb")
    image = tessera.render(scene, 640, 480)                 # (480, 640, 3) uint8

Scenes and cameras pickle, and a render depends only on them and its arguments, so Dask, Ray or
multiprocessing can spread renders over workers and get the same bytes back.
"""

from ._scene import Scene, Mesh, Material, Light, load
from ._camera import Camera
from ._render import render, check, repair
from . import _tessera

__version__ = _tessera.__version__

__all__ = [
    "Scene",
    "Mesh",
    "Material",
    "Light",
    "Camera",
    "load",
    "render",
    "check",
    "repair",
]
