// Trigger Rally vehicles (Debian trigger-rally-data, inside data.zip): a
// vehicle's .vehicle XML names its body OBJ with a scale and a position
// (<part pos=".." scale=".." model="..">) and places four wheels in that
// part's frame (<wheel pos=".." radius="..">), the wheel mesh being a
// separate OBJ (<genparams wheelmodel="..">). As for TORCS
// (torcs.h), the body alone has no wheels; this builds the body and puts the
// wheels back as closed cylinders with the XML's radius and the wheel mesh's
// proportions (its width over its diameter; the mesh's own size does not
// follow wheelscale). Frame of the result: the vehicle's, X to the side, +Y front, +Z up,
// metres.
#pragma once
#include <string>
#include <vector>

#include "mesh.h"

namespace hbeo::data {

struct TriggerWheel {
  double pos[3] = {0, 0, 0};  // in the part's frame, metres
  double radius = 0;
};

struct TriggerVehicle {
  std::string model;            // body OBJ, relative to the .vehicle's folder
  double part_pos[3] = {0, 0, 0};
  double scale = 1;             // body mesh units to metres
  std::string wheel_model;      // wheel OBJ, same folder (only its proportions are used)
  std::vector<TriggerWheel> wheels;
};

// Parses the first <part> of the XML (its pos, scale, model, orientation,
// which must be the identity quaternion "1, 0, 0, 0" when given, and its
// <wheel> tags) and <genparams>' wheelmodel. A missing or
// malformed attribute, no wheel, or a non-positive scale or radius is an
// error naming it.
bool parse_trigger_vehicle(const std::string& xml, TriggerVehicle* out, std::string* error);

// inner: the .vehicle's path inside the zip. The body (scaled, moved by the
// part's pos) plus one cylinder per wheel along X, centred at part pos +
// wheel pos, of the wheel's radius and a width of 2 radius times the wheel
// mesh's smallest over largest extent.
bool load_trigger_vehicle(const std::string& zip_path, const std::string& inner, Mesh* out,
                          std::string* error);

}  // namespace hbeo::data
