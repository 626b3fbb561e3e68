"""Scenes: built from files, arrays or trimesh objects, and pickled as the recipe that builds them.

A `Scene` keeps the list of steps that made it (load a file, add a mesh, add a light, set an
environment) and builds the native scene from them on first use. Pickling sends the steps, not
the native scene: a mesh's arrays travel with it; a file travels as its path and the SHA-256 of
its bytes, checked when the scene is rebuilt, so a worker that sees a different file raises
instead of rendering a different picture.
"""

import hashlib
import os

import numpy as np

from . import _tessera


def _digest(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _floats(a, columns, what, rows=None):
    """A C-ordered little-endian float32 array of `columns` columns (any float or int dtype)."""
    a = np.asarray(a)
    if a.dtype.kind not in "fiub":
        raise ValueError(f"{what}: expected numbers, got dtype {a.dtype}")
    a = np.ascontiguousarray(a, dtype="<f4")
    if isinstance(columns, tuple):
        if a.ndim != 2 or a.shape[1] not in columns:
            raise ValueError(f"{what}: expected shape (n, {' or '.join(map(str, columns))}), got {a.shape}")
    elif a.ndim != 2 or a.shape[1] != columns:
        raise ValueError(f"{what}: expected shape (n, {columns}), got {a.shape}")
    if rows is not None and a.shape[0] != rows:
        raise ValueError(f"{what}: {a.shape[0]} rows, but there are {rows} vertices")
    if not np.isfinite(a).all():
        raise ValueError(f"{what}: contains NaN or infinity")
    return a


def _faces(f, n):
    f = np.asarray(f)
    if f.dtype.kind not in "iu":
        raise ValueError(f"faces: expected integers, got dtype {f.dtype}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"faces: expected shape (m, 3), got {f.shape}")
    if f.size and (f.min() < 0 or f.max() >= n):
        raise ValueError(f"faces: indices must lie in [0, {n}), got [{f.min()}, {f.max()}]")
    return np.ascontiguousarray(f, dtype="<u4")


def _srgb_to_linear(c):
    """The sRGB transfer function's inverse (IEC 61966-2-1); alpha, a fourth column, stays."""
    rgb = np.where(c[:, :3] <= 0.04045, c[:, :3] / 12.92, ((c[:, :3] + 0.055) / 1.055) ** 2.4)
    return np.concatenate([rgb, c[:, 3:]], axis=1)


def _texture(t):
    """(bytes, width, height, channels, is_float) of an image array (H, W[, C]), rows top first."""
    if t is None:
        return None
    if hasattr(t, "convert") and hasattr(t, "size"):  # a PIL image
        t = np.asarray(t.convert("RGBA"))
    t = np.asarray(t)
    if t.ndim == 2:
        t = t[:, :, None]
    if t.ndim != 3 or t.shape[2] not in (1, 2, 3, 4):
        raise ValueError(f"texture: expected shape (H, W), (H, W, 3) or (H, W, 4), got {t.shape}")
    h, w, c = t.shape
    if t.dtype == np.uint8:
        return (np.ascontiguousarray(t).tobytes(), w, h, c, False)
    if t.dtype.kind == "f":
        return (np.ascontiguousarray(t, dtype="<f4").tobytes(), w, h, c, True)
    raise ValueError(f"texture: expected uint8 or float pixels, got dtype {t.dtype}")


class Material:
    """How a mesh is shaded.

    `model` is one of tessera's shading models ("unlit", "lambert", "phong", "blinn-phong",
    "gooch", "toon", "pbr"); `metallic` and `roughness` (0..1) make a glTF metallic-roughness
    material, shaded with "pbr" unless another model is named.
    """

    def __init__(self, base_color=(0.8, 0.8, 0.8), model=None, metallic=None, roughness=None,
                 specular=0.25, shininess=32.0, emission=(0.0, 0.0, 0.0), name="mesh"):
        c = [float(x) for x in base_color]
        if len(c) == 3:
            c.append(1.0)
        if len(c) != 4:
            raise ValueError("base_color: 3 or 4 numbers")
        if model is None:
            model = "pbr" if (metallic is not None or roughness is not None) else "blinn-phong"
        self.base_color = tuple(c)
        self.model = str(model)
        self.metallic = None if metallic is None else float(metallic)
        self.roughness = None if roughness is None else float(roughness)
        self.specular = float(specular)
        self.shininess = float(shininess)
        self.emission = tuple(float(x) for x in emission)
        self.name = str(name)

    def _kwargs(self):
        return dict(model=self.model, base_color=list(self.base_color), metallic=self.metallic,
                    roughness=self.roughness, specular=self.specular, shininess=self.shininess,
                    emission=list(self.emission), name=self.name)

    def __repr__(self):
        return f"Material(base_color={self.base_color}, model={self.model!r})"


class Mesh:
    """Triangles with optional per-vertex normals, UVs (v up, as OpenGL and trimesh), linear
    RGB(A) colours and a texture image (H, W, C), and a material."""

    def __init__(self, vertices, faces, normals=None, uvs=None, colors=None, texture=None,
                 material=None):
        self.vertices = _floats(vertices, 3, "vertices")
        n = len(self.vertices)
        self.faces = _faces(faces, n)
        self.normals = None if normals is None else _floats(normals, 3, "normals", n)
        self.uvs = None if uvs is None else _floats(uvs, 2, "uvs", n)
        if colors is not None:
            colors = np.asarray(colors)
            if colors.dtype == np.uint8:
                colors = _srgb_to_linear(colors.astype(np.float64) / 255.0)  # 8-bit colours are sRGB
            colors = _floats(colors, (3, 4), "colors", n)
        self.colors = colors
        self.texture = texture
        if texture is not None and self.uvs is None:
            raise ValueError("a texture needs uvs")
        self.material = material if material is not None else Material()

    @classmethod
    def from_trimesh(cls, mesh, material=None):
        """A trimesh.Trimesh with its vertex normals, UVs and texture, or vertex colours."""
        uvs = texture = colors = None
        visual = getattr(mesh, "visual", None)
        kind = getattr(visual, "kind", None)
        if kind == "texture" and getattr(visual, "uv", None) is not None:
            uvs = visual.uv
            image = getattr(getattr(visual, "material", None), "image", None)
            if image is None:
                image = getattr(getattr(visual, "material", None), "baseColorTexture", None)
            texture = None if image is None else np.asarray(image.convert("RGBA"))
        elif kind == "vertex":
            colors = np.asarray(visual.vertex_colors)[:, :4]
        return cls(mesh.vertices, mesh.faces, normals=mesh.vertex_normals, uvs=uvs,
                   colors=colors, texture=texture, material=material)

    def _step(self, transform):
        t = None
        if transform is not None:
            t = np.asarray(transform, dtype=np.float64)
            if t.shape != (4, 4) or not np.isfinite(t).all():
                raise ValueError("transform: a finite 4 × 4 matrix")
            t = [float(x) for x in t.reshape(-1)]
        colors = None if self.colors is None else (self.colors.tobytes(), self.colors.shape[1])
        return ("mesh", dict(
            positions=self.vertices.tobytes(),
            faces=self.faces.tobytes(),
            normals=None if self.normals is None else self.normals.tobytes(),
            uvs=None if self.uvs is None else self.uvs.tobytes(),
            colors=None if colors is None else colors[0],
            color_channels=3 if colors is None else colors[1],
            texture=_texture(self.texture),
            transform=t,
            **self.material._kwargs(),
        ))


class Light:
    """A light. Its colour times its intensity is the radiance E/π a white Lambertian surface
    facing it reflects (point and spot lights: divided by the squared distance)."""

    def __init__(self, kind, position=(0, 0, 0), direction=(0, -1, 0), color=(1, 1, 1),
                 intensity=1.0, range=None, inner_cone_deg=0.0, outer_cone_deg=45.0):
        self.kind = kind
        self.args = dict(position=[float(x) for x in position],
                         direction=[float(x) for x in direction],
                         color=[float(x) for x in color], intensity=float(intensity),
                         range=None if range is None else float(range),
                         inner_cone_deg=float(inner_cone_deg), outer_cone_deg=float(outer_cone_deg))

    @classmethod
    def directional(cls, direction, color=(1, 1, 1), intensity=1.0):
        """Light travelling along `direction`."""
        return cls("directional", direction=direction, color=color, intensity=intensity)

    @classmethod
    def point(cls, position, color=(1, 1, 1), intensity=1.0, range=None):
        return cls("point", position=position, color=color, intensity=intensity, range=range)

    @classmethod
    def spot(cls, position, direction, inner_cone_deg=20.0, outer_cone_deg=30.0,
             color=(1, 1, 1), intensity=1.0, range=None):
        return cls("spot", position=position, direction=direction, color=color,
                   intensity=intensity, range=range, inner_cone_deg=inner_cone_deg,
                   outer_cone_deg=outer_cone_deg)

    def __repr__(self):
        return f"Light({self.kind!r}, {self.args})"


class Scene:
    """What to render: meshes, lights, a camera of its own (from a file) and an environment."""

    def __init__(self):
        self._steps = []
        self._native = None

    # Building.

    @classmethod
    def load(cls, path, allow_outside_paths=False, crease_angle_deg=None):
        """A scene file (.toml) or a model (.gltf, .glb, .obj, .ply, .off, .stl)."""
        path = os.fspath(path)
        s = cls()
        s._steps.append(("load", dict(path=os.path.abspath(path), sha256=_digest(path),
                                      allow_outside_paths=bool(allow_outside_paths),
                                      crease_angle_deg=crease_angle_deg)))
        # Load now, so that a bad file raises here (the digest was just taken).
        s._native = _tessera.NativeScene.load(os.path.abspath(path), bool(allow_outside_paths),
                                              crease_angle_deg)
        return s

    @classmethod
    def from_arrays(cls, vertices, faces, normals=None, uvs=None, colors=None, texture=None,
                    material=None):
        """One mesh from numpy arrays: vertices (n, 3), faces (m, 3), optional normals
        (n, 3), uvs (n, 2), colors (n, 3|4) and a texture image (H, W, C)."""
        s = cls()
        s.add(Mesh(vertices, faces, normals, uvs, colors, texture, material))
        return s

    @classmethod
    def from_trimesh(cls, mesh_or_scene):
        """A trimesh.Trimesh, or a trimesh.Scene with each geometry at its node's transform."""
        s = cls()
        if hasattr(mesh_or_scene, "graph") and hasattr(mesh_or_scene, "geometry"):
            for node in mesh_or_scene.graph.nodes_geometry:
                transform, name = mesh_or_scene.graph[node]
                s.add(mesh_or_scene.geometry[name], transform=transform)
        else:
            s.add(mesh_or_scene)
        return s

    def add(self, item, transform=None):
        """Adds a `Mesh`, a trimesh.Trimesh (at `transform`, a 4 × 4 object → world matrix)
        or a `Light` (the first light replaces the default key and fill light). Returns self."""
        if isinstance(item, Light):
            self._steps.append(("light", dict(kind=item.kind, **item.args)))
        elif isinstance(item, Mesh):
            self._steps.append(item._step(transform))
        elif hasattr(item, "vertices") and hasattr(item, "faces"):
            self._steps.append(Mesh.from_trimesh(item)._step(transform))
        else:
            raise TypeError(f"cannot add a {type(item).__name__}: a Mesh, a Light or a trimesh.Trimesh")
        if self._native is not None:
            self._apply(self._native, self._steps[-1])
        return self

    def set_environment(self, image="sky", intensity=1.0):
        """Environment light and background: a latitude–longitude image file or "sky"."""
        if image != "sky":
            image = os.path.abspath(os.fspath(image))
        self._steps.append(("environment", dict(spec=image, intensity=float(intensity))))
        if self._native is not None:
            self._apply(self._native, self._steps[-1])
        return self

    # The native scene.

    @staticmethod
    def _apply(native, step):
        kind, args = step
        if kind == "mesh":
            native.add_mesh(**args)
        elif kind == "light":
            native.add_light(**args)
        elif kind == "environment":
            native.set_environment(args["spec"], args["intensity"])

    def _build(self):
        if self._native is None:
            steps = self._steps
            if steps and steps[0][0] == "load":
                a = steps[0][1]
                if _digest(a["path"]) != a["sha256"]:
                    raise OSError(f"{a['path']}: the file differs from the one this scene was loaded from")
                native = _tessera.NativeScene.load(a["path"], a["allow_outside_paths"], a["crease_angle_deg"])
                rest = steps[1:]
            else:
                native = _tessera.NativeScene.empty()
                rest = steps
            for step in rest:
                self._apply(native, step)
            self._native = native
        return self._native

    def __getstate__(self):
        return {"steps": self._steps}

    def __setstate__(self, state):
        self._steps = state["steps"]
        self._native = None

    # Facts.

    @property
    def triangle_count(self):
        return self._build().triangle_count()

    @property
    def bounds(self):
        """(min, max) corners of the world-space bounding box, or None when empty."""
        b = self._build().bounds()
        return None if b is None else (np.array(b[0]), np.array(b[1]))

    @property
    def warnings(self):
        return self._build().warnings()

    def __repr__(self):
        kinds = [k for k, _ in self._steps]
        return f"Scene({', '.join(kinds) or 'empty'})"


def load(path, **kwargs):
    """A scene file (.toml) or a model (.gltf, .glb, .obj, .ply, .off, .stl) as a `Scene`."""
    return Scene.load(path, **kwargs)
