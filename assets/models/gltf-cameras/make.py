#!/usr/bin/env python3
"""Writes cameras.gltf: a unit cube (centred on the origin, flat normals,
base64 buffer) seen by three cameras:

  camera 0 "Front": perspective, yfov 0.6, znear 0.1, zfar 100, on node
                    "FrontCam" at (0, 0, 5) looking along -z;
  camera 1 "Side":  perspective, yfov 0.8, znear 0.5, no zfar (infinite),
                    on node "SideCam" (rotated +90 degrees about y, so it
                    looks along -x), child of node "Rig" at (5, 1, 0);
  camera 2 "Top":   orthographic, on node "TopCam".

Written by the Lucerna developers for the tests; MIT OR Apache-2.0.
Run: python3 make.py (deterministic output)."""
import base64, json, math, struct

faces = [  # normal, two tangents
    ((1, 0, 0), (0, 1, 0), (0, 0, 1)), ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
    ((0, 1, 0), (0, 0, 1), (1, 0, 0)), ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
    ((0, 0, 1), (1, 0, 0), (0, 1, 0)), ((0, 0, -1), (0, 1, 0), (1, 0, 0)),
]
positions, normals, indices = [], [], []
for n, u, v in faces:
    base = len(positions)
    for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        positions.append(tuple(0.5 * (n[i] + su * u[i] + sv * v[i]) for i in range(3)))
        normals.append(n)
    indices += [base, base + 1, base + 2, base, base + 2, base + 3]
blob = b"".join(struct.pack("<3f", *p) for p in positions)
blob += b"".join(struct.pack("<3f", *n) for n in normals)
blob += struct.pack(f"<{len(indices)}H", *indices)
npos = len(positions) * 12
half = math.sqrt(0.5)
doc = {
    "asset": {"version": "2.0", "generator": "lucerna assets/models/gltf-cameras/make.py"},
    "scene": 0,
    "scenes": [{"nodes": [0, 1, 2, 4]}],
    "nodes": [
        {"name": "Cube", "mesh": 0},
        {"name": "FrontCam", "camera": 0, "translation": [0, 0, 5]},
        {"name": "Rig", "translation": [5, 1, 0], "children": [3]},
        {"name": "SideCam", "camera": 1, "rotation": [0, half, 0, half]},
        {"name": "TopCam", "camera": 2, "translation": [0, 5, 0],
         "rotation": [-half, 0, 0, half]},
    ],
    "cameras": [
        {"name": "Front", "type": "perspective",
         "perspective": {"yfov": 0.6, "znear": 0.1, "zfar": 100.0, "aspectRatio": 1.5}},
        {"name": "Side", "type": "perspective",
         "perspective": {"yfov": 0.8, "znear": 0.5}},
        {"name": "Top", "type": "orthographic",
         "orthographic": {"xmag": 1.0, "ymag": 1.0, "znear": 0.1, "zfar": 10.0}},
    ],
    "meshes": [{"name": "Cube", "primitives": [
        {"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0}]}],
    "materials": [{"name": "Orange", "pbrMetallicRoughness": {
        "baseColorFactor": [0.9, 0.45, 0.15, 1.0], "metallicFactor": 0.0,
        "roughnessFactor": 0.5}}],
    "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3",
         "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]},
        {"bufferView": 1, "componentType": 5126, "count": len(normals), "type": "VEC3"},
        {"bufferView": 2, "componentType": 5123, "count": len(indices), "type": "SCALAR"},
    ],
    "bufferViews": [
        {"buffer": 0, "byteOffset": 0, "byteLength": npos, "target": 34962},
        {"buffer": 0, "byteOffset": npos, "byteLength": npos, "target": 34962},
        {"buffer": 0, "byteOffset": 2 * npos, "byteLength": len(indices) * 2, "target": 34963},
    ],
    "buffers": [{"byteLength": len(blob),
                 "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
}
with open("cameras.gltf", "w", newline="\n") as f:
    json.dump(doc, f, indent=1)
    f.write("\n")
