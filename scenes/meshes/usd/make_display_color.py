#!/usr/bin/env python3
"""Writes display_color.usda (public domain, written for fiv): three boxes coloured three ways
USD allows - displayColor per face (uniform), displayColor per point (vertex), and a bound
UsdPreviewSurface's diffuseColor - with flat per-face normals. Run from this folder."""

def box(x0, x1, y0, y1, z0, z1):
    pts = [(x0,y0,z0),(x1,y0,z0),(x1,y1,z0),(x0,y1,z0),(x0,y0,z1),(x1,y0,z1),(x1,y1,z1),(x0,y1,z1)]
    # Outward quads, counter-clockwise seen from outside (rightHanded), and their normals.
    faces = [(0,3,2,1),(4,5,6,7),(0,1,5,4),(2,3,7,6),(1,2,6,5),(0,4,7,3)]
    normals = [(0,0,-1),(0,0,1),(0,-1,0),(0,1,0),(1,0,0),(-1,0,0)]
    return pts, faces, normals

def vec3s(p):
    return "[" + ", ".join(f"({a:g}, {b:g}, {c:g})" for a, b, c in p) + "]"

def mesh(name, box, extra):
    pts, faces, normals = box
    return f'''    def Mesh "{name}"
    {{
        uniform token subdivisionScheme = "none"
        point3f[] points = {vec3s(pts)}
        int[] faceVertexCounts = [{", ".join("4" for _ in faces)}]
        int[] faceVertexIndices = [{", ".join(str(i) for f in faces for i in f)}]
        normal3f[] normals = {vec3s(normals)} (
            interpolation = "uniform"
        )
{extra}    }}
'''

out = ['''#usda 1.0
(
    doc = "Written for fiv by make_display_color.py (public domain)."
    upAxis = "Y"
    metersPerUnit = 1
    defaultPrim = "Blocks"
)

def Xform "Blocks"
{
''']
out.append(mesh("FaceColours", box(-0.9, -0.3, 0, 0.6, -0.3, 0.3), '''        color3f[] primvars:displayColor = [(0.8, 0.1, 0.1), (0.1, 0.7, 0.1), (0.1, 0.2, 0.8), (0.9, 0.8, 0.1), (0.8, 0.2, 0.8), (0.1, 0.8, 0.8)] (
            interpolation = "uniform"
        )
'''))
tower = box(-0.2, 0.2, 0, 1.0, -0.2, 0.2)
cols = ", ".join("(0.9, 0.5, 0.1)" if y == 0 else "(0.2, 0.4, 0.9)" for (_, y, _) in tower[0])
out.append(mesh("PointColours", tower, f'''        color3f[] primvars:displayColor = [{cols}] (
            interpolation = "vertex"
        )
'''))
out.append(mesh("Material", box(0.3, 0.9, 0, 0.4, -0.3, 0.3), '''        rel material:binding = </Blocks/Looks/Clay>
        color3f[] primvars:displayColor = [(1, 0, 1)] (
            interpolation = "constant"
        )
'''))
out.append('''    def Scope "Looks"
    {
        def Material "Clay"
        {
            token outputs:surface.connect = </Blocks/Looks/Clay/Surface.outputs:surface>

            def Shader "Surface"
            {
                uniform token info:id = "UsdPreviewSurface"
                color3f inputs:diffuseColor = (0.75, 0.55, 0.4)
                float inputs:roughness = 0.6
                token outputs:surface
            }
        }
    }
}
''')
open("display_color.usda", "w").write("".join(out))
