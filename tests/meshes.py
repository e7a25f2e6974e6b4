"""Small OBJ meshes written by the tests (obstacles and visuals)."""

CUBE_OBJ = """\
v -0.5 -0.5 -0.5
v 0.5 -0.5 -0.5
v 0.5 0.5 -0.5
v -0.5 0.5 -0.5
v -0.5 -0.5 0.5
v 0.5 -0.5 0.5
v 0.5 0.5 0.5
v -0.5 0.5 0.5
f 1 3 2
f 1 4 3
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 2 3 7
f 2 7 6
f 3 4 8
f 3 8 7
f 4 1 5
f 4 5 8
"""

#: one triangle, 0.2 m, tilted across z = 0 (a visual mesh for a planar link)
TRIANGLE_OBJ = "v 0 0 -0.05\nv 0.2 0 0.05\nv 0 0.2 0.05\nf 1 2 3\n"
