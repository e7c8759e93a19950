// hbeo-data preview: a labelled montage of a dataset file for a check by eye
// (docs/data.md, "preview"). Per object a row: a text line (name, class,
// split, real or procedural, metric size), then the voxels seen from the
// object's right side (+Z: front +X to the right, up +Y up), then its first
// views as stored (the network's input crop: camera +X right, +Y down, nearer
// brighter), each labelled with its view angles.
#pragma once
#include <string>
#include <vector>

#include "dataset.h"
#include "render.h"

namespace hbeo::data {

struct PreviewOptions {
  int objects = 24;  // rows, spread evenly over the file
  int views = 8;     // columns, the first being the voxels
  int scale = 2;     // pixels per crop pixel
};

// The view angles of a stored pose (axis-angle, object -> camera): the
// inverse of view_rotation, R = Rz(roll) Rx(elevation) B Ry(azimuth);
// azimuth in [0, 2 pi), elevation in [-pi/2, pi/2], roll in (-pi, pi].
ViewAngles view_angles_of(const float axis_angle[3]);

// The label of a view's tile, e.g. "az 123 el -45 roll 5" (degrees).
std::string view_label(const View& v);
// The label of an object's row, e.g. "car-01  car  test  real  4.36 m".
std::string object_label(const Dataset& ds, const Object& ob);

// Writes the montage (8-bit grey PNG); *rows gets one line per row (the
// object's label).
bool write_preview(const Dataset& ds, const std::string& png, const PreviewOptions& o,
                   std::vector<std::string>* rows, std::string* error);

}  // namespace hbeo::data
