#include "procedural.h"

#include <cmath>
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
  add_cylinder(m, 0, std::array<double, 3>{U(r, -0.1, 0.05), 0, 0}.data(), fr * 0.97, L * U(r, 0.2, 0.33), 14);
  const double span = U(r, 0.5, 1.1) * L / 2, root = U(r, 0.12, 0.3), taper = U(r, 0.2, 1.0);
  const double sweep = U(r, -0.05, 0.35) * span, wx = U(r, -0.15, 0.1), th = U(r, 0.008, 0.025);
  const double wy = U(r, -0.7, 0.7) * fr, dihed = U(r, -0.05, 0.12) * span;
  // Each wing is a planform quadrilateral in (x, z), extruded thinly in y.
  for (int s = -1; s <= 1; s += 2) {
    const double tip = root * taper;
    const double zr = 0, zt = s * span;
    double q[8] = {wx + root / 2, zr, wx - root / 2, zr, wx - sweep - tip / 2, zt, wx - sweep + tip / 2, zt};
    // add_prism along Y takes (u, w) = (z, x): convert and orient counter-clockwise.
    double uw[8];
    for (int i = 0; i < 4; ++i) { uw[2 * i] = q[2 * i + 1]; uw[2 * i + 1] = q[2 * i]; }
    if (s < 0) {
      double t[8];
      for (int i = 0; i < 4; ++i) { t[2 * i] = uw[2 * (3 - i)]; t[2 * i + 1] = uw[2 * (3 - i) + 1]; }
      for (int i = 0; i < 8; ++i) uw[i] = t[i];
    }
    add_prism(m, 1, uw, 4, wy - th / 2 + dihed * 0.5, wy + th / 2 + dihed * 0.5);
    if (coin(r, 0.6)) {  // engine under the wing
      const double c[3] = {wx + root * 0.3 - sweep * 0.4, wy - fr * 0.8, s * span * U(r, 0.25, 0.45)};
      add_cylinder(m, 0, c, fr * U(r, 0.35, 0.6), root * U(r, 0.3, 0.5), 12);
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
  Mesh m;
  if (cls == "car") car(rng, &m);
  else if (cls == "airplane") airplane(rng, &m);
  else if (cls == "sofa") sofa(rng, &m);
  else if (cls == "chair") chair(rng, &m);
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
