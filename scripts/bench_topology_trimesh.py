#!/usr/bin/env python3
"""trimesh on the mesh of `cargo bench -p tessera --bench topology`: the same 1000 × 501 UV
sphere (built here with numpy the same way, seam and pole vertices duplicated exactly), timed for
the equivalent of tessera's welded report: exact vertex merge, edges and their valence,
watertightness, winding consistency, connected components, Euler number.
Run: python3 scripts/bench_topology_trimesh.py  (needs trimesh, networkx, scipy)"""
import time, resource
import numpy as np
import trimesh

def uv_sphere(segments=1000, rings=501):
    rows = []
    for r in range(rings + 1):
        v = r / rings
        theta = np.float32(np.pi * (1.0 - v))
        s = np.arange(segments + 1) % segments
        phi = (2 * np.pi * s / segments).astype(np.float32)
        if r == 0:
            p = np.tile([0.0, -1.0, 0.0], (segments + 1, 1))
        elif r == rings:
            p = np.tile([0.0, 1.0, 0.0], (segments + 1, 1))
        else:
            p = np.stack([np.sin(theta) * np.sin(phi), np.full(segments + 1, np.cos(theta)), np.sin(theta) * np.cos(phi)], axis=1)
        rows.append(p)
    pos = np.concatenate(rows).astype(np.float32)
    row = segments + 1
    faces = []
    for r in range(rings):
        a = r * row + np.arange(segments)
        b, c = a + 1, a + row
        d = c + 1
        if r != 0:
            faces.append(np.stack([a, b, d], axis=1))
        if r != rings - 1:
            faces.append(np.stack([a, d, c], axis=1))
    return pos, np.concatenate(faces)

def report(pos, faces):
    m = trimesh.Trimesh(vertices=pos, faces=faces, process=False)
    m.merge_vertices(merge_tex=True, merge_norm=True, digits_vertex=12)
    e = m.edges_unique
    counts = np.bincount(m.edges_unique_inverse, minlength=len(e))
    comps = trimesh.graph.connected_components(m.face_adjacency, nodes=np.arange(len(m.faces)), min_len=1)
    return dict(V=len(m.vertices), E=len(e), F=len(m.faces), boundary=int((counts == 1).sum()),
                watertight=m.is_watertight, winding=m.is_winding_consistent, components=len(comps), euler=m.euler_number)

pos, faces = uv_sphere()
print(f"mesh: {len(faces)} triangles, {len(pos)} vertices")
times = []
for _ in range(3):
    t = time.perf_counter()
    r = report(pos, faces)
    times.append((time.perf_counter() - t) * 1e3)
print(r)
print(f"trimesh report median {sorted(times)[1]:.1f} ms; peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")
