#!/usr/bin/env python3
"""Writes the committed seed corpora of the fuzz targets (tests/fuzz/corpus/).

    python3 tests/fuzz/make_corpus.py      # from the repository root

Byte layouts: the top of adapter_fuzz.cpp, estimator_fuzz.cpp and fuzz_view.h.
Deterministic: the same files every run.
"""
import math
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
NAN, INF = float("nan"), float("inf")


def f32(x):
    return struct.pack("<f", x)


def u32(x):
    return struct.pack("<I", x & 0xFFFFFFFF)


def palette(vals, mm=False):
    out = b""
    for v in vals:
        out += u32(int(v)) if mm else f32(v)
    return out


def image(w, h, cam, pal, pattern, *, mm=False, ortho=0, rect=None, large=False,
          both=False, null_mask=False):
    flags = (1 if mm else 0) | (2 if large else 0) | (4 if both else 0) | \
            (8 if null_mask else 0) | (16 if rect else 0)
    out = bytes([flags])
    if large:
        out += struct.pack("<HH", w + 8, h + 8)
    else:
        out += bytes([w + 2, h + 2])
    out += b"".join(f32(c) for c in cam)
    out += bytes([{0: 0, 1: 1, -1: 2, 2: 3}[ortho]])
    pal = list(pal) + [0] * (8 - len(pal))
    out += palette(pal, mm)
    if rect:
        out += bytes(rect)
    return out + bytes(pattern)


def blob_pattern(w, h, cx, cy, rx, ry, levels=4):
    """Explicit per-pixel pattern: an ellipse, depth index by distance."""
    p = bytearray()
    for y in range(h):
        for x in range(w):
            d = ((x - cx) / rx) ** 2 + ((y - cy) / ry) ** 2
            p.append(1 if d <= 1.0 else 0)
            p.append(min(levels - 1, int(d * levels)) if d <= 1.0 else 0)
    return bytes(p)


DEPTHS = [1.50, 1.52, 1.55, 1.60, NAN, INF, 0.0, -1.0]
CAM = (525.0, 525.0, 20.0, 15.0)
CAM_SMALL = (260.0, 260.0, 10.0, 8.0)


def adapter_header(crop=64, margin=0.1, background=-1.0, min_bbox=2):
    out = bytes([crop + 8])
    if margin is None:
        out += bytes([0])
    else:
        out += bytes([1]) + f32(margin)
    return out + f32(background) + struct.pack("<b", min_bbox)


def frame_pattern(path, w, h):
    """A committed demo frame's mask, nearest-downsampled to w x h, depth in 8 levels."""
    with open(path, "rb") as f:
        data = f.read()
    W, H = struct.unpack_from("<II", data, 8)
    fx, fy, cx, cy = struct.unpack_from("<ffff", data, 24)
    x0, y0, rw, rh = struct.unpack_from("<IIII", data, 8 + 16 + 16 + 36 + 12 + 4)
    off = 8 + 16 + 16 + 36 + 12 + 4 + 16 + 32
    depth = struct.unpack_from("<%dH" % (rw * rh), data, off)
    mask = data[off + 2 * rw * rh: off + 3 * rw * rh]
    # Window: the ROI grown to the output aspect, scale s source px per output px.
    s = max(rw / (w - 4), rh / (h - 4))
    ox, oy = x0 + rw / 2 - s * w / 2, y0 + rh / 2 - s * h / 2
    vals = [depth[i] for i in range(rw * rh) if mask[i]]
    lo, hi = min(vals), max(vals)
    pal = [lo + (hi - lo) * k / 7 for k in range(8)]
    pat = bytearray()
    for y in range(h):
        for x in range(w):
            sx, sy = int(ox + (x + 0.5) * s) - x0, int(oy + (y + 0.5) * s) - y0
            m = 0 <= sx < rw and 0 <= sy < rh and mask[sy * rw + sx]
            d = depth[sy * rw + sx] if m else 0
            pat.append(1 if m else 0)
            pat.append(min(7, int((d - lo) / (hi - lo + 1e-9) * 8)) if m else 0)
    # The downsampled camera: same field of view per pixel.
    cam = (fx / s, fy / s, (cx - ox) / s, (cy - oy) / s)
    return cam, [p / 1000.0 for p in pal], bytes(pat)


