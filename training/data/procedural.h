// Parametric shape generators per class (DATA.md "Procedural shapes"): closed
// triangle primitives (boxes, convex prisms, cylinders, ellipsoids) that may
// overlap; the voxelizer takes their union. Canonical axes: +X front, +Y up.
#pragma once
#include <cstdint>
#include <string>

#include "mesh.h"
#include "render.h"

namespace hbeo::data {

// Classes with a generator: car, airplane, sofa, chair, table, bed.
bool has_generator(const std::string& cls);
// Choices a generator makes beyond its random draws (BuildOptions).
struct ProceduralOptions {
  // Tables: the long side along Z (the shape turned 90 degrees about Y,
  // x' = z, z' = -x) instead of along X.
  bool table_long_z = false;
  // Generator version: 1, the generators of every committed dataset; 2,
  // wider ones that span each class's real range of proportions and
  // topologies (docs/data.md, "Procedural shapes"). Tables and beds are the
  // same in both.
  int version = 1;
};
// Deterministic for (cls, rng state, options); a version other than 1 or 2
// is an error. The result is not yet normalised.
bool generate_shape(const std::string& cls, SplitMix* rng, Mesh* out, std::string* error,
                    const ProceduralOptions& po = ProceduralOptions{});

// Primitives (exposed for tests).
void add_box(Mesh* m, double cx, double cy, double cz, double hx, double hy, double hz);
void add_ellipsoid(Mesh* m, double cx, double cy, double cz, double rx, double ry, double rz,
                   int nu = 16, int nv = 10);
// Cylinder along axis a (0 x, 1 y, 2 z), centre c, radius r, half length hl.
void add_cylinder(Mesh* m, int a, const double c[3], double r, double hl, int n = 16);
// Convex polygon (counter-clockwise in the (u, w) plane) extruded along axis
// a between lo and hi; u, w are the two other axes in cyclic order.
void add_prism(Mesh* m, int a, const double* uw, int n, double lo, double hi);

}  // namespace hbeo::data
