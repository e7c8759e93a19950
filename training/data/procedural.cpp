#include "procedural.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <vector>

namespace hbeo::data {
namespace {

double U(SplitMix* r, double lo, double hi) { return lo + (hi - lo) * r->uniform(); }
bool coin(SplitMix* r, double p) { return r->uniform() < p; }

uint32_t vert(Mesh* m, double x, double y, double z) {
  m->v.push_back(float(x));
  m->v.push_back(float(y));
  m->v.push_back(float(z));
  return uint32_t(m->num_vertices() - 1);
}
void tri(Mesh* m, uint32_t a, uint32_t b, uint32_t c) {
  m->f.push_back(a);
  m->f.push_back(b);
  m->f.push_back(c);
}

// One wing on side s (-1 or 1): a planform quadrilateral in (x, z) from the
// root chord at z = 0 to the tip chord at z = s * span_half, the tip `sweep`
// further back, extruded thinly in y around wy + lift.
void wing(Mesh* m, int s, double span_half, double root, double tip, double sweep, double wx, double wy, double th,
          double lift) {
  const double zr = 0, zt = s * span_half;
  const double q[8] = {wx + root / 2, zr, wx - root / 2, zr, wx - sweep - tip / 2, zt, wx - sweep + tip / 2, zt};
  // add_prism along Y takes (u, w) = (z, x), counter-clockwise seen down +Y.
  double uw[8];
  for (int i = 0; i < 4; ++i) {
    const int k = s > 0 ? i : 3 - i;
    uw[2 * i] = q[2 * k + 1];
    uw[2 * i + 1] = q[2 * k];
  }
  add_prism(m, 1, uw, 4, wy - th / 2 + lift, wy + th / 2 + lift);
}

// Wheels: four cylinders along Z.
void car(SplitMix* r, Mesh* m) {
  const double L = 1.0, W = U(r, 0.36, 0.55), H = U(r, 0.14, 0.30);
  const double clear = U(r, 0.03, 0.10), wr = U(r, 0.07, 0.15);
  const double nose = U(r, 0.0, 0.12), tail = U(r, 0.0, 0.10);  // slopes of body ends
  const double y0 = clear, y1 = clear + H;
  // Side profile of the lower body (x, y), counter-clockwise, extruded across the width.
  const double body[] = {-L / 2, y0, L / 2, y0, L / 2, y1 - nose * 1.5, L / 2 - nose * 1.2, y1,
                         -L / 2 + tail, y1, -L / 2, y1 - tail};
  // add_prism along Z takes (u, w) = (x, y).
  add_prism(m, 2, body, 6, -W / 2, W / 2);
  const double cl = U(r, 0.25, 0.75) * L, cx = U(r, -0.15, 0.1), ch = U(r, 0.08, 0.26);
  const double tf = U(r, 0.05, 0.45) * cl, tb = U(r, 0.0, 0.35) * cl;
  const double cw = W * U(r, 0.75, 0.97);
  const double cab[] = {cx - cl / 2, y1, cx + cl / 2, y1, cx + cl / 2 - tf, y1 + ch, cx - cl / 2 + tb, y1 + ch};
  add_prism(m, 2, cab, 4, -cw / 2, cw / 2);
  const double wb = U(r, 0.55, 0.75) * L, wx = U(r, -0.05, 0.05);
  const double wy = std::max(wr, clear + 0.02);
  const double ww = U(r, 0.04, 0.09);
  for (int i = 0; i < 4; ++i) {
    const double c[3] = {wx + ((i & 1) ? wb / 2 : -wb / 2), wy, ((i & 2) ? 1 : -1) * (W / 2 + ww * 0.15)};
    add_cylinder(m, 2, c, wr, ww / 2, 14);
  }
  if (coin(r, 0.25)) {  // spoiler
    const double c[3] = {-L / 2 + 0.04, y1 + U(r, 0.02, 0.08), 0};
    add_box(m, c[0], c[1], c[2], 0.04, 0.008, W * 0.45);
  }
}

void airplane(SplitMix* r, Mesh* m) {
  const double L = 1.0, fr = U(r, 0.035, 0.09);  // fuselage radius
  add_ellipsoid(m, 0.0, 0.0, 0.0, L / 2, fr, fr * U(r, 0.9, 1.1), 20, 10);
  // Draws are named before the call: the order of a call's arguments is
  // unspecified, and each compiler would draw them in its own (these keep
  // GCC's, the committed datasets').
  const double sec_half = L * U(r, 0.2, 0.33), sec_x = U(r, -0.1, 0.05);
  add_cylinder(m, 0, std::array<double, 3>{sec_x, 0, 0}.data(), fr * 0.97, sec_half, 14);
  const double span = U(r, 0.5, 1.1) * L / 2, root = U(r, 0.12, 0.3), taper = U(r, 0.2, 1.0);
  const double sweep = U(r, -0.05, 0.35) * span, wx = U(r, -0.15, 0.1), th = U(r, 0.008, 0.025);
  const double wy = U(r, -0.7, 0.7) * fr, dihed = U(r, -0.05, 0.12) * span;
  for (int s = -1; s <= 1; s += 2) {
    wing(m, s, span, root, root * taper, sweep, wx, wy, th, dihed * 0.5);
    if (coin(r, 0.6)) {  // engine under the wing
      const double c[3] = {wx + root * 0.3 - sweep * 0.4, wy - fr * 0.8, s * span * U(r, 0.25, 0.45)};
      const double half = root * U(r, 0.3, 0.5), radius = fr * U(r, 0.35, 0.6);
      add_cylinder(m, 0, c, radius, half, 12);
    }
  }
  // Horizontal tail and fin at the back (-X).
  const double hs = span * U(r, 0.25, 0.45), hc = root * U(r, 0.35, 0.7), hx = -L / 2 + hc * 0.6;
  const double ht[] = {-hs, hx - hc / 2, -hs, hx + hc / 2 - 0.02, hs, hx + hc / 2 - 0.02, hs, hx - hc / 2};
  double htc[8];  // (z, x) counter-clockwise when viewed down +Y: reorder
  for (int i = 0; i < 4; ++i) { htc[2 * i] = ht[2 * ((4 - i) % 4)]; htc[2 * i + 1] = ht[2 * ((4 - i) % 4) + 1]; }
  const double tail_y = coin(r, 0.3) ? fr * U(r, 1.5, 3.0) : 0.0;
  add_prism(m, 1, htc, 4, tail_y - th / 2, tail_y + th / 2);
  const double fh = U(r, 0.08, 0.2), fc = root * U(r, 0.5, 1.0), fs = U(r, 0.3, 0.9) * fc;
  const double fin[] = {-L / 2 + 0.01, fr * 0.5, -L / 2 + fc, fr * 0.5, -L / 2 + fs * 0.3 + fc * 0.3, fr + fh,
                        -L / 2 + 0.01 - fs * 0.2, fr + fh};
  add_prism(m, 2, fin, 4, -th * 0.6, th * 0.6);
}

void sofa(SplitMix* r, Mesh* m) {
  const double W = 1.0, D = U(r, 0.3, 0.55), sh = U(r, 0.15, 0.3), bh = U(r, 0.3, 0.55);
  const double bt = U(r, 0.06, 0.16), at = U(r, 0.0, 0.15), ah = sh + U(r, 0.05, 0.2);
  const double leg = coin(r, 0.5) ? U(r, 0.02, 0.08) : 0.0;
  add_box(m, 0, leg + sh / 2, 0, D / 2, sh / 2, W / 2);                              // seat
  add_box(m, -D / 2 + bt / 2, leg + bh / 2, 0, bt / 2, bh / 2, W / 2);                // back at -X
  if (at > 0.02)
    for (int s = -1; s <= 1; s += 2) add_box(m, 0, leg + ah / 2, s * (W / 2 - at / 2), D / 2, ah / 2, at / 2);
  if (leg > 0)
    for (int i = 0; i < 4; ++i)
      add_box(m, ((i & 1) ? 1 : -1) * (D / 2 - 0.03), leg / 2, ((i & 2) ? 1 : -1) * (W / 2 - 0.03), 0.02, leg / 2, 0.02);
  if (coin(r, 0.25)) {  // chaise extension on one side (L-shaped sofa)
    const double ext = U(r, 0.2, 0.5), ew = U(r, 0.25, 0.4);
    const double s = coin(r, 0.5) ? 1 : -1;
    add_box(m, D / 2 + ext / 2, leg + sh / 2, s * (W / 2 - ew / 2), ext / 2, sh / 2, ew / 2);
  }
  if (coin(r, 0.6))  // cushions on the back
    add_box(m, -D / 2 + bt + 0.04, leg + sh + (bh - sh) * 0.4, 0, 0.04, (bh - sh) * 0.35, W / 2 - at - 0.01);
}

void chair(SplitMix* r, Mesh* m) {
  const double W = U(r, 0.35, 0.6), D = U(r, 0.35, 0.6), sy = U(r, 0.35, 0.55), st = U(r, 0.02, 0.07);
  const double bh = U(r, 0.25, 0.6), bt = U(r, 0.02, 0.06), lt = U(r, 0.015, 0.04);
  add_box(m, 0, sy - st / 2, 0, D / 2, st / 2, W / 2);
  const bool pedestal = coin(r, 0.2);
  if (pedestal) {
    const double c[3] = {0, (sy - st) / 2, 0};
    add_cylinder(m, 1, c, lt * 1.2, (sy - st) / 2, 10);
    for (int k = 0; k < 5; ++k) {
      const double a = 2 * kPi * k / 5;
      add_box(m, std::cos(a) * D * 0.25, 0.02, std::sin(a) * W * 0.25, 0.02 + std::fabs(std::cos(a)) * D * 0.22,
              0.02, 0.02 + std::fabs(std::sin(a)) * W * 0.22);
    }
  } else {
    const double splay = U(r, 0.0, 0.04);
    for (int i = 0; i < 4; ++i) {
      const double sx = (i & 1) ? 1 : -1, sz = (i & 2) ? 1 : -1;
      add_box(m, sx * (D / 2 - lt + splay * 0.5), (sy - st) / 2, sz * (W / 2 - lt + splay * 0.5), lt, (sy - st) / 2, lt);
    }
  }
  const double tilt = U(r, 0.0, 0.12);  // back leans towards -X
  const double back[] = {-D / 2, sy, -D / 2 + bt, sy, -D / 2 + bt - tilt, sy + bh, -D / 2 - tilt, sy + bh};
  if (coin(r, 0.3)) {  // slatted back: two posts and a top rail
    for (int s = -1; s <= 1; s += 2) add_prism(m, 2, back, 4, s * W / 2 - (s > 0 ? lt * 2 : 0), s * W / 2 + (s < 0 ? lt * 2 : 0));
    const double rail[] = {-D / 2 - tilt * 0.8, sy + bh * 0.8, -D / 2 + bt - tilt * 0.8, sy + bh * 0.8,
                           -D / 2 + bt - tilt, sy + bh, -D / 2 - tilt, sy + bh};
    add_prism(m, 2, rail, 4, -W / 2, W / 2);
  } else {
    add_prism(m, 2, back, 4, -W / 2, W / 2);
  }
  if (coin(r, 0.3)) {  // arms
    const double ah = U(r, 0.12, 0.25);
    for (int s = -1; s <= 1; s += 2) {
      add_box(m, 0, sy + ah, s * (W / 2 - 0.02), D / 2, 0.015, 0.025);
      add_box(m, D / 2 - 0.03, sy + ah / 2, s * (W / 2 - 0.02), 0.015, ah / 2, 0.015);
    }
  }
}

void table(SplitMix* r, Mesh* m) {
  const double L = 1.0, W = U(r, 0.4, 1.0), H = U(r, 0.3, 0.8), tt = U(r, 0.02, 0.06), lt = U(r, 0.02, 0.05);
  if (coin(r, 0.3)) {
    const double c[3] = {0, H - tt / 2, 0};
    add_cylinder(m, 1, c, std::min(L, W) / 2, tt / 2, 24);
  } else {
    add_box(m, 0, H - tt / 2, 0, L / 2, tt / 2, W / 2);
  }
  if (coin(r, 0.25)) {
    const double c[3] = {0, (H - tt) / 2, 0};
    add_cylinder(m, 1, c, lt * 1.5, (H - tt) / 2, 12);
    add_box(m, 0, 0.015, 0, std::min(L, W) * 0.3, 0.015, std::min(L, W) * 0.3);
  } else {
    const double in = U(r, 0.0, 0.1);
    for (int i = 0; i < 4; ++i)
      add_box(m, ((i & 1) ? 1 : -1) * (L / 2 - lt - in), (H - tt) / 2, ((i & 2) ? 1 : -1) * (W / 2 - lt - in * W), lt,
              (H - tt) / 2, lt);
  }
}

void bed(SplitMix* r, Mesh* m) {
  const double L = 1.0, W = U(r, 0.4, 0.95), bh = U(r, 0.1, 0.25), mh = U(r, 0.06, 0.15);
  const double leg = U(r, 0.0, 0.1), hh = U(r, 0.15, 0.5);
  add_box(m, 0, leg + bh / 2, 0, L / 2, bh / 2, W / 2);
  add_box(m, 0.01, leg + bh + mh / 2, 0, L / 2 - 0.02, mh / 2, W / 2 - 0.02);
  // Headboard at -X (the bed's front, +X, is its foot end).
  add_box(m, -L / 2 + 0.02, (leg + bh + hh) / 2, 0, 0.02, (leg + bh + hh) / 2, W / 2);
  if (coin(r, 0.4)) add_box(m, L / 2 - 0.02, (leg + bh + hh * 0.4) / 2, 0, 0.02, (leg + bh + hh * 0.4) / 2, W / 2);
  if (leg > 0.01)
    for (int i = 0; i < 4; ++i)
      add_box(m, ((i & 1) ? 1 : -1) * (L / 2 - 0.04), leg / 2, ((i & 2) ? 1 : -1) * (W / 2 - 0.04), 0.03, leg / 2, 0.03);
  if (coin(r, 0.7)) add_box(m, -L / 2 + 0.12, leg + bh + mh + 0.03, 0, 0.07, 0.03, W * 0.4);  // pillow
}

// ---- Version 2 (docs/data.md, "Procedural shapes"): each class's real
// range of proportions and topologies. Version 1 above stays as it was: the
// committed datasets are rebuilt from it bit for bit.

// A draw from a discrete distribution given by weights summing to 1.
int pick(SplitMix* r, std::initializer_list<double> w) {
  const double u = r->uniform();
  double acc = 0;
  int i = 0;
  for (double x : w) {
    acc += x;
    if (u < acc) return i;
    ++i;
  }
  return i - 1;
}

// Four wheels along Z, touching the ground (y = 0), set into the body's sides.
void wheels(Mesh* m, double wb, double wx, double wr, double ww, double W) {
  for (int i = 0; i < 4; ++i) {
    const double c[3] = {wx + ((i & 1) ? wb / 2 : -wb / 2), wr, ((i & 2) ? 1 : -1) * (W / 2 - ww * 0.3)};
    add_cylinder(m, 2, c, wr, ww / 2, 14);
  }
}

// Body types from low sports cars to vans, pickups and round city cars; the
// length is 1, total heights about 0.17 .. 0.65 and widths 0.37 .. 0.68 of
// it, as the manifest's real cars span.
void car_v2(SplitMix* r, Mesh* m) {
  enum { kSedan, kSports, kSuv, kVan, kPickup, kRound, kCity };
  const int type = pick(r, {0.3, 0.12, 0.16, 0.12, 0.1, 0.1, 0.1});
  const double L = 1.0;
  double W, clear, H, ch, cl, cx, tf, tb, nose, tail;
  switch (type) {
    case kSports:
      W = U(r, 0.40, 0.48), clear = U(r, 0.015, 0.03), H = U(r, 0.09, 0.13), ch = U(r, 0.06, 0.10);
      cl = U(r, 0.3, 0.45), cx = U(r, -0.12, 0.02), tf = U(r, 0.3, 0.5), tb = U(r, 0.2, 0.45);
      nose = U(r, 0.03, 0.06), tail = U(r, 0.0, 0.04);
      break;
    case kSuv:
      W = U(r, 0.38, 0.46), clear = U(r, 0.05, 0.09), H = U(r, 0.15, 0.22), ch = U(r, 0.12, 0.18);
      cl = U(r, 0.55, 0.8), cx = U(r, -0.12, 0.0), tf = U(r, 0.1, 0.3), tb = U(r, 0.0, 0.1);
      nose = U(r, 0.02, 0.06), tail = U(r, 0.0, 0.03);
      break;
    case kVan:
      W = U(r, 0.36, 0.44), clear = U(r, 0.03, 0.06), H = U(r, 0.16, 0.24), ch = U(r, 0.16, 0.28);
      cl = U(r, 0.72, 0.9), cx = U(r, -0.06, 0.04), tf = U(r, 0.05, 0.25), tb = U(r, 0.0, 0.05);
      nose = U(r, 0.02, 0.08), tail = U(r, 0.0, 0.02);
      break;
    case kPickup:
      W = U(r, 0.36, 0.44), clear = U(r, 0.05, 0.09), H = U(r, 0.14, 0.2), ch = U(r, 0.12, 0.17);
      cl = U(r, 0.28, 0.42), cx = U(r, 0.05, 0.18), tf = U(r, 0.1, 0.3), tb = U(r, 0.0, 0.08);
      nose = U(r, 0.02, 0.06), tail = 0.0;
      break;
    case kCity:
      W = U(r, 0.52, 0.66), clear = U(r, 0.03, 0.06), H = U(r, 0.2, 0.3), ch = U(r, 0.18, 0.28);
      cl = U(r, 0.6, 0.85), cx = U(r, -0.08, 0.05), tf = U(r, 0.1, 0.35), tb = U(r, 0.0, 0.15);
      nose = U(r, 0.04, 0.1), tail = U(r, 0.0, 0.05);
      break;
    default:  // sedan, hatchback, estate; the round body reuses its cabin
      W = U(r, 0.36, 0.47), clear = U(r, 0.02, 0.05), H = U(r, 0.12, 0.18), ch = U(r, 0.09, 0.15);
      cl = U(r, 0.4, 0.7), cx = U(r, -0.15, 0.05), tf = U(r, 0.1, 0.45) * 0.5, tb = U(r, 0.0, 0.35) * 0.5;
      nose = U(r, 0.02, 0.1), tail = U(r, 0.0, 0.08);
      break;
  }
  const double y0 = clear, y1 = clear + H;
  if (type == kRound) {  // a round body and cabin (beetle-like)
    const double bh = U(r, 0.16, 0.24), rh = U(r, 0.12, 0.18), rl = U(r, 0.25, 0.38);
    add_ellipsoid(m, 0, y0 + bh / 2, 0, L / 2, bh / 2, W / 2, 20, 10);
    add_ellipsoid(m, U(r, -0.08, 0.02), y0 + bh * 0.75, 0, rl, rh + bh * 0.25, W * 0.42, 16, 8);
  } else {
    const double body[] = {-L / 2, y0, L / 2, y0, L / 2, y1 - nose * 1.5, L / 2 - nose * 1.2, y1,
                           -L / 2 + tail, y1, -L / 2, y1 - tail};
    add_prism(m, 2, body, 6, -W / 2, W / 2);
    const double cw = W * U(r, 0.8, 0.97);
    const double fx = std::min(cx + cl / 2, L / 2 - 0.02), bx = std::max(cx - cl / 2, -L / 2);
    const double cab[] = {bx, y1, fx, y1, fx - tf * (fx - bx), y1 + ch, bx + tb * (fx - bx), y1 + ch};
    add_prism(m, 2, cab, 4, -cw / 2, cw / 2);
    if (type == kPickup) {  // the bed's walls behind the cabin
      const double wh = U(r, 0.05, 0.09), bl = bx + L / 2;
      for (int s = -1; s <= 1; s += 2) add_box(m, -L / 2 + bl / 2, y1 + wh / 2, s * (W / 2 - 0.01), bl / 2, wh / 2, 0.01);
      add_box(m, -L / 2 + 0.01, y1 + wh / 2, 0, 0.01, wh / 2, W / 2);
    }
  }
  const double wr = U(r, 0.06, 0.1) * (type == kSuv || type == kPickup ? 1.2 : 1.0);
  const double wb = U(r, 0.56, 0.72) * L, wx = U(r, -0.04, 0.04), ww = U(r, 0.04, 0.07);
  wheels(m, wb, wx, wr, ww, W);
  if (type == kSports && coin(r, 0.5)) add_box(m, -L / 2 + 0.05, y1 + U(r, 0.03, 0.06), 0, 0.04, 0.006, W * 0.45);
}

// One wing pair (wing on each side, s = -1 and 1).
void wing_pair(Mesh* m, double span_half, double root, double tip, double sweep, double wx, double wy, double th,
               double lift) {
  for (int s = -1; s <= 1; s += 2) wing(m, s, span_half, root, tip, sweep, wx, wy, th, lift);
}

// A fin in the (x, y) plane at the tail: chord c at its root y0, height h.
void fin(Mesh* m, double x_back, double y0, double c, double h, double sweep, double th, double z = 0) {
  const double f[] = {x_back, y0, x_back + c, y0, x_back + sweep + c * 0.45, y0 + h, x_back + sweep, y0 + h};
  add_prism(m, 2, f, 4, z - th / 2, z + th / 2);
}

// Airliners and transports, fighters, light aircraft, gliders, flying wings
// and canards: span 0.45 .. 3.2 of the length (the manifest's real ones run
// 0.45 .. 3.1).
void airplane_v2(SplitMix* r, Mesh* m) {
  enum { kTransport, kFighter, kLight, kGlider, kFlyingWing, kCanard };
  const int type = pick(r, {0.4, 0.18, 0.15, 0.1, 0.07, 0.1});
  const double L = 1.0, th = U(r, 0.008, 0.022);
  if (type == kFlyingWing) {  // a swept planform, a small centre body, no tail
    const double span = U(r, 0.75, 1.3) * L, root = U(r, 0.6, 0.95) * L, tip = U(r, 0.05, 0.2) * L;
    // Draws are named before each call: the order of a call's arguments is
    // unspecified, and each compiler would draw them in its own.
    const double lift = U(r, 0.0, 0.05) * span, sweep = U(r, 0.3, 0.6) * span;
    wing_pair(m, span, root, tip, sweep, root / 2 - L / 2 + 0.02, 0, th * 1.5, lift);
    const double bz = U(r, 0.08, 0.18), by = U(r, 0.03, 0.07);
    add_ellipsoid(m, 0, 0, 0, L / 2, by, bz, 16, 8);
    if (coin(r, 0.4))
      for (int s = -1; s <= 1; s += 2) {
        const double h = U(r, 0.05, 0.12), c = U(r, 0.1, 0.2);
        fin(m, -L / 2 + 0.05, 0, c, h, 0.03, th, s * span * 0.3);
      }
    return;
  }
  double fr, span_half, root, taper, sweep, wx, wy, dihed;
  switch (type) {
    case kFighter:
      fr = U(r, 0.04, 0.07), span_half = U(r, 0.22, 0.38), root = U(r, 0.3, 0.5), taper = U(r, 0.05, 0.4);
      sweep = U(r, 0.4, 1.0) * span_half, wx = U(r, -0.2, -0.05), wy = U(r, -0.2, 0.3) * fr, dihed = U(r, -0.05, 0.03);
      break;
    case kLight:
      fr = U(r, 0.05, 0.08), span_half = U(r, 0.55, 0.8), root = U(r, 0.12, 0.2), taper = U(r, 0.5, 1.0);
      sweep = U(r, -0.03, 0.05) * span_half, wx = U(r, 0.05, 0.2), wy = (coin(r, 0.5) ? 0.9 : -0.7) * fr,
      dihed = U(r, 0.0, 0.06);
      break;
    case kGlider:
      fr = U(r, 0.025, 0.05), span_half = U(r, 0.9, 1.6), root = U(r, 0.07, 0.12), taper = U(r, 0.3, 0.7);
      sweep = U(r, -0.02, 0.04) * span_half, wx = U(r, 0.05, 0.18), wy = U(r, 0.3, 0.9) * fr, dihed = U(r, 0.0, 0.05);
      break;
    case kCanard:
      fr = U(r, 0.04, 0.07), span_half = U(r, 0.3, 0.55), root = U(r, 0.25, 0.45), taper = U(r, 0.1, 0.5);
      sweep = U(r, 0.3, 0.8) * span_half, wx = U(r, -0.3, -0.15), wy = U(r, -0.3, 0.3) * fr, dihed = U(r, -0.03, 0.05);
      break;
    default:  // transport: airliners, freighters, turboprops
      fr = U(r, 0.04, 0.075), span_half = U(r, 0.4, 0.65), root = U(r, 0.12, 0.28), taper = U(r, 0.2, 0.6);
      sweep = U(r, -0.02, 0.4) * span_half, wx = U(r, -0.1, 0.08), wy = U(r, -0.7, 0.8) * fr, dihed = U(r, 0.0, 0.08);
      break;
  }
  add_ellipsoid(m, 0.0, 0.0, 0.0, L / 2, fr, fr * U(r, 0.9, 1.1), 20, 10);
  if (type != kGlider) {
    const double sec_half = L * U(r, 0.2, 0.33), sec_x = U(r, -0.1, 0.05);
    add_cylinder(m, 0, std::array<double, 3>{sec_x, 0, 0}.data(), fr * 0.97, sec_half, 14);
  }
  wing_pair(m, span_half * L, root, root * taper, sweep, wx, wy, th, dihed * span_half);
  if (type == kTransport && coin(r, 0.7)) {  // engines under the wings, one or two per side
    const int per = coin(r, 0.3) ? 2 : 1;
    for (int s = -1; s <= 1; s += 2)
      for (int k = 0; k < per; ++k) {
        const double f = per == 1 ? U(r, 0.25, 0.45) : (k ? 0.6 : 0.3);
        const double c[3] = {wx + root * 0.4 - sweep * f, wy - fr * 0.8, s * span_half * f};
        const double half = root * U(r, 0.3, 0.5), radius = fr * U(r, 0.3, 0.5);
        add_cylinder(m, 0, c, radius, half, 12);
      }
  }
  if (type == kLight && coin(r, 0.8)) add_cylinder(m, 0, std::array<double, 3>{L / 2, 0, 0}.data(), fr * 2.2, 0.004, 16);
  if (type == kCanard) {  // a foreplane, no tailplane
    wing_pair(m, span_half * U(r, 0.3, 0.5), root * 0.35, root * 0.15, 0.05, L * 0.3, wy + fr * 0.3, th, 0.0);
  } else {  // the tailplane, low or on top of the fin (T-tail)
    const bool t_tail = coin(r, type == kGlider ? 0.7 : 0.25);
    const double fh = U(r, 0.12, 0.28) * (type == kGlider ? 1.2 : 1.0), fc = U(r, 0.1, 0.22);
    const double hs = U(r, 0.12, 0.25) * (type == kGlider ? 0.9 : 1.0), hc = U(r, 0.06, 0.14);
    const bool twin = type == kFighter && coin(r, 0.5);
    if (twin)
      for (int s = -1; s <= 1; s += 2) fin(m, -L / 2 + 0.02, fr * 0.3, fc, fh, U(r, -0.04, 0.02), th, s * fr * 0.8);
    else
      fin(m, -L / 2 + 0.01, fr * 0.4, fc, fh, -U(r, 0.0, 0.1), th);
    const double ty = t_tail && !twin ? fr * 0.4 + fh : U(r, -0.3, 0.5) * fr;
    const double tsweep = U(r, 0.0, 0.5) * hs, ttip = hc * U(r, 0.4, 0.9);
    wing_pair(m, hs, hc, ttip, tsweep, -L / 2 + hc * 0.7, ty, th, 0.0);
  }
}

// Two- to four-seat sofas, loveseats, corner sofas with a long second leg and
// chaises, with square or round arms and loose cushions.
void sofa_v2(SplitMix* r, Mesh* m) {
  const double W = 1.0, D = U(r, 0.3, 0.6), sh = U(r, 0.15, 0.3), bh = U(r, 0.32, 0.6);
  const double bt = U(r, 0.06, 0.18), at = coin(r, 0.15) ? 0.0 : U(r, 0.04, 0.16), ah = sh + U(r, 0.05, 0.22);
  const double leg = coin(r, 0.5) ? U(r, 0.02, 0.08) : 0.0;
  add_box(m, 0, leg + sh / 2, 0, D / 2, sh / 2, W / 2);                // seat base
  add_box(m, -D / 2 + bt / 2, leg + bh / 2, 0, bt / 2, bh / 2, W / 2);  // back at -X
  const bool round_arms = coin(r, 0.3);
  for (int s = -1; s <= 1 && at > 0; s += 2) {
    if (round_arms) {
      add_box(m, 0, leg + (ah - at / 2) / 2, s * (W / 2 - at / 2), D / 2, (ah - at / 2) / 2, at / 2);
      const double c[3] = {0, leg + ah - at / 2, s * (W / 2 - at / 2)};
      add_cylinder(m, 0, c, at / 2, D / 2, 12);
    } else {
      add_box(m, 0, leg + ah / 2, s * (W / 2 - at / 2), D / 2, ah / 2, at / 2);
    }
  }
  if (leg > 0)
    for (int i = 0; i < 4; ++i)
      add_box(m, ((i & 1) ? 1 : -1) * (D / 2 - 0.03), leg / 2, ((i & 2) ? 1 : -1) * (W / 2 - 0.03), 0.02, leg / 2, 0.02);
  const int corner = pick(r, {0.7, 0.18, 0.12});  // none, chaise, corner sofa
  if (corner) {
    const double ext = corner == 1 ? U(r, 0.2, 0.5) : U(r, 0.4, 0.8), ew = U(r, 0.25, 0.45);
    const double s = coin(r, 0.5) ? 1 : -1;
    add_box(m, D / 2 + ext / 2, leg + sh / 2, s * (W / 2 - ew / 2), ext / 2, sh / 2, ew / 2);
    if (corner == 2)  // the second leg's own back along its outer side
      add_box(m, D / 2 + ext / 2, leg + bh / 2, s * (W / 2 - bt / 2), ext / 2, bh / 2, bt / 2);
  }
  const int seats = 1 + int(r->uniform() * 4);  // loose seat cushions
  if (coin(r, 0.6)) {
    const double inner = W - 2 * at, cw = inner / seats, ct = U(r, 0.03, 0.07);
    for (int k = 0; k < seats; ++k)
      add_box(m, bt / 2, leg + sh + ct / 2, -inner / 2 + cw * (k + 0.5), (D - bt) / 2 - 0.01, ct / 2, cw / 2 - 0.008);
  }
  if (coin(r, 0.6))  // back cushions
    add_box(m, -D / 2 + bt + 0.04, leg + sh + (bh - sh) * 0.4, 0, 0.04, (bh - sh) * 0.35, W / 2 - at - 0.01);
}

// Four-legged chairs, stools and bar stools, upholstered armchairs and office
// chairs on a five-star base.
void chair_v2(SplitMix* r, Mesh* m) {
  enum { kLegs, kStool, kArmchair, kOffice };
  const int type = pick(r, {0.48, 0.12, 0.2, 0.2});
  if (type == kArmchair) {  // a block seat to the floor, thick back and arms
    const double W = U(r, 0.6, 0.9), D = U(r, 0.55, 0.8), sy = U(r, 0.3, 0.45), bh = U(r, 0.35, 0.6);
    const double bt = U(r, 0.1, 0.2), at = U(r, 0.08, 0.18), ah = U(r, 0.12, 0.25), leg = coin(r, 0.5) ? U(r, 0.03, 0.1) : 0;
    add_box(m, 0, leg + (sy - leg) / 2, 0, D / 2, (sy - leg) / 2, W / 2);
    add_box(m, -D / 2 + bt / 2, (sy + bh) / 2 + leg / 2, 0, bt / 2, (sy + bh - leg) / 2, W / 2);
    for (int s = -1; s <= 1; s += 2) add_box(m, 0, (sy + ah + leg) / 2, s * (W / 2 - at / 2), D / 2, (sy + ah - leg) / 2, at / 2);
    if (leg > 0)
      for (int i = 0; i < 4; ++i)
        add_box(m, ((i & 1) ? 1 : -1) * (D / 2 - 0.04), leg / 2, ((i & 2) ? 1 : -1) * (W / 2 - 0.04), 0.02, leg / 2, 0.02);
    return;
  }
  const double W = U(r, 0.35, 0.6), D = U(r, 0.35, 0.6), st = U(r, 0.02, 0.07), lt = U(r, 0.015, 0.04);
  const double sy = type == kStool ? (coin(r, 0.4) ? U(r, 0.6, 0.85) : U(r, 0.35, 0.5)) : U(r, 0.35, 0.55);
  if (type == kStool && coin(r, 0.4)) {
    const double c[3] = {0, sy - st / 2, 0};
    add_cylinder(m, 1, c, std::min(W, D) / 2, st / 2, 20);
  } else {
    add_box(m, 0, sy - st / 2, 0, D / 2, st / 2, W / 2);
  }
  if (type == kOffice) {  // a column on a five-star base with casters
    const double c[3] = {0, (sy - st) / 2, 0};
    add_cylinder(m, 1, c, lt * 1.2, (sy - st) / 2, 10);
    const double reach = U(r, 0.25, 0.35);
    for (int k = 0; k < 5; ++k) {
      const double a = 2 * kPi * k / 5 + 0.3;
      add_box(m, std::cos(a) * reach / 2, 0.04, std::sin(a) * reach / 2, 0.015 + std::fabs(std::cos(a)) * reach / 2, 0.015,
              0.015 + std::fabs(std::sin(a)) * reach / 2);
      add_box(m, std::cos(a) * reach, 0.02, std::sin(a) * reach, 0.02, 0.02, 0.02);
    }
  } else {
    const double splay = U(r, 0.0, 0.05);
    for (int i = 0; i < 4; ++i) {
      const double sx = (i & 1) ? 1 : -1, sz = (i & 2) ? 1 : -1;
      add_box(m, sx * (D / 2 - lt + splay * 0.5), (sy - st) / 2, sz * (W / 2 - lt + splay * 0.5), lt, (sy - st) / 2, lt);
    }
    if (coin(r, 0.4))  // stretchers between the legs
      for (int s = -1; s <= 1; s += 2) add_box(m, 0, sy * 0.3, s * (W / 2 - lt), D / 2 - lt, lt * 0.6, lt * 0.6);
  }
  if (type == kStool && coin(r, 0.7)) return;  // no back
  const double bh = type == kStool ? U(r, 0.1, 0.25) : U(r, 0.25, 0.6), bt = U(r, 0.02, 0.06);
  const double tilt = U(r, 0.0, 0.12);  // back leans towards -X
  const double gap = type == kOffice ? U(r, 0.03, 0.1) : 0.0;
  const double back[] = {-D / 2, sy + gap, -D / 2 + bt, sy + gap, -D / 2 + bt - tilt, sy + bh, -D / 2 - tilt, sy + bh};
  const double bw = type == kOffice ? W * U(r, 0.7, 1.0) : W;
  if (type == kOffice) add_box(m, -D / 2 + bt / 2, sy + gap / 2, 0, bt / 2, gap / 2 + 0.01, 0.03);
  if (type == kLegs && coin(r, 0.35)) {  // slatted back: two posts and a top rail
    for (int s = -1; s <= 1; s += 2) add_prism(m, 2, back, 4, s * W / 2 - (s > 0 ? lt * 2 : 0), s * W / 2 + (s < 0 ? lt * 2 : 0));
    const double rail[] = {-D / 2 - tilt * 0.8, sy + bh * 0.8, -D / 2 + bt - tilt * 0.8, sy + bh * 0.8,
                           -D / 2 + bt - tilt, sy + bh, -D / 2 - tilt, sy + bh};
    add_prism(m, 2, rail, 4, -W / 2, W / 2);
  } else {
    add_prism(m, 2, back, 4, -bw / 2, bw / 2);
  }
  if (type != kStool && coin(r, type == kOffice ? 0.6 : 0.3)) {  // arms
    const double ah = U(r, 0.12, 0.25);
    for (int s = -1; s <= 1; s += 2) {
      add_box(m, 0, sy + ah, s * (W / 2 - 0.02), D / 2 * 0.8, 0.015, 0.025);
      add_box(m, D / 2 - 0.06, sy + ah / 2, s * (W / 2 - 0.02), 0.015, ah / 2, 0.015);
    }
  }
}

}  // namespace

void add_box(Mesh* m, double cx, double cy, double cz, double hx, double hy, double hz) {
  uint32_t b = uint32_t(m->num_vertices());
  for (int i = 0; i < 8; ++i)
    vert(m, cx + ((i & 1) ? hx : -hx), cy + ((i & 2) ? hy : -hy), cz + ((i & 4) ? hz : -hz));
  // Outward-facing quads as two triangles each.
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    tri(m, b + f[0], b + f[1], b + f[2]);
    tri(m, b + f[0], b + f[2], b + f[3]);
  }
}

