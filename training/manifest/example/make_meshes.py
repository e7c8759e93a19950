#!/usr/bin/env python3
"""Writes the example's "own meshes" (docs/quickstart.md, "Train a model on
your own meshes"): five cars and five chairs as OBJ files built from closed
boxes, prisms and cylinders, standing in for a user's scans or CAD exports.
Canonical axes (+X front, +Y up, metres) except where example.tsv says
otherwise: car-cm is modelled in centimetres (size auto:cm) and chair-zup
with +Z up (axis x,z,-y). Deterministic; rerun to rewrite meshes/.
  python3 training/manifest/example/make_meshes.py
"""
import math
import os


class Mesh:
    def __init__(self):
        self.v, self.f = [], []

    def add(self, verts, faces):
        base = len(self.v)
        self.v += verts
        self.f += [tuple(base + i for i in t) for t in faces]

    def box(self, x0, x1, y0, y1, z0, z1):
        self.prism([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], z0, z1)

    def prism(self, outline, z0, z1):
        """A convex outline in the x-y plane (counter-clockwise), extruded along z."""
        n = len(outline)
        verts = [(x, y, z0) for x, y in outline] + [(x, y, z1) for x, y in outline]
        faces = []
        for i in range(1, n - 1):
            faces.append((0, i + 1, i))          # z0 side, facing -z
            faces.append((n, n + i, n + i + 1))  # z1 side, facing +z
        for i in range(n):
            j = (i + 1) % n
            faces += [(i, j, n + j), (i, n + j, n + i)]
        self.add(verts, faces)

    def wheel(self, cx, cy, r, z0, z1, sides=16):
        pts = [(cx + r * math.cos(2 * math.pi * k / sides), cy + r * math.sin(2 * math.pi * k / sides))
               for k in range(sides)]
        self.prism(pts, z0, z1)

    def write(self, path, scale=1.0, zup=False):
        with open(path, "w") as out:
            out.write("# hbeo example mesh (training/manifest/example/make_meshes.py)\n")
            for x, y, z in self.v:
                x, y, z = x * scale, y * scale, z * scale
                if zup:  # canonical (x, y, z) -> file (x, -z, y): up is the file's +Z
                    x, y, z = x, -z, y
                out.write("v %.5g %.5g %.5g\n" % (x, y, z))
            for a, b, c in self.f:
                out.write("f %d %d %d\n" % (a + 1, b + 1, c + 1))


def car(length, width, height, cabin, wheel_r):
    """A car in metres: body with sloped nose and tail, cabin, four wheels."""
    m = Mesh()
    h, w = length / 2, width / 2
    clear = 0.6 * wheel_r
    body_top = clear + 0.45 * height
    m.prism([(-h, clear), (h, clear), (h, body_top - 0.12 * height), (h - 0.08 * length, body_top),
             (-h + 0.05 * length, body_top), (-h, body_top - 0.05 * height)], -w, w)
    c0, c1 = -h + 0.25 * length, -h + (0.25 + cabin) * length
    m.prism([(c0, body_top), (c1, body_top), (c1 - 0.12 * length, height), (c0 + 0.06 * length, height)],
            -0.88 * w, 0.88 * w)
    for x in (-h + 0.18 * length, h - 0.2 * length):
        for z0, z1 in ((w - 0.2, w + 0.01), (-w - 0.01, -w + 0.2)):
            m.wheel(x, wheel_r, wheel_r, z0, z1)
    return m


def chair(seat_w, seat_d, seat_h, back_h, leg, lean=0.0):
    """A chair in metres: four legs, a seat, a back (front = +X)."""
    m = Mesh()
    d, w = seat_d / 2, seat_w / 2
    for x in (-d, d - leg):
        for z in (-w, w - leg):
            m.box(x, x + leg, 0, seat_h, z, z + leg)
    m.box(-d, d, seat_h, seat_h + 0.04, -w, w)
    m.prism([(-d, seat_h + 0.04), (-d + 0.04, seat_h + 0.04), (-d + 0.04 - lean, seat_h + back_h),
             (-d - lean, seat_h + back_h)], -w, w)
    return m


here = os.path.dirname(os.path.abspath(__file__))
os.makedirs(os.path.join(here, "meshes"), exist_ok=True)
out = lambda name: os.path.join(here, "meshes", name)
car(4.2, 1.75, 1.45, 0.45, 0.32).write(out("car-hatch.obj"))
car(4.8, 1.85, 1.40, 0.50, 0.34).write(out("car-sedan.obj"))
car(4.5, 1.90, 1.80, 0.60, 0.38).write(out("car-suv.obj"))
car(3.6, 1.65, 1.50, 0.55, 0.30).write(out("car-cm.obj"), scale=100.0)  # centimetres
car(4.6, 1.80, 1.35, 0.42, 0.33).write(out("car-coupe.obj"))
chair(0.45, 0.45, 0.46, 0.45, 0.04).write(out("chair-plain.obj"))
chair(0.50, 0.48, 0.45, 0.55, 0.05, lean=0.06).write(out("chair-lean.obj"))
chair(0.42, 0.42, 0.44, 0.38, 0.035).write(out("chair-small.obj"))
chair(0.55, 0.50, 0.47, 0.50, 0.05, lean=0.03).write(out("chair-zup.obj"), zup=True)  # +Z up
chair(0.48, 0.46, 0.45, 0.60, 0.04, lean=0.08).write(out("chair-tall.obj"))
