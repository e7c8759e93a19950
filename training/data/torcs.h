// TORCS car bodies ship without wheels (DATA.md): the wheels are separate
// meshes that the game places from the car's XML. This adds them back as
// closed cylinders at the axle positions, with the tyre's radius and width
// from the same XML, so a TORCS car looks like the road cars it stands for.
#pragma once
#include <string>
#include <vector>

#include "mesh.h"

namespace hbeo::data {

// One wheel in the TORCS mesh frame (+X front, +Y up, body bottom at y = 0,
// width along Z), metres.
struct TorcsWheel {
  double x = 0, y = 0, z = 0;   // centre
  double radius = 0, half_width = 0;
};

// Parses the car XML's "Front Axle" / "Rear Axle" xpos and the four
// "<Front|Rear> <Right|Left> Wheel" sections (ypos, rim diameter, tire width,
// tire height-width ratio, ride height). Centre height = tyre radius − ride
// height (the wheel stands on the ground, the body's bottom rides above it).
// Units: the attribute's unit="…" (m, cm, mm, in, ft), else TORCS's defaults
// (xpos/ypos m, rim in, width mm, ride height mm). A missing section or
// attribute, or a non-positive size, is an error naming it.
bool parse_torcs_wheels(const std::string& xml, std::vector<TorcsWheel>* out, std::string* error);

// `path` is a car's .acc; reads the XML with the same stem beside it. Returns
// false with an empty error when there is no such XML (not a TORCS car).
bool load_torcs_wheels(const std::string& acc_path, std::vector<TorcsWheel>* out, std::string* error);

// Appends one closed 24-sided cylinder per wheel (axis Z).
void add_torcs_wheels(Mesh* m, const std::vector<TorcsWheel>& wheels);

}  // namespace hbeo::data
