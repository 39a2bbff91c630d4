#!/usr/bin/env python3
"""Regenerates the malformed-input corpus in this folder (python3, no deps).

Run from anywhere: `python3 assets/bad/make_corpus.py`. Each file is tiny and
hand-shaped to break exactly one rule; README.md lists what the user sees.
"""
import base64
import json
import math
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
ASSETS = os.path.join(HERE, "..")


def write(name, data):
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(os.path.join(HERE, name), mode, newline="" if mode == "w" else None) as f:
        f.write(data)


def triangle_gltf(positions=((0, 0, 0), (1, 0, 0), (0, 1, 0)), indices=(0, 1, 2),
                  nodes=None, scene_nodes=(0,), data=None, byte_length=None,
                  position_view_length=36, extra=None):
    """The Khronos Triangle sample with its buffer inlined, bent as asked."""
    idx = struct.pack("<3H", *indices) + b"\0\0"
    pos = b"".join(struct.pack("<3f", *p) for p in positions)
    raw = idx + pos
    uri = "data:application/octet-stream;base64," + (
        data if data is not None else base64.b64encode(raw).decode())
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": list(scene_nodes)}],
        "nodes": nodes if nodes is not None else [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 1}, "indices": 0}]}],
        "buffers": [{"uri": uri, "byteLength": byte_length if byte_length is not None else len(raw)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 6, "target": 34963},
            {"buffer": 0, "byteOffset": 8, "byteLength": position_view_length, "target": 34962},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5123, "count": 3, "type": "SCALAR",
             "min": [min(indices)], "max": [max(indices)]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
        ],
    }
    if extra:
        extra(doc)
    return json.dumps(doc, indent=1, allow_nan=True) + "\n"


good = triangle_gltf()
# glTF JSON cut off in the middle of the accessors.
write("truncated.gltf", good[: good.index('"accessors"') + 20])
# The Box sample GLB cut after its header and part of the JSON chunk.
with open(os.path.join(ASSETS, "models/gltf-Box/glTF-Binary/Box.glb"), "rb") as f:
    write("truncated.glb", f.read()[:96])
# A data URI whose payload is not base64.
write("bad-base64.gltf", triangle_gltf(data="AAABAAIA!!!not*base64!!!"))
# A buffer that holds 20 bytes, with views and accessors reading 44.
write("short-buffer.gltf", triangle_gltf(
    data=base64.b64encode(b"\0" * 20).decode(), byte_length=20))
# Accessor reading past the end of its buffer view (36 bytes needed, 24 given).
write("accessor-overrun.gltf", triangle_gltf(position_view_length=24))
# Index 3 on a three-vertex primitive.
write("index-out-of-range.gltf", triangle_gltf(indices=(0, 1, 3)))
# A NaN x coordinate in the position buffer.
write("nan-position.gltf", triangle_gltf(positions=((0, 0, 0), (math.nan, 0, 0), (0, 1, 0))))
# Node 0 -> node 1 -> node 0.
write("cyclic-nodes.gltf", triangle_gltf(nodes=[{"children": [1]}, {"children": [0], "mesh": 0}]))
# A chain of 300 nested nodes (the loader allows 256 levels), the mesh at the bottom.
deep = [{"children": [i + 1]} for i in range(299)] + [{"mesh": 0}]
write("deep-nodes.gltf", triangle_gltf(nodes=deep))
# An accessor claiming 2^31 elements (an allocation driven by an unchecked count).
def huge_count(doc):
    doc["accessors"][1]["count"] = 2**31
write("huge-count.gltf", triangle_gltf(extra=huge_count))
# A textured glTF whose image file does not exist (images are never opened).
def texture(doc):
    doc["images"] = [{"uri": "gone.png"}]
    doc["textures"] = [{"source": 0}]
    doc["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
    doc["meshes"][0]["primitives"][0]["material"] = 0
write("missing-texture.gltf", triangle_gltf(extra=texture))

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
write("index-out-of-range.obj", TRI + "f 1 2 4\n")
write("nan-position.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
write("vertex-zero.obj", TRI + "f 0 1 2\n")
write("missing-mtl.obj", "mtllib gone.mtl\nusemtl red\n" + TRI + "f 1 2 3\n")
write("missing-texture.mtl", "newmtl red\nKd 0.8 0.1 0.1\nmap_Kd gone.png\n")
write("missing-texture.obj", "mtllib missing-texture.mtl\nusemtl red\n" + TRI + "f 1 2 3\n")

OBJECT = '\n[[object]]\nmodel = "builtin:cube"\n'
write("huge-image.toml", "[image]\nwidth = 100000\nheight = 10\n" + OBJECT)
write("typo-key.toml", "[image]\nwidth = 64\nhieght = 48\n" + OBJECT)
write("wrong-type.toml", '[image]\nwidth = "wide"\n' + OBJECT)
write("unknown-method.toml", '[shading]\nmethod = "toon"\n' + OBJECT)
write("huge-mesh.toml", '[[object]]\nmodel = "builtin:uv_sphere"\nslices = 4096\nstacks = 4096\n')
write("missing-model.toml", '[[object]]\nmodel = "gone.obj"\n')
