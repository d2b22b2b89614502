#!/usr/bin/env python3
"""Regenerate the hand-made regression files of tests/data/fuzz/ (see README.md there).

Run from anywhere: `python3 tests/data/fuzz/generate.py`. Standard library only;
deterministic. Files the fuzzers found themselves are kept as found and not written here.
"""

import base64
import json
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))

# A tetrahedron, outward, as a .gltf with its buffer in a data: URI.
TET_V = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
TET_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def tet_gltf():
    positions = b"".join(struct.pack("<3f", *v) for v in TET_V)
    indices = b"".join(struct.pack("<3H", *f) for f in TET_F)
    blob = positions + indices
    return {
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64,"
                            + base64.b64encode(blob).decode()}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(positions)},
                        {"buffer": 0, "byteOffset": len(positions),
                         "byteLength": len(indices)}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 1]},
                      {"bufferView": 1, "componentType": 5123, "count": 12,
                       "type": "SCALAR"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    }


def put(reader, name, data):
    if isinstance(data, (dict, list)):
        data = json.dumps(data, separators=(",", ":"))
    if isinstance(data, str):
        data = data.encode()
    os.makedirs(os.path.join(HERE, reader), exist_ok=True)
    with open(os.path.join(HERE, reader, name), "wb") as f:
        f.write(data)


# PLY: 100 000 empty elements before the vertices. The duplicate-name check scanned the
# earlier elements: quadratic, minutes for this 1.7 MB header.
put("ply", "many_elements_quadratic.ply",
    "ply\nformat ascii 1.0\n"
    + "".join("element e%d 0\n" % i for i in range(100000))
    + "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")

# glTF buffer URIs naming devices and folders: /dev/zero was read to the end of memory,
# /dev/stdin waited for input forever.
for name, uri in [
    ("buffer_uri_dev_zero.gltf", "/dev/zero"),
    ("buffer_uri_relative_dev_zero.gltf", "../" * 10 + "dev/zero"),
    ("buffer_uri_dev_stdin.gltf", "/dev/stdin"),
    ("buffer_uri_folder.gltf", "."),
]:
    doc = tet_gltf()
    doc["buffers"][0]["uri"] = uri
    put("gltf", name, doc)

# glTF: 8 000 scenes without a default scene, each listing the root of one 8 001-node
# chain: every scene walked the whole chain again (6.4·10⁷ node visits, 19 s).
doc = tet_gltf()
n = 8000
doc["nodes"] = [{"children": [i + 1]} for i in range(n)] + [{"mesh": 0}]
doc["scenes"] = [{"nodes": [0]}] * n
del doc["scene"]
put("gltf", "scenes_times_nodes.gltf", doc)

# glTF: 10 000 nodes instancing one mesh of 10 001 primitives (all but one POINTS):
# 10⁸ primitive visits that add nothing to the mesh (4 s; quadratic in the file size).
doc = tet_gltf()
primitive = doc["meshes"][0]["primitives"][0]
n = 10000
doc["meshes"][0]["primitives"] = [primitive] + [{"attributes": {"POSITION": 0}, "mode": 0}] * n
doc["nodes"] = [{"mesh": 0}] * n
doc["scenes"] = [{"nodes": list(range(n))}]
put("gltf", "instances_times_primitives.gltf", doc)

# glTF: a chain of 1 100 nodes, each instancing a mesh of 3 000 vertices (an all-zero
# sparse accessor without a buffer view costs no buffer data) and 1 000 triangles: 4.4 M
# vertices and triangles from a 35 kB file. The instancing limit's floor of 50 M let such
# chains reach 1.2 GB; it is 4 Mi now.
doc = tet_gltf()
count = 3000
doc["buffers"] = [{"byteLength": count,
                   "uri": "data:application/octet-stream;base64,"
                          + base64.b64encode(bytes(count)).decode()}]
doc["bufferViews"] = [{"buffer": 0, "byteOffset": 0, "byteLength": 4},
                      {"buffer": 0, "byteOffset": 4, "byteLength": 12}]
doc["accessors"] = [{"componentType": 5126, "count": count, "type": "VEC3",
                     "min": [0, 0, 0], "max": [0, 0, 0],
                     "sparse": {"count": 1,
                                "indices": {"bufferView": 0, "componentType": 5121},
                                "values": {"bufferView": 1}}}]
doc["meshes"] = [{"primitives": [{"attributes": {"POSITION": 0}}]}]
n = 1100
doc["nodes"] = [{"mesh": 0, "children": [i + 1]} for i in range(n - 1)] + [{"mesh": 0}]
doc["scenes"] = [{"nodes": [0]}]
put("gltf", "instancing_chain.gltf", doc)