void add_ellipsoid(Mesh* m, double cx, double cy, double cz, double rx, double ry, double rz, int nu, int nv) {
  const uint32_t top = vert(m, cx + rx, cy, cz), bot = vert(m, cx - rx, cy, cz);
  // Poles on the x axis: the fuselage's nose and tail.
  const uint32_t base = uint32_t(m->num_vertices());
  for (int j = 1; j < nv; ++j) {
    const double t = kPi * j / nv, ct = std::cos(t), stt = std::sin(t);
    for (int i = 0; i < nu; ++i) {
      const double p = 2 * kPi * i / nu;
      vert(m, cx + rx * ct, cy + ry * stt * std::cos(p), cz + rz * stt * std::sin(p));
    }
  }
  auto id = [&](int j, int i) { return base + uint32_t((j - 1) * nu + (i % nu)); };
  for (int i = 0; i < nu; ++i) {
    tri(m, top, id(1, i + 1), id(1, i));
    tri(m, bot, id(nv - 1, i), id(nv - 1, i + 1));
  }
  for (int j = 1; j < nv - 1; ++j)
    for (int i = 0; i < nu; ++i) {
      tri(m, id(j, i), id(j, i + 1), id(j + 1, i + 1));
      tri(m, id(j, i), id(j + 1, i + 1), id(j + 1, i));
    }
}

