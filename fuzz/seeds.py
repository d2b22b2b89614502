#!/usr/bin/env python3
"""Write the seed corpora of the reader fuzz targets into fuzz/corpus/<target>/.

    python3 fuzz/seeds.py [path/to/fair]

Three kinds of seed per target: small meshes written by `fair scene` (the binary, default
target/release/fair, must exist: `cargo build --release` first), hand-made variants of
each format that the writer does not produce (ASCII PLY and STL, big-endian PLY, the OFF
keyword variants, OBJ `v/vt/vn` and negative indices, glTF strips, fans, sparse
accessors, node transforms, small index types, `.gltf` JSON with data: URIs), and the
bad-input files of tests/data/bad/ and the regressions of tests/data/fuzz/. Standard
library only; deterministic. Existing corpus files are kept (the fuzzer adds its own).
"""

import base64
import json
import os
import struct
import subprocess
import sys
import tempfile

FUZZ = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(FUZZ)
CORPUS = os.path.join(FUZZ, "corpus")
TARGET_EXTENSIONS = {
    "obj": ["obj"],
    "ply": ["ply"],
    "off": ["off"],
    "stl": ["stl"],
    "glb": ["glb"],
    "gltf": ["gltf"],
}
# read_mesh: the first byte picks the extension (index into this list, as in
# fair_fuzz::EXTENSIONS).
READ_MESH_EXTENSIONS = ["obj", "ply", "off", "stl", "gltf", "glb"]

TET_V = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
TET_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
# A square (two triangles as one quad) for polygon seeds.
QUAD_V = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.0)]

seeds = {target: {} for target in list(TARGET_EXTENSIONS) + ["read_mesh"]}


def add(target, name, data):
    if isinstance(data, str):
        data = data.encode()
    seeds[target][name] = data


# ------------------------------------------------------------------------------ OBJ
def obj_seeds():
    add("obj", "tet.obj", "".join("v %r %r %r\n" % v for v in TET_V)
        + "".join("f %d %d %d\n" % tuple(i + 1 for i in f) for f in TET_F))
    add("obj", "attributes.obj",
        "# comment\nmtllib missing.mtl\no thing\ng group\nusemtl m\n"
        + "".join("v %r %r %r 0.5 0.5 0.5\n" % v for v in TET_V)
        + "vt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nvn 1 0 0\ns off\n"
        "f 1/1/1 3/2/1 2/3/1\nf 1//2 2//2 4//2\nf 1/1 4/2 3/3\nf 2/1/1 3/2/2 4/3/1\n")
    add("obj", "negative.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\nv 0 0 1\nf -5 -4 -1\n")
    add("obj", "crlf_quad.obj",
        "v 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0\r\nf 1 2 3 4\r\n")
    add("obj", "forward.obj", "f 1 2 3\nv 0 0 0\nv 1e-300 0 0\nv 0 -1.5E+2 0\n")


# ------------------------------------------------------------------------------ PLY
def ply_header(fmt, vertex_props, nv, face_prop, nf, extra=""):
    h = "ply\nformat %s 1.0\ncomment seed\nobj_info x\n" % fmt
    h += "element vertex %d\n" % nv
    h += "".join("property %s %s\n" % p for p in vertex_props)
    h += extra
    h += "element face %d\nproperty %s\n" % (nf, face_prop)
    return h + "end_header\n"


