#!/usr/bin/env python3
"""Compares `tessera check --weld --json` with trimesh (an independent library, from PyPI) on
real files from Debian's assimp-testmodels. Needs: pip install trimesh networkx scipy.

Run from the repository root after `cargo build --release`:
    python3 scripts/compare_topology_trimesh.py

The meshes are loaded by trimesh without processing, their vertices merged on exactly equal
positions (as tessera's --weld) and triangles repeating a vertex dropped; vertex, face and edge
counts are then taken with numpy here, and components, watertightness and winding consistency
with trimesh's own functions.
"""
import json, subprocess, sys
import numpy as np
import trimesh

MODELS = "/usr/share/assimp/models"
FILES = [
    "OFF/Cube.off", "OFF/Wuson.off", "PLY/Wuson.ply", "PLY/cube.ply", "PLY/cube_binary.ply",
    "STL/Spider_binary.stl", "STL/Spider_ascii.stl", "STL/sphereWithHole.stl", "STL/Wuson.stl",
    "OBJ/spider.obj", "OBJ/box.obj", "OBJ/WusonOBJ.obj", "glTF2/BoxTextured-glTF/BoxTextured.gltf",
]

def tessera(path):
    out = subprocess.run(["target/release/tessera", "check", path, "--weld", "--json"], capture_output=True, text=True)
    if out.returncode != 0:
        return None, out.stderr.strip()
    return json.loads(out.stdout), None

def trimesh_counts(path):
    scene = trimesh.load(path, process=False, force="scene")
    meshes = [g for g in scene.dump()] if hasattr(scene, "dump") else [scene]
    m = trimesh.util.concatenate(meshes) if len(meshes) > 1 else meshes[0]
    m = trimesh.Trimesh(vertices=m.vertices, faces=m.faces, process=False)
    # Exact position merge, as tessera --weld (no tolerance).
    unique_vertices, inverse = np.unique(m.vertices, axis=0, return_inverse=True)
    faces = inverse.reshape(-1)[m.faces]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    degenerate = int((~keep).sum())
    faces = faces[keep]
    used = np.unique(faces)
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    uniq, counts = np.unique(edges, axis=0, return_counts=True)
    # trimesh's own connectivity, watertightness and winding checks on the merged mesh.
    t = trimesh.Trimesh(vertices=unique_vertices, faces=faces, process=False)
    comps = trimesh.graph.connected_components(t.face_adjacency, nodes=np.arange(len(faces)), min_len=1)
    return {
        "vertices": int(len(used)), "faces": int(len(faces)), "edges": int(len(uniq)),
        "boundary_edges": int((counts == 1).sum()), "nonmanifold_edges": int((counts >= 3).sum()),
        "degenerate_faces": degenerate, "euler_characteristic": int(len(used) - len(uniq) + len(faces)),
        "components": int(len(comps)), "is_watertight": bool(t.is_watertight),
        "is_consistently_oriented": bool(t.is_winding_consistent),
    }

def main():
    keys = ["vertices", "faces", "edges", "boundary_edges", "nonmanifold_edges", "degenerate_faces",
            "euler_characteristic", "components", "is_watertight", "is_consistently_oriented"]
    print("| file | " + " | ".join(keys) + " |")
    print("|---|" + "---|" * len(keys))
    differ = 0
    for f in FILES:
        path = f"{MODELS}/{f}"
        a, err = tessera(path)
        if a is None:
            print(f"| {f} | tessera: {err} |")
            continue
        try:
            b = trimesh_counts(path)
        except Exception as e:  # noqa: BLE001
            print(f"| {f} | trimesh failed: {e} |")
            continue
        cells = []
        for k in keys:
            if a[k] == b[k]:
                cells.append(str(a[k]))
            else:
                differ += 1
                cells.append(f"**{a[k]} / {b[k]}**")
        print(f"| {f} | " + " | ".join(cells) + " |")
    print(f"\n{differ} differing cells (tessera / trimesh)")

if __name__ == "__main__":
    sys.exit(main())