void add_prism(Mesh* m, int a, const double* uw, int n, double lo, double hi) {
  const int ua = (a + 1) % 3, wa = (a + 2) % 3;
  const uint32_t b = uint32_t(m->num_vertices());
  for (int s = 0; s < 2; ++s)
    for (int i = 0; i < n; ++i) {
      double p[3];
      p[a] = s ? hi : lo;
      p[ua] = uw[2 * i];
      p[wa] = uw[2 * i + 1];
      vert(m, p[0], p[1], p[2]);
    }
  for (int i = 1; i + 1 < n; ++i) {
    tri(m, b, b + i + 1, b + i);                              // cap at lo
    tri(m, b + n, b + n + i, b + n + i + 1);                  // cap at hi
  }
  for (int i = 0; i < n; ++i) {
    const uint32_t i0 = b + i, i1 = b + (i + 1) % n;
    tri(m, i0, i1, i1 + n);
    tri(m, i0, i1 + n, i0 + n);
  }
}

void add_cylinder(Mesh* m, int a, const double c[3], double r, double hl, int n) {
  std::vector<double> uw(2 * n);
  const int ua = (a + 1) % 3, wa = (a + 2) % 3;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * kPi * i / n;
    uw[2 * i] = c[ua] + r * std::cos(t);
    uw[2 * i + 1] = c[wa] + r * std::sin(t);
  }
  add_prism(m, a, uw.data(), n, c[a] - hl, c[a] + hl);
}