def ply_seeds():
    props = [("float", "x"), ("float", "y"), ("float", "z")]
    body = "".join("%r %r %r\n" % v for v in TET_V)
    body += "".join("3 %d %d %d\n" % f for f in TET_F)
    add("ply", "tet_ascii.ply",
        ply_header("ascii", props, 4, "list uchar int vertex_indices", 4) + body)
    # ASCII with skipped vertex properties, a face colour and an extra element.
    props2 = [("double", "x"), ("uchar", "red"), ("double", "y"), ("double", "z"),
              ("float", "nx")]
    body2 = "".join("%r 200 %r %r 0.5\n" % v for v in TET_V)
    body2 += "".join("3 %d %d %d 7\n" % f for f in TET_F)
    body2 += "0 1\n1 2\n"
    header2 = ("ply\r\nformat ascii 1.0\r\nelement vertex 4\r\n"
               + "".join("property %s %s\r\n" % p for p in props2)
               + "element face 4\r\nproperty list uint8 int32 vertex_index\r\n"
               "property uchar flags\r\nelement edge 2\r\nproperty int vertex1\r\n"
               "property int vertex2\r\nend_header\r\n")
    add("ply", "tet_ascii_extra.ply", header2 + body2)
    # Big-endian binary: int16 coordinates, ushort list counts, uint indices, a list
    # element to skip before the faces.
    h = ("ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty short x\n"
         "property short y\nproperty short z\nproperty list uchar float texcoord\n"
         "element material 1\nproperty list ushort char name\nproperty int id\n"
         "element face 4\nproperty list ushort uint vertex_indices\nend_header\n")
    b = b"".join(struct.pack(">hhhB2f", int(x), int(y), int(z), 2, 0.25, 0.75)
                 for x, y, z in TET_V)
    b += struct.pack(">H3bi", 3, 65, 66, 67, 9)
    b += b"".join(struct.pack(">H3I", 3, *f) for f in TET_F)
    add("ply", "tet_be.ply", h.encode() + b)
    # Little-endian: a quad, int8 list count, uchar indices.
    h = ("ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float32 x\n"
         "property float32 y\nproperty float32 z\nelement face 1\n"
         "property list int8 uint8 vertex_indices\nend_header\n")
    b = b"".join(struct.pack("<3f", *v) for v in QUAD_V) + struct.pack("<b4B", 4, 0, 1, 2, 3)
    add("ply", "quad_le.ply", h.encode() + b)
    # No face element at all (a point cloud: a reader error later, in validation).
    add("ply", "points.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
        "property float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n")


# ------------------------------------------------------------------------------ OFF
def off_seeds():
    v = "".join("%r %r %r\n" % p for p in TET_V)
    f = "".join("3 %d %d %d\n" % t for t in TET_F)
    add("off", "tet.off", "OFF\n4 4 6\n" + v + f)
    add("off", "tet_same_line.off", "OFF 4 4 0\n" + v + f)
    add("off", "headerless.off", "4 4 6\n" + v + f)
    add("off", "coff.off", "# comment\nCOFF\n\n4 4 6 # counts\n"
        + "".join("%r %r %r 255 0 0 255\n" % p for p in TET_V)
        + "".join("3 %d %d %d 0.1 0.2 0.3\n" % t for t in TET_F))
    add("off", "homogeneous.off", "4OFF\r\n4 1 0\r\n"
        + "".join("%r %r %r 2\r\n" % p for p in QUAD_V) + "4 0 1 2 3\r\n")
    add("off", "ndim.off", "nOFF\n3\n4 4 0\n" + v + f)
    add("off", "stcnoff.off", "STCNOFF\n4 4 0\n"
        + "".join("%r %r %r 0 0 1 1 1 1 1 0 0\n" % p for p in TET_V) + f)


# ------------------------------------------------------------------------------ STL
def stl_seeds():
    facets = ""
    for t in TET_F:
        facets += "  facet normal 0 0 0\n    outer loop\n"
        facets += "".join("      vertex %r %r %r\n" % TET_V[i] for i in t)
        facets += "    endloop\n  endfacet\n"
    add("stl", "tet_ascii.stl", "solid tet\n" + facets + "endsolid tet\n")
    add("stl", "tet_ascii_upper.stl",
        ("SOLID\r\n" + facets + "ENDSOLID\r\nsolid second\r\n" + facets + "endsolid\r\n")
        .replace("facet", "FACET"))
    header = b"solid but actually binary".ljust(80, b" ")
    records = b""
    for t in TET_F:
        records += struct.pack("<3f", 0, 0, 0)
        for i in t:
            records += struct.pack("<3f", *TET_V[i])
        records += b"\x00\x00"
    add("stl", "tet_binary_solid.stl", header + struct.pack("<I", 4) + records)