def adapter_seeds():
    w, h = 40, 30
    blob = blob_pattern(w, h, 20, 15, 9, 7)
    small = blob_pattern(12, 10, 6, 5, 4, 3)
    seeds = {
        "nominal_rect": adapter_header() + image(w, h, CAM, DEPTHS, b"\x01\x00\x01\x01\x01\x02",
                                                 rect=(64, 64, 192, 192)),
        "blob_metres": adapter_header() + image(w, h, CAM, DEPTHS, blob),
        "blob_mm_ortho": adapter_header(crop=32) + image(
            12, 10, (400.0, 400.0, 0.0, 0.0), [1500, 1510, 1520, 1600, 0, 65535], small,
            mm=True, ortho=1),
        "large_tiled": adapter_header() + image(
            640, 480, (525.0, 525.0, 319.5, 239.5), DEPTHS, b"\x00\x00\x00\x00\x01\x01\x01\x02",
            large=True, rect=(100, 90, 160, 170)),
        "too_large": adapter_header() + image(1281, 20, CAM, DEPTHS, b"\x01\x00", large=True),
        "nan_depth": adapter_header() + image(w, h, CAM, DEPTHS, b"\x01\x00\x01\x04\x00\x00"),
        "huge_depth": adapter_header() + image(
            w, h, CAM, [3.0e38, 3.4e38, 1e-45, 1e30], b"\x01\x00\x01\x01\x01\x03",
            rect=(10, 10, 250, 40)),
        "tiny_fx": adapter_header() + image(w, h, (1e-30, 1e-30, 20.0, 15.0), DEPTHS, blob[:400],
                                            rect=(60, 60, 200, 200)),
        "huge_fx": adapter_header() + image(w, h, (3e38, 3e38, 20.0, 15.0), [1e-40, 2e-40],
                                            b"\x01\x00\x01\x01", rect=(60, 60, 200, 200)),
        "far_principal_point": adapter_header() + image(
            w, h, (1.0, 1.0, 3e38, -3e38), DEPTHS, b"\x01\x00", rect=(60, 60, 200, 200)),
        "bad_camera": adapter_header() + image(w, h, (0.0, -1.0, NAN, INF), DEPTHS, b"\x01\x00",
                                               ortho=2, rect=(60, 60, 200, 200)),
        "bad_params": adapter_header(crop=200, margin=-1.0, background=NAN, min_bbox=-3) +
                      image(w, h, CAM, DEPTHS, b"\x01\x00", rect=(60, 60, 200, 200)),
        "one_pixel": adapter_header() + image(w, h, CAM, DEPTHS, b"", rect=(128, 128, 128, 128)),
        "full_mask": adapter_header(crop=1, margin=0.0, min_bbox=1) + image(
            3, 3, CAM, DEPTHS, b"\x81\x00"),
        "pointers": adapter_header() + image(w, h, CAM, DEPTHS, b"\x01\x00", both=True),
    }
    return seeds


def est_header(mode=0, xnn=False, means_first=False, depth_residual=False, perspective=False,
               mirror=False, raw_opts=None, top_k=8, budget=4, clock_deadline=None, seed=1,
               box=None, box_flags=0):
    m = mode | (4 if xnn else 0) | (8 if means_first else 0) | (16 if depth_residual else 0) | \
        (32 if perspective else 0) | (64 if mirror else 0) | (128 if raw_opts else 0)
    s = (budget - 1) & 7
    if clock_deadline is not None:
        s |= 8 | (clock_deadline << 4)
    k = (1 if box else 0) | box_flags
    out = bytes([m, top_k, s]) + u32(seed) + bytes([k])
    if raw_opts:
        out += b"".join(f32(v) for v in raw_opts)
    if box:
        out += bytes(box)
    return out


def estimator_seeds():
    w, h = 20, 16
    blob = blob_pattern(w, h, 10, 8, 6, 5)
    view = image(w, h, CAM_SMALL, DEPTHS, blob)
    rect = image(w, h, CAM, DEPTHS, b"\x01\x00\x01\x01\x01\x02\x01\x03", rect=(48, 64, 208, 192))
    cam, pal, pat = frame_pattern(os.path.join(ROOT, "firmware_demo/frames/car_az40_el20.hbf"),
                                  32, 24)
    car = image(32, 24, cam, pal, pat)
    seeds = {
        "posterior": est_header() + view,
        "posterior_car": est_header(budget=8) + car,
        "likelihood": est_header(mode=1) + rect,
        "point": est_header(mode=2) + view,
        "point_mirror": est_header(mode=2, mirror=True) + car,
        "uniform": est_header(mode=3, top_k=3) + rect,
        "mirror_depth": est_header(mirror=True, depth_residual=True, means_first=True) + view,
        "perspective": est_header(perspective=True, depth_residual=True) + car,
        "xnnpack": est_header(xnn=True, mirror=True) + view,
        "known_shape": est_header(box=(8, 10, 4, 24, 20, 28)) + rect,
        "known_shape_bad": est_header(box=(0, 0, 0, 31, 31, 31), box_flags=2) + rect,
        "deadline": est_header(budget=8, clock_deadline=3) + view,
        "raw_options": est_header(raw_opts=(1e-30, 1e30, 3e38, 1e-30), depth_residual=True) + rect,
        "bad_options": est_header(mode=3, mirror=True, top_k=0) + rect,
        "ortho_mm": est_header() + image(w, h, (300.0, 300.0, 0.0, 0.0),
                                         [1500, 1520, 1550, 1600], blob, mm=True, ortho=1),
        "far_principal_point": est_header() + image(w, h, (1.0, 1.0, 3e38, -3e38), DEPTHS, blob),
        "no_background": est_header() + image(6, 6, CAM, DEPTHS, b"\x01\x00"),
    }
    return seeds


def write(target, seeds):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    for name, data in seeds.items():
        with open(os.path.join(d, name), "wb") as f:
            f.write(data)
    print("%s: %d seeds, %d bytes" % (target, len(seeds), sum(map(len, seeds.values()))))


if __name__ == "__main__":
    write("adapter", adapter_seeds())
    write("estimator", estimator_seeds())