bool has_generator(const std::string& cls) {
  return cls == "car" || cls == "airplane" || cls == "sofa" || cls == "chair" || cls == "table" || cls == "bed";
}

bool generate_shape(const std::string& cls, SplitMix* rng, Mesh* out, std::string* error,
                    const ProceduralOptions& po) {
  if (po.version != 1 && po.version != 2) {
    *error = "procedural generator version " + std::to_string(po.version) + " (known: 1, 2)";
    return false;
  }
  const bool v2 = po.version == 2;
  Mesh m;
  if (cls == "car") v2 ? car_v2(rng, &m) : car(rng, &m);
  else if (cls == "airplane") v2 ? airplane_v2(rng, &m) : airplane(rng, &m);
  else if (cls == "sofa") v2 ? sofa_v2(rng, &m) : sofa(rng, &m);
  else if (cls == "chair") v2 ? chair_v2(rng, &m) : chair(rng, &m);
  else if (cls == "table") {
    table(rng, &m);
    if (po.table_long_z)  // a quarter turn about +Y: (x, y, z) -> (z, y, -x), a rotation
      for (size_t k = 0; k + 2 < m.v.size(); k += 3) {
        const float x = m.v[k];
        m.v[k] = m.v[k + 2];
        m.v[k + 2] = -x;
      }
  }
  else if (cls == "bed") bed(rng, &m);
  else {
    *error = "no procedural generator for class '" + cls + "'";
    return false;
  }
  *out = std::move(m);
  return true;
}

}  // namespace hbeo::data
