#!/usr/bin/env python3
"""Writes the textured test plane twice, as OBJ + MTL + PNG and as glTF 2.0 (buffer and image
as data URIs, a node scale), describing the same surface: a 4 x 4 square in y = 0, an 8 x 8
grid of quads (128 triangles), its texture coordinates running 0..4 across it (the 64 x 64
checker repeats four times each way), normals +y. OBJ's v runs up the image, glTF's down: the
OBJ file writes 1 - v. The glTF mesh is half the size, its node scaled by 2.

Run from samples/models: python3 make-checker-plane.py (the shipped files are its output)."""
import base64, json, struct, zlib

N, SIDE, REPEAT, TEX, CELL = 8, 4.0, 4.0, 64, 8
A, B = (224, 186, 120), (38, 70, 110)  # sRGB codes of the two checks


def png(w, h, rgb):
    raw = b"".join(b"\0" + bytes(rgb[y * w * 3:(y + 1) * w * 3]) for y in range(h))
    def chunk(kind, data):
        c = kind + data
        return struct.pack(">I", len(data)) + c + struct.pack(">I", zlib.crc32(c) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


texels = []
for y in range(TEX):
    for x in range(TEX):
        texels += A if ((x // CELL) + (y // CELL)) % 2 == 0 else B
image = png(TEX, TEX, texels)
open("checker.png", "wb").write(image)

# Vertices (x, z) on the grid, uv with v down the image (the engine's convention).
verts, uvs, tris = [], [], []
for j in range(N + 1):
    for i in range(N + 1):
        verts.append((-SIDE / 2 + SIDE * i / N, 0.0, -SIDE / 2 + SIDE * j / N))
        uvs.append((REPEAT * i / N, REPEAT * j / N))
for j in range(N):
    for i in range(N):
        a, b = j * (N + 1) + i, j * (N + 1) + i + 1
        c, d = a + N + 1, b + N + 1
        # Counter-clockwise seen from +y: a (x-, z-), c (x-, z+), b (x+, z-).
        tris += [(a, c, b), (b, c, d)]

with open("checker-plane.mtl", "w") as f:
    f.write("# The checker plane's material (make-checker-plane.py)\nnewmtl checker\n"
            "Ka 0.9 0.9 0.9\nKd 0.9 0.9 0.9\nKs 0.04 0.04 0.04\nNs 30\nmap_Kd checker.png\n")
# (The glTF material below maps to these terms: base colour 0.9, metallic 0, roughness 0.5 give
# kd = ka = 0.9, ks = 0.04, n = 2 / 0.25^2 - 2 = 30; engine/src/scene/gltf_file.rs.)
with open("checker-plane.obj", "w") as f:
    f.write("# A textured 4 x 4 plane, 128 triangles (make-checker-plane.py)\n"
            "mtllib checker-plane.mtl\no plane\nusemtl checker\n")
    for v in verts:
        f.write("v %g %g %g\n" % v)
    for u, v in uvs:
        f.write("vt %g %g\n" % (u, 1.0 - v))
    f.write("vn 0 1 0\n")
    for t in tris:
        f.write("f " + " ".join("%d/%d/1" % (k + 1, k + 1) for k in t) + "\n")

# glTF: positions halved, the node scales by 2; normals, uvs, indices in one buffer.
pos = b"".join(struct.pack("<3f", x / 2, y / 2, z / 2) for x, y, z in verts)
nrm = b"".join(struct.pack("<3f", 0, 1, 0) for _ in verts)
tex = b"".join(struct.pack("<2f", u, v) for u, v in uvs)
idx = b"".join(struct.pack("<3H", *t) for t in tris)
buf = pos + nrm + tex + idx
n = len(verts)
lo = [min(v[k] / 2 for v in verts) for k in range(3)]
hi = [max(v[k] / 2 for v in verts) for k in range(3)]
gltf = {
    "asset": {"version": "2.0", "generator": "anisophong make-checker-plane.py"},
    "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0, "scale": [2, 2, 2]}],
    "meshes": [{"name": "plane", "primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1,
                "TEXCOORD_0": 2}, "indices": 3, "material": 0}]}],
    "materials": [{"name": "checker", "pbrMetallicRoughness": {
        "baseColorTexture": {"index": 0}, "baseColorFactor": [0.9, 0.9, 0.9, 1],
        "metallicFactor": 0.0, "roughnessFactor": 0.5}}],
    "textures": [{"sampler": 0, "source": 0}],
    "samplers": [{"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}],
    "images": [{"uri": "data:image/png;base64," + base64.b64encode(image).decode()}],
    "buffers": [{"byteLength": len(buf),
                 "uri": "data:application/octet-stream;base64," + base64.b64encode(buf).decode()}],
    "bufferViews": [
        {"buffer": 0, "byteOffset": 0, "byteLength": len(pos), "target": 34962},
        {"buffer": 0, "byteOffset": len(pos), "byteLength": len(nrm), "target": 34962},
        {"buffer": 0, "byteOffset": len(pos) + len(nrm), "byteLength": len(tex), "target": 34962},
        {"buffer": 0, "byteOffset": len(pos) + len(nrm) + len(tex), "byteLength": len(idx),
         "target": 34963}],
    "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": lo, "max": hi},
        {"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"},
        {"bufferView": 2, "componentType": 5126, "count": n, "type": "VEC2"},
        {"bufferView": 3, "componentType": 5123, "count": len(tris) * 3, "type": "SCALAR"}],
}
with open("checker-plane.gltf", "w") as f:
    json.dump(gltf, f, indent=1)
    f.write("\n")
