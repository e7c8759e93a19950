// Azimuth / elevation / roll of a pose, the inverse of the data pipeline's
// view construction R = Rz(roll) * Rx(elevation) * B * Ry(azimuth)
// (training/data/render.h). The camera's direction seen from the object,
// c = -R^T e_z = (cos a cos e, sin e, sin a cos e) in object coordinates, gives
// azimuth = atan2(c_z, c_x) and elevation = asin(c_y); roll is what is left:
// Rz(roll) = R (Rx(e) B Ry(a))^T.
#pragma once

namespace hbeo::eval {

struct Angles {
  double azimuth;    // radians, [0, 2 pi); undefined (0) when looking straight down or up
  double elevation;  // radians, [-pi/2, pi/2]
  double roll;       // radians, (-pi, pi]
};

// R row-major, object -> camera.
Angles view_angles_from_rotation(const double R[9]);
Angles view_angles_from_rotation(const float R[9]);

}  // namespace hbeo::eval
