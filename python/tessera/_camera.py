"""Cameras: look-at, OpenCV intrinsics and orthographic, each a camera → world pose in
tessera's convention (the camera looks down its −z axis with +y up, as glTF's cameras do)."""

import numpy as np


def _look_at(eye, target, up):
    eye, target, up = (np.asarray(v, dtype=np.float64).reshape(3) for v in (eye, target, up))
    z = eye - target
    if not np.linalg.norm(z) > 0:
        raise ValueError("look_at: the eye is on the target")
    z = z / np.linalg.norm(z)
    x = np.cross(up, z)
    if not np.linalg.norm(x) > 1e-9:
        raise ValueError("look_at: the up vector is parallel to the view direction")
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, eye
    return m


class Camera:
    """A camera: its kind ("perspective", "orthographic" or "intrinsics"), its pose (a 4 × 4
    camera → world matrix) and its numbers. Near and far planes left as None are fitted to
    the scene at render time."""

    def __init__(self, kind, pose, params, znear=None, zfar=None):
        pose = np.asarray(pose, dtype=np.float64)
        if pose.shape != (4, 4) or not np.isfinite(pose).all():
            raise ValueError("pose: a finite 4 × 4 camera → world matrix")
        self.kind = kind
        self.pose = pose
        self.params = tuple(float(p) for p in params)
        self.znear = None if znear is None else float(znear)
        self.zfar = None if zfar is None else float(zfar)

    @classmethod
    def look_at(cls, eye, target, up=(0.0, 1.0, 0.0), yfov_deg=40.0, znear=None, zfar=None):
        """A perspective camera at `eye` looking at `target`, `up` roughly up on screen, with
        a vertical field of view of `yfov_deg` degrees (the width follows the image)."""
        if not 0 < yfov_deg < 180:
            raise ValueError("yfov_deg: between 0 and 180")
        return cls("perspective", _look_at(eye, target, up), [np.radians(yfov_deg)], znear, zfar)

    @classmethod
    def perspective(cls, pose=None, yfov_deg=40.0, znear=None, zfar=None):
        """A perspective camera at a camera → world `pose` (identity: at the origin looking
        down −z)."""
        return cls("perspective", np.eye(4) if pose is None else pose, [np.radians(yfov_deg)],
                   znear, zfar)

    @classmethod
    def from_intrinsics(cls, fx, fy, cx, cy, width, height, pose=None, znear=0.05, zfar=100.0):
        """A pinhole camera from OpenCV intrinsics for a `width` × `height` image: a point at
        camera coordinates (x right, y down, z forward, OpenCV's) lands on pixel
        (fx·x/z + cx, fy·y/z + cy), pixel centres at integers. `pose` is the camera → world
        matrix in tessera's convention (looking down −z, y up); to use an OpenCV pose, right-
        multiply it by diag(1, −1, −1, 1)."""
        return cls("intrinsics", np.eye(4) if pose is None else pose,
                   [fx, fy, cx, cy, int(width), int(height)], znear, zfar)

    @classmethod
    def orthographic(cls, eye, target, up=(0.0, 1.0, 0.0), ymag=1.0, znear=None, zfar=None):
        """A parallel projection seeing `ymag` above and below the view axis (the width
        follows the image)."""
        if not ymag > 0:
            raise ValueError("ymag: positive")
        return cls("orthographic", _look_at(eye, target, up), [ymag], znear, zfar)

    @property
    def eye(self):
        return self.pose[:3, 3].copy()

    def _spec(self, bounds):
        """(kind, row-major pose, numbers) for the native renderer, near and far fitted to the
        scene's bounds where not given."""
        znear, zfar = self.znear, self.zfar
        if znear is None or zfar is None:
            if bounds is None:
                c, r = np.zeros(3), 1.0
            else:
                c, r = (bounds[0] + bounds[1]) / 2, max(np.linalg.norm(bounds[1] - bounds[0]) / 2, 1e-6)
            forward = -self.pose[:3, 2] / np.linalg.norm(self.pose[:3, 2])
            d = float(np.dot(c - self.eye, forward))
            if self.kind == "orthographic":
                fit_near, fit_far = d - 1.1 * r, d + 1.1 * r
            else:
                fit_far = max(d + r, 1e-3) * 1.1
                fit_near = max((d - r) * 0.9, fit_far * 1e-5)
            znear = fit_near if znear is None else znear
            zfar = fit_far if zfar is None else zfar
        pose = [float(x) for x in self.pose.reshape(-1)]
        if self.kind == "perspective":
            return ("perspective", pose, [self.params[0], znear, zfar])
        if self.kind == "orthographic":
            return ("orthographic", pose, [self.params[0], znear, zfar])
        return ("intrinsics", pose, list(self.params) + [znear, zfar])

    def __repr__(self):
        return f"Camera({self.kind!r}, eye={self.eye.tolist()}, params={self.params})"
