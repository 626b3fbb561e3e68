#!/usr/bin/env python3
"""Writes the small OBJ models the figures of §11.2.2 and §12.1 draw (run from this folder).

Each is written out by hand from its definition, so that the figure shows exactly the
configuration the text describes.
"""
import math


def write(name, verts, faces, uvs=None, comment=""):
    with open(name, "w") as f:
        f.write(f"# {comment}\n")
        for v in verts:
            f.write("v %.6f %.6f %.6f\n" % tuple(v))
        for t in uvs or []:
            f.write("vt %.6f %.6f\n" % tuple(t))
        for face in faces:
            if uvs:
                f.write("f " + " ".join(f"{v + 1}/{t + 1}" for v, t in face) + "\n")
            else:
                f.write("f " + " ".join(str(v + 1) for v in face) + "\n")


# Figure 11.11: one triangle with texture coordinates at its corners.
write("triangle.obj",
      [(-1.0, -0.8, 0.0), (1.2, -0.6, 0.0), (-0.2, 1.0, 0.0)],
      [[(0, 0), (1, 1), (2, 2)]],
      uvs=[(0.1, 0.15), (0.9, 0.25), (0.4, 0.9)],
      comment="Figure 11.11: a single triangle with interpolated texture coordinates")

# Figure 11.12: an icosahedron whose 20 triangles each get an undistorted equilateral triangle
# of texture space, laid out in a strip (zero distortion, every edge a seam).
p = (1 + 5 ** 0.5) / 2
ico_v = [(-1, p, 0), (1, p, 0), (-1, -p, 0), (1, -p, 0), (0, -1, p), (0, 1, p), (0, -1, -p),
         (0, 1, -p), (p, 0, -1), (p, 0, 1), (-p, 0, -1), (-p, 0, 1)]
ico_f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
uvs, faces = [], []
side = 1 / 5.6
h = side * 3 ** 0.5 / 2
for k, tri in enumerate(ico_f):
    col, row = k % 10, k // 10
    x0, y0 = 0.02 + col * side / 2, 0.3 + row * (h + 0.08)
    if col % 2 == 0:
        corners = [(x0, y0), (x0 + side, y0), (x0 + side / 2, y0 + h)]
    else:
        corners = [(x0, y0 + h), (x0 + side / 2, y0), (x0 + side, y0 + h)]
    base = len(uvs)
    uvs += corners
    faces.append([(tri[i], base + i) for i in range(3)])
write("icosahedron.obj", [tuple(c / 1.902 for c in v) for v in ico_v], faces, uvs=uvs,
      comment="Figure 11.12: an icosahedron, each triangle its own undistorted piece of texture space")

# Figure 12.1: an interior edge shared by three triangles (left) and by two (right).
write("edge-nonmanifold.obj",
      [(0, -1, 0), (0, 1, 0), (-1.2, 0, 0), (1.2, 0, 0), (0, 0, 1.2)],
      [(0, 1, 2), (1, 0, 3), (0, 1, 4)],
      comment="Figure 12.1, left: an edge with three triangles")
write("edge-manifold.obj",
      [(0, -1, 0), (0, 1, 0), (-1.2, 0, 0), (1.2, 0, 0)],
      [(0, 1, 2), (1, 0, 3)],
      comment="Figure 12.1, right: an edge with two triangles")


def fan(center, n, radius, z, start=0.0, span=2 * math.pi, closed=True):
    ring = [(center[0] + radius * math.cos(start + span * k / n),
             center[1] + radius * math.sin(start + span * k / n), z)
            for k in range(n + (0 if closed else 1))]
    return ring


# Figure 12.2: a vertex where two cones of triangles meet at their tips (left) and one
# fan around a vertex (right).
verts = [(0, 0, 0)]
faces = []
for sign in (1, -1):
    ring = fan((0, 0), 6, 1.0, sign * 0.9)
    base = len(verts)
    verts += ring
    for k in range(6):
        a, b = base + k, base + (k + 1) % 6
        faces.append((0, a, b) if sign > 0 else (0, b, a))
write("vertex-nonmanifold.obj", verts, faces,
      comment="Figure 12.2, left: two cones touching at one vertex")
ring = fan((0, 0), 6, 1.0, 0.0)
write("vertex-manifold.obj", [(0, 0, 0.3)] + ring,
      [(0, 1 + k, 1 + (k + 1) % 6) for k in range(6)],
      comment="Figure 12.2, right: one fan around a vertex")

# Figure 12.3: at the boundary, an edge with one triangle, a vertex with one edge-connected
# set of triangles (manifold with boundary) and a vertex with two (not).
verts = [(-2.6, 0, 0), (-1.6, 0, 0), (-2.1, 0.9, 0)]
faces = [(0, 1, 2)]
half = fan((0, 0), 3, 1.0, 0.0, start=0.0, span=math.pi, closed=False)
base = len(verts)
verts += [(0, 0, 0)] + half
faces += [(base, base + 1 + k, base + 2 + k) for k in range(3)]
base = len(verts)
verts += [(2.4, 0, 0), (3.3, 0.4, 0), (3.1, 1.0, 0), (1.5, -0.4, 0), (1.7, -1.0, 0)]
faces += [(base, base + 1, base + 2), (base, base + 3, base + 4)]
write("boundary.obj", verts, faces,
      comment="Figure 12.3: a boundary edge, a boundary vertex with one fan, a vertex with two")

# Figure 12.4: triangles (B, A, C) and (D, C, A) agree in orientation; (B, A, C) and (A, C, D)
# do not.
A, B, C, D = (0, 0, 0), (-1, 1, 0), (1, 1.2, 0), (0.2, -1.2, 0)
write("orientation-consistent.obj", [A, B, C, D], [(1, 0, 2), (3, 2, 0)],
      comment="Figure 12.4: (B,A,C) and (D,C,A), consistently oriented")
write("orientation-inconsistent.obj", [A, B, C, D], [(1, 0, 2), (0, 2, 3)],
      comment="Figure 12.4: (B,A,C) and (A,C,D), inconsistently oriented")

# Figure 12.5: a triangulated Möbius band.
n, w = 40, 0.45
verts = []
for k in range(n):
    t = 2 * math.pi * k / n
    for s in (-w, w):
        r = 1 + s * math.cos(t / 2)
        verts.append((r * math.cos(t), r * math.sin(t), s * math.sin(t / 2)))
faces = []
for k in range(n):
    a, b = 2 * k, 2 * k + 1
    if k + 1 < n:
        c, d = 2 * k + 2, 2 * k + 3
    else:  # the half twist: the band's last column meets the first upside down
        c, d = 1, 0
    faces += [(a, c, b), (b, c, d)]
write("mobius.obj", verts, faces, comment="Figure 12.5: a triangulated Möbius band")
