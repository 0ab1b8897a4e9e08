#!/usr/bin/env python3
"""Writes blocks.obj, blocks.mtl and checker.png (public domain, written for fiv): three stacked
boxes, each with its own `usemtl` material - a plain Kd, a map_Kd checker texture (times Kd),
and another plain Kd - to show per-part materials from OBJ/MTL. Run from this folder."""
import struct, zlib

def box(x0, x1, y0, y1, z0, z1):
    p = [(x0,y0,z0),(x1,y0,z0),(x1,y1,z0),(x0,y1,z0),(x0,y0,z1),(x1,y0,z1),(x1,y1,z1),(x0,y1,z1)]
    # Outward quads, counter-clockwise seen from outside.
    return p, [(0,3,2,1),(4,5,6,7),(0,1,5,4),(2,3,7,6),(1,2,6,5),(0,4,7,3)]

parts = [("terracotta", box(-0.5, 0.5, 0.0, 0.3, -0.5, 0.5)),
         ("checker", box(-0.35, 0.35, 0.3, 0.75, -0.35, 0.35)),
         ("slate", box(-0.2, 0.2, 0.75, 1.0, -0.2, 0.2))]
lines = ["# Written for fiv by make_blocks.py (public domain).", "mtllib blocks.mtl",
         "vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1",
         # Face normals, in the order box() lists the faces: flat-shaded boxes.
         "vn 0 0 -1", "vn 0 0 1", "vn 0 -1 0", "vn 0 1 0", "vn 1 0 0", "vn -1 0 0"]
base = 0
for name, (pts, faces) in parts:
    lines.append(f"o {name}")
    lines += [f"v {x:g} {y:g} {z:g}" for x, y, z in pts]
    lines.append(f"usemtl {name}")
    for n, f in enumerate(faces):
        lines.append("f " + " ".join(f"{base + i + 1}/{k + 1}/{n + 1}" for k, i in enumerate(f)))
    base += len(pts)
open("blocks.obj", "w").write("\n".join(lines) + "\n")
open("blocks.mtl", "w").write("""# Written for fiv by make_blocks.py (public domain).
newmtl terracotta
Kd 0.70 0.30 0.18
Ks 0.2 0.2 0.2

newmtl checker
Kd 1 1 1
map_Kd checker.png

newmtl slate
Kd 0.20 0.25 0.32
""")

# An 8x8-square checker, 64x64 texels, cream and teal, as an sRGB PNG.
w = h = 64
rows = b""
for y in range(h):
    rows += b"\x00" + b"".join(
        bytes((236, 224, 196) if ((x // 8) + (y // 8)) % 2 == 0 else (30, 120, 130)) for x in range(w))
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)
png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) \
    + chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b"")
open("checker.png", "wb").write(png)
