#!/usr/bin/env python3
"""Writes the control cage of a single-Mesh text USD file as an OBJ, independently of fiv's
importer (plain regular expressions over the file): `python3 usda_to_obj.py UtahTeapot.usd
UtahTeapot.obj`. Used to make the reference OBJ the USD import test renders against."""
import re
import sys

src, dst = sys.argv[1], sys.argv[2]
text = open(src).read()

def array(decl):
    m = re.search(re.escape(decl) + r"\s*=\s*\[(.*?)\]", text, re.S)
    return m.group(1)

points = re.findall(r"\(([^()]*)\)", array("point3f[] points"))
counts = [int(c) for c in array("int[] faceVertexCounts").split(",")]
indices = [int(i) for i in array("int[] faceVertexIndices").split(",")]
assert sum(counts) == len(indices)
with open(dst, "w") as out:
    out.write(f"# {src}: {len(points)} points, {len(counts)} faces (control cage), by usda_to_obj.py\n")
    for p in points:
        x, y, z = (float(v) for v in p.split(","))
        out.write(f"v {x!r} {y!r} {z!r}\n")
    k = 0
    for c in counts:
        out.write("f " + " ".join(str(i + 1) for i in indices[k:k + c]) + "\n")
        k += c
print(f"{len(points)} points, {len(counts)} faces, {sum(c - 2 for c in counts)} triangles")
