#!/usr/bin/env python3
"""Regenerate the bad-input corpus of tests/io_bad_input.rs (one small file per case).

Run from anywhere: `python3 tests/data/bad/generate.py`. Standard library only; the
output is deterministic, and the generated files are committed beside this script.
`missing.obj` is deliberately absent (the missing-file case).
"""

import base64
import json
import os
import random
import struct

HERE = os.path.dirname(os.path.abspath(__file__))

# A tetrahedron, outward.
TET_V = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
TET_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def put(name, data):
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(data)


def garbage(seed, n):
    rng = random.Random(seed)
    return bytes(rng.randrange(256) for _ in range(n))


# ---------------------------------------------------------------- generic
def obj_text(vertices, faces):
    lines = ["v %r %r %r" % v for v in vertices]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in faces]
    return "\n".join(lines) + "\n"


put("unknown_extension.xyz", obj_text(TET_V, TET_F))
put("no_extension", obj_text(TET_V, TET_F))

# ---------------------------------------------------------------- OBJ
put("empty.obj", b"")
put("no_faces.obj", "# only vertices\n" + obj_text(TET_V, []))
put("nan_coordinate.obj", "v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n")
put("infinite_coordinate.obj", "v 0 0 0\nv 1 0 0\nv 0 1 1e999\nf 1 2 3\n")
put("index_out_of_range.obj", obj_text(TET_V, [(0, 1, 2), (0, 1, 8)]))
put("repeated_vertex.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 2\n")
put("garbage.obj", garbage(1, 512))


# ---------------------------------------------------------------- PLY
def ply_binary(vertices, faces, vertex_count=None, face_count=None):
    nv = len(vertices) if vertex_count is None else vertex_count
    nf = len(faces) if face_count is None else face_count
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
        "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % (nv, nf)
    )
    body = b"".join(struct.pack("<3f", *v) for v in vertices)
    body += b"".join(struct.pack("<B3i", 3, *f) for f in faces)
    return header.encode() + body


def ply_ascii(vertices, faces, vertex_lines=None):
    header = (
        "ply\nformat ascii 1.0\n"
        "element vertex %d\nproperty double x\nproperty double y\nproperty double z\n"
        "element face %d\nproperty list uchar int vertex_indices\nend_header\n"
        % (len(vertices), len(faces))
    )
    body = vertex_lines or ["%s %s %s" % v for v in vertices]
    body += ["3 %d %d %d" % f for f in faces]
    return header + "\n".join(body) + "\n"


put("empty.ply", b"")
put(
    "no_faces.ply",
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n",
)
put(
    "nan_coordinate.ply",
    ply_binary([(0, 0, 0), (1, 0, 0), (0, float("nan"), 0)], [(0, 1, 2)]),
)
put(
    "infinite_coordinate.ply",
    ply_ascii(TET_V, TET_F, vertex_lines=["0 0 0", "1 0 0", "0 1 0", "0 0 inf"]),
)
put("index_out_of_range.ply", ply_ascii(TET_V, [(0, 1, 2), (0, 1, 7)]))
put("repeated_vertex.ply", ply_binary(TET_V, [(0, 2, 1), (0, 1, 1)]))
whole = ply_binary(TET_V, TET_F)
put("truncated_binary.ply", whole[: len(whole) - 20])  # cut inside the faces
put("truncated_binary_vertices.ply", whole[: whole.index(b"end_header\n") + 11 + 30])
put("truncated_header.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n")
put("garbage.ply", garbage(2, 512))
put("absurd_count.ply", ply_binary(TET_V, TET_F, vertex_count=10**12))
put("absurd_face_count.ply", ply_binary(TET_V, TET_F, face_count=10**12))


# ---------------------------------------------------------------- OFF
def off_text(vertices, faces, nv=None, nf=None, vertex_lines=None):
    nv = len(vertices) if nv is None else nv
    nf = len(faces) if nf is None else nf
    lines = ["OFF", "%d %d 0" % (nv, nf)]
    lines += vertex_lines or ["%r %r %r" % v for v in vertices]
    lines += ["3 %d %d %d" % f for f in faces]
    return "\n".join(lines) + "\n"


put("empty.off", b"")
put("no_faces.off", off_text(TET_V, []))
put(
    "nan_coordinate.off",
    off_text(TET_V, TET_F, vertex_lines=["0 0 0", "1 0 0", "NaN 1 0", "0 0 1"]),
)
put(
    "infinite_coordinate.off",
    off_text(TET_V, TET_F, vertex_lines=["0 0 0", "1 0 0", "0 1 0", "0 0 -inf"]),
)
put("index_out_of_range.off", off_text(TET_V, [(0, 1, 2), (0, 1, 4)]))
put("repeated_vertex.off", off_text(TET_V, [(0, 2, 1), (3, 3, 1)]))
put("truncated.off", off_text(TET_V, TET_F[:2], nf=4))
put("garbage.off", garbage(3, 512))
put("absurd_count.off", off_text(TET_V, TET_F, nv=10**12))