# ------------------------------------------------------------------------------ glTF
class Gltf:
    """A small glTF document builder: buffer views and accessors over one buffer."""

    def __init__(self):
        self.bin = b""
        self.root = {"asset": {"version": "2.0"}, "buffers": [], "bufferViews": [],
                     "accessors": [], "meshes": [], "nodes": [], "scenes": []}

    def view(self, data, stride=None):
        while len(self.bin) % 4:
            self.bin += b"\x00"
        v = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if stride:
            v["byteStride"] = stride
        self.bin += data
        self.root["bufferViews"].append(v)
        return len(self.root["bufferViews"]) - 1

    def accessor(self, view, component, count, type_, offset=0, **extra):
        a = {"componentType": component, "count": count, "type": type_}
        if view is not None:
            a["bufferView"] = view
            if offset:
                a["byteOffset"] = offset
        a.update(extra)
        self.root["accessors"].append(a)
        return len(self.root["accessors"]) - 1

    def positions(self, points):
        data = b"".join(struct.pack("<3f", *p) for p in points)
        lo = [min(p[k] for p in points) for k in range(3)]
        hi = [max(p[k] for p in points) for k in range(3)]
        return self.accessor(self.view(data), 5126, len(points), "VEC3", min=lo, max=hi)

    def indices(self, values, component=5125):
        fmt = {5121: "B", 5123: "H", 5125: "I"}[component]
        return self.accessor(self.view(struct.pack("<%d%s" % (len(values), fmt), *values)),
                             component, len(values), "SCALAR")

    def mesh(self, primitives):
        self.root["meshes"].append({"primitives": primitives})
        return len(self.root["meshes"]) - 1

    def finish(self, uri=None):
        root = json.loads(json.dumps(self.root))
        for key in ["nodes", "scenes", "meshes"]:
            if not root[key]:
                del root[key]
        buffer = {"byteLength": len(self.bin)}
        if uri == "data":
            buffer["uri"] = ("data:application/octet-stream;base64,"
                             + base64.b64encode(self.bin).decode())
        elif uri is not None:
            buffer["uri"] = uri
        root["buffers"] = [buffer]
        return root

    def glb(self):
        text = json.dumps(self.finish(), separators=(",", ":")).encode()
        text += b" " * (-len(text) % 4)
        binary = self.bin + b"\x00" * (-len(self.bin) % 4)
        chunks = struct.pack("<I4s", len(text), b"JSON") + text
        chunks += struct.pack("<I4s", len(binary), b"BIN\x00") + binary
        return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks

    def gltf(self, uri="data"):
        return json.dumps(self.finish(uri), indent=1)


def tet_document():
    g = Gltf()
    pos = g.positions(TET_V)
    idx = g.indices([i for t in TET_F for i in t], 5123)
    m = g.mesh([{"attributes": {"POSITION": pos}, "indices": idx, "mode": 4}])
    g.root["nodes"] = [{"mesh": m}]
    g.root["scenes"] = [{"nodes": [0]}]
    g.root["scene"] = 0
    return g


def rich_document():
    """Strips, fans, u8 indices, a sparse accessor, shared positions, node transforms."""
    g = Gltf()
    pos = g.positions(QUAD_V + [(0.5, 0.5, 1.0)])
    strip = g.indices([0, 1, 3, 2], 5121)
    fan = g.indices([4, 0, 1, 2, 3, 0], 5121)
    tris = g.indices([0, 1, 4, 1, 2, 4], 5125)
    # Interleaved VEC3 with a stride, and a sparse accessor with no buffer view.
    inter = g.view(b"".join(struct.pack("<3f4x", *p) for p in TET_V), stride=16)
    pos2 = g.accessor(inter, 5126, 4, "VEC3", min=[0, 0, 0], max=[1, 1, 1])
    sp_idx = g.view(struct.pack("<2H", 1, 3))
    sp_val = g.view(struct.pack("<6f", 2, 0, 0, 0, 0, 2))
    sparse = g.accessor(None, 5126, 4, "VEC3", min=[0, 0, 0], max=[2, 0, 2],
                        sparse={"count": 2,
                                "indices": {"bufferView": sp_idx, "componentType": 5123},
                                "values": {"bufferView": sp_val}})
    norm = g.accessor(g.view(struct.pack("<12b", 0, 0, 0, 127, 0, 0, 0, 127, 0, 0, 0, -127)),
                      5120, 4, "VEC3", normalized=True, min=[0, 0, -1], max=[1, 1, 0])
    m0 = g.mesh([{"attributes": {"POSITION": pos}, "indices": strip, "mode": 5},
                 {"attributes": {"POSITION": pos}, "indices": fan, "mode": 6},
                 {"attributes": {"POSITION": pos}, "indices": tris},
                 {"attributes": {"POSITION": pos}, "mode": 1}])
    m1 = g.mesh([{"attributes": {"POSITION": pos2}, "mode": 5},
                 {"attributes": {"POSITION": sparse, "NORMAL": norm}, "mode": 6},
                 {"attributes": {"POSITION": norm}, "mode": 5}])
    g.root["nodes"] = [
        {"children": [1, 2], "translation": [1, 2, 3], "rotation": [0, 0, 0.7071, 0.7071],
         "scale": [1, -1, 1]},
        {"mesh": m0, "matrix": [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 5, 0, 0, 1]},
        {"mesh": m1},
        {"mesh": m0},
    ]
    g.root["scenes"] = [{"nodes": [0]}, {"nodes": [3]}]
    return g


