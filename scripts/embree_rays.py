#!/usr/bin/env python3
"""Traces the rays `tessera bench --rays primary --rays-out DIR` wrote with Intel Embree (the
`embreex` package), on the same triangles, and prints its closest-hit throughput as JSON.

    python3 scripts/embree_rays.py DIR [--rounds 5]

Embree gets the triangles as one indexed mesh (three vertices a triangle, as tessera's BVH
stores them) and the rays' origins and directions; `scene.run` traces them on one thread,
one ray at a time. Hits are counted with t inside each ray's own (tmin, tmax), so both count
the same hits.
"""
import argparse
import json
import time

import numpy as np
from embreex import rtcore_scene as rtcs
from embreex.mesh_construction import TriangleMesh


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()
    rays = np.load(f"{a.dir}/rays.npy")
    tris = np.load(f"{a.dir}/triangles.npy").astype(np.float32)
    t0 = time.perf_counter()
    scene = rtcs.EmbreeScene()
    vertices = tris.reshape(-1, 3)
    indices = np.arange(len(vertices), dtype=np.int32).reshape(-1, 3)
    TriangleMesh(scene, vertices, indices)
    origins = np.ascontiguousarray(rays[:, 0:3])
    dirs = np.ascontiguousarray(rays[:, 3:6])
    # The first query commits (builds) the scene.
    scene.run(origins[:1], dirs[:1])
    build_ms = (time.perf_counter() - t0) * 1e3
    times = []
    for _ in range(a.rounds):
        t = time.perf_counter()
        out = scene.run(origins, dirs, query="INTERSECT", output=1)
        times.append(time.perf_counter() - t)
    hit = out["geomID"] >= 0
    tfar = out["tfar"]
    hits = int(np.sum(hit & (tfar > rays[:, 6]) & (tfar < rays[:, 7])))
    med = sorted(times)[len(times) // 2]
    print(json.dumps({
        "peer": "embree",
        "rays": int(len(rays)),
        "triangles": int(len(tris)),
        "hits": hits,
        "build_and_first_ms": round(build_ms, 3),
        "median_ms": round(med * 1e3, 3),
        "rays_per_s": round(len(rays) / med),
    }))


if __name__ == "__main__":
    main()