# ---------------------------------------------------------------- STL
def stl_binary(triangles, count=None):
    n = len(triangles) if count is None else count
    out = b"binary STL for fair's bad-input tests".ljust(80, b" ") + struct.pack("<I", n)
    for t in triangles:
        out += struct.pack("<3f", 0, 0, 0)
        for p in t:
            out += struct.pack("<3f", *p)
        out += b"\0\0"
    return out


TET_T = [[TET_V[i] for i in f] for f in TET_F]
put("empty.stl", b"")
put("no_faces.stl", "solid nothing\nendsolid nothing\n")
put(
    "nan_coordinate.stl",
    stl_binary([TET_T[0], [(0, 0, 0), (1, 0, float("nan")), (0, 1, 0)]]),
)
put(
    "repeated_vertex.stl",
    "solid degenerate\n"
    "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n"
    "endfacet\n"
    "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 0 0\nendloop\n"
    "endfacet\nendsolid degenerate\n",
)
whole = stl_binary(TET_T)
put("truncated_binary.stl", whole[: len(whole) - 30])
put(
    "truncated_ascii.stl",
    "solid cut\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n",
)
put("garbage.stl", garbage(4, 600))
put("absurd_count.stl", stl_binary(TET_T, count=4_000_000_000))


# ---------------------------------------------------------------- glTF / GLB
def gltf_doc(positions, indices, count=None, index_count=None, extra=None):
    """A one-triangle-list glTF: returns (json dict, binary buffer)."""
    pos = b"".join(struct.pack("<3f", *p) for p in positions)
    idx = b"".join(struct.pack("<I", i) for i in indices)
    buf = pos + idx
    finite = [p for p in positions if all(c == c and abs(c) != float("inf") for c in p)]
    lo = [min(p[k] for p in finite) for k in range(3)]
    hi = [max(p[k] for p in finite) for k in range(3)]
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": len(buf)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(pos)},
            {"buffer": 0, "byteOffset": len(pos), "byteLength": len(idx)},
        ],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": len(positions) if count is None else count,
                "type": "VEC3",
                "min": lo,
                "max": hi,
            },
            {
                "bufferView": 1,
                "componentType": 5125,
                "count": len(indices) if index_count is None else index_count,
                "type": "SCALAR",
            },
        ],
    }
    if extra:
        extra(doc)
    return doc, buf


def embedded(doc, buf):
    doc["buffers"][0]["uri"] = (
        "data:application/octet-stream;base64," + base64.b64encode(buf).decode()
    )
    return json.dumps(doc, indent=1)


def glb(doc, buf):
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    buf = buf + b"\0" * (-len(buf) % 4)
    body = struct.pack("<I4s", len(text), b"JSON") + text
    body += struct.pack("<I4s", len(buf), b"BIN\0") + buf
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


TET_I = [i for f in TET_F for i in f]
put("empty.glb", b"")
put("garbage.glb", garbage(5, 512))
whole = glb(*gltf_doc(TET_V, TET_I))
put("truncated.glb", whole[: len(whole) - 40])


def points_only(doc):
    doc["meshes"][0]["primitives"][0]["mode"] = 0


put("no_faces.gltf", embedded(*gltf_doc(TET_V, TET_I, extra=points_only)))
put(
    "nan_coordinate.glb",
    glb(*gltf_doc([(0, 0, 0), (1, 0, 0), (0, float("nan"), 0), (0, 0, 1)], TET_I)),
)
put("index_out_of_range.gltf", embedded(*gltf_doc(TET_V, TET_I[:-1] + [9])))
put("repeated_vertex.gltf", embedded(*gltf_doc(TET_V, TET_I[:-3] + [1, 2, 2])))
put("absurd_count.gltf", embedded(*gltf_doc(TET_V, TET_I, count=10**12)))
put("absurd_index_count.glb", glb(*gltf_doc(TET_V, TET_I, index_count=3 * 10**11)))
put("invalid_json.gltf", '{"asset": {"version": "2.0"}, "meshes": [')


def missing_buffer(doc):
    doc["buffers"][0]["uri"] = "no_such_buffer.bin"


put("missing_buffer.gltf", json.dumps(gltf_doc(TET_V, TET_I, extra=missing_buffer)[0]))


def bad_position_accessor(doc):
    doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 99


put("bad_reference.gltf", embedded(*gltf_doc(TET_V, TET_I, extra=bad_position_accessor)))


def node_cycle(doc):
    doc["nodes"] = [{"mesh": 0, "children": [1]}, {"children": [0]}]


put("node_cycle.gltf", embedded(*gltf_doc(TET_V, TET_I, extra=node_cycle)))