def gltf_seeds():
    tet, rich = tet_document(), rich_document()
    add("glb", "tet.glb", tet.glb())
    add("glb", "rich.glb", rich.glb())
    add("gltf", "tet.gltf", tet.gltf())
    add("gltf", "rich.gltf", rich.gltf())
    add("gltf", "external.gltf", tet.gltf(uri="tet%20buffer.bin"))
    add("gltf", "absolute_scheme.gltf", tet.gltf(uri="file:///nonexistent/buffer.bin"))
    # No scenes: every mesh untransformed.
    g = tet_document()
    g.root["nodes"], g.root["scenes"] = [], []
    del g.root["scene"]
    add("gltf", "no_scene.gltf", g.gltf())
    add("glb", "no_scene.glb", g.glb())


# ------------------------------------------------------------------------------ main
def scene_seeds(fair):
    scenes = [
        ("ico0", ["icosphere", "--level", "0"]),
        ("ico1", ["icosphere", "--level", "1"]),
        ("cap1", ["sphere-cap", "--level", "1", "--cap", "0.5"]),
        ("torus", ["torus", "--nu", "6", "--nv", "3"]),
    ]
    with tempfile.TemporaryDirectory() as tmp:
        for name, args in scenes:
            for ext in ["obj", "ply", "off", "stl", "glb"]:
                out = os.path.join(tmp, "%s.%s" % (name, ext))
                subprocess.run([fair, "scene"] + args + ["-o", out], check=True,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                with open(out, "rb") as f:
                    add(ext, "%s.%s" % (name, ext), f.read())
            # The same mesh as .gltf JSON: convert the GLB's BIN chunk to a data: URI.
            with open(os.path.join(tmp, name + ".glb"), "rb") as f:
                glb = f.read()
            json_len = struct.unpack_from("<I", glb, 12)[0]
            doc = json.loads(glb[20:20 + json_len])
            bin_len = struct.unpack_from("<I", glb, 20 + json_len)[0]
            blob = glb[28 + json_len:28 + json_len + bin_len]
            doc["buffers"][0]["uri"] = ("data:application/octet-stream;base64,"
                                        + base64.b64encode(blob).decode())
            add("gltf", name + ".gltf", json.dumps(doc))


def file_seeds(folder, by_target):
    """Files of `folder` (recursively) added to the target their extension or their
    sub-folder names."""
    for dirpath, _, names in os.walk(folder):
        sub = os.path.basename(dirpath)
        for name in sorted(names):
            ext = name.rsplit(".", 1)[-1].lower() if "." in name else ""
            target = sub if by_target and sub in TARGET_EXTENSIONS else None
            if target is None:
                target = next((t for t, exts in TARGET_EXTENSIONS.items() if ext in exts),
                              None)
            if target is None:
                continue
            with open(os.path.join(dirpath, name), "rb") as f:
                add(target, "%s_%s" % (sub, name), f.read())


def main():
    fair = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "target", "release", "fair")
    scene_seeds(fair)
    obj_seeds()
    ply_seeds()
    off_seeds()
    stl_seeds()
    gltf_seeds()
    file_seeds(os.path.join(ROOT, "tests", "data", "bad"), False)
    file_seeds(os.path.join(ROOT, "tests", "data", "fuzz"), True)
    # read_mesh gets every seed, with the extension byte in front.
    for target, exts in TARGET_EXTENSIONS.items():
        for name, data in list(seeds[target].items()):
            pick = READ_MESH_EXTENSIONS.index(exts[0])
            seeds["read_mesh"]["%s_%s" % (target, name)] = bytes([pick]) + data
    for target, files in seeds.items():
        folder = os.path.join(CORPUS, target)
        os.makedirs(folder, exist_ok=True)
        for name, data in files.items():
            with open(os.path.join(folder, "seed_" + name), "wb") as f:
                f.write(data)
        print("%-10s %3d seeds -> %s" % (target, len(files), os.path.relpath(folder, ROOT)))


if __name__ == "__main__":
    main()
