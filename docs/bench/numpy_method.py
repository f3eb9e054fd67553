#!/usr/bin/env python3
"""The note's method, written with numpy, for scenario B (not run by CI).

Per pixel, per source, per sub-source, vectorised over the pixels: for each
line of sight from every wall pixel to one sub-source, test the person's body
cylinder and head sphere (the same exact segment tests as SCAENA), count the
clear sub-sources, and shade with I cos(theta) / (r^2 + eps).

    pip install numpy
    python3 docs/bench/numpy_method.py --size 800x400 --subsources 64
    python3 docs/bench/numpy_method.py --compare scaena-out/note-b_wall.npy

With --compare it checks the linear RGB irradiance against the .npy that
`scaena render note-b --size 800x400 --subsources 64` wrote (a scalar check:
numpy sums in its own order, so equality is to ~1e-6 relative, not bits).
"""

import argparse
import time

import numpy as np

EPS = 1e-4
MIN_OVERLAP = 1e-9
GOLDEN_ANGLE = 2.399963229728653

# Scenario B (scenes/note_b.toml): wall z = 5 m, 6 x 3 m, centre (0, 1.5, 5).
WALL_CENTRE = np.array([0.0, 1.5, 5.0])
WALL_U = np.array([1.0, 0.0, 0.0])
WALL_V = np.array([0.0, 1.0, 0.0])
WALL_N = np.array([0.0, 0.0, -1.0])
WALL_W, WALL_H = 6.0, 3.0
# The person: body cylinder r 0.25, h 1.80 on the floor at (0, 0, 2.5); head
# sphere r 0.12, 0.10 m below the top.
BODY_BASE, BODY_R, BODY_H = np.array([0.0, 0.0, 2.5]), 0.25, 1.80
HEAD_C, HEAD_R = np.array([0.0, 1.70, 2.5]), 0.12
# (label, position, intensity, diameter or None for a point)
SOURCES = [
    ("key", np.array([-1.5, 2.8, 0.5]), 8.0, 0.3),
    ("fill", np.array([1.5, 2.0, 0.8]), 3.0, 0.6),
    ("back", np.array([0.5, 3.2, 4.0]), 5.0, None),
]


def sunflower(n):
    i = np.arange(n, dtype=np.float64)
    r = np.sqrt((i + 0.5) / n)
    a = i * GOLDEN_ANGLE
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


def basis(w):
    """Duff et al. 2017 orthonormal pair, vectorised; w: (..., 3) unit."""
    sign = np.copysign(1.0, w[..., 2])
    a = -1.0 / (sign + w[..., 2])
    b = w[..., 0] * w[..., 1] * a
    e1 = np.stack([1.0 + sign * w[..., 0] ** 2 * a, sign * b, -sign * w[..., 0]], axis=-1)
    e2 = np.stack([b, sign + w[..., 1] ** 2 * a, -w[..., 1]], axis=-1)
    return e1, e2


def overlap_blocked(t0, t1):
    lo = np.maximum(t0, 0.0)
    hi = np.minimum(t1, 1.0)
    return (hi - lo) > MIN_OVERLAP


def hits_sphere(p, d, c, r):
    oc = p - c
    a = np.einsum("...k,...k->...", d, d)
    b = np.einsum("...k,...k->...", oc, d)
    cc = np.einsum("...k,...k->...", oc, oc) - r * r
    disc = b * b - a * cc
    ok = (disc > 0.0) & (a > 0.0)
    s = np.sqrt(np.where(ok, disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t0 = (-b - s) / a
        t1 = (-b + s) / a
    return ok & overlap_blocked(t0, t1)


def hits_cylinder(p, d, base, r, h):
    with np.errstate(divide="ignore", invalid="ignore"):
        ty0 = (base[1] - p[..., 1]) / d[..., 1]
        ty1 = (base[1] + h - p[..., 1]) / d[..., 1]
    flat = np.abs(d[..., 1]) < 1e-300
    inside_y = (p[..., 1] > base[1]) & (p[..., 1] < base[1] + h)
    s0 = np.where(flat, np.where(inside_y, -np.inf, np.inf), np.minimum(ty0, ty1))
    s1 = np.where(flat, np.where(inside_y, np.inf, -np.inf), np.maximum(ty0, ty1))
    ox = p[..., 0] - base[0]
    oz = p[..., 2] - base[2]
    a = d[..., 0] ** 2 + d[..., 2] ** 2
    b = ox * d[..., 0] + oz * d[..., 2]
    c = ox * ox + oz * oz - r * r
    disc = b * b - a * c
    ok = disc > 0.0
    s = np.sqrt(np.where(ok, disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        c0 = (-b - s) / a
        c1 = (-b + s) / a
    lo = np.maximum(s0, c0)
    hi = np.minimum(s1, c1)
    return ok & (a >= 1e-300) & overlap_blocked(lo, hi)


def blocked(p, q):
    d = q - p
    return hits_cylinder(p, d, BODY_BASE, BODY_R, BODY_H) | hits_sphere(p, d, HEAD_C, HEAD_R)


def render(nx, ny, n_sub):
    cols = -WALL_W / 2 + (np.arange(nx) + 0.5) * WALL_W / nx
    rows = WALL_H / 2 - (np.arange(ny) + 0.5) * WALL_H / ny
    a, b = np.meshgrid(cols, rows)  # (ny, nx)
    p = WALL_CENTRE + a[..., None] * WALL_U + b[..., None] * WALL_V
    offsets = sunflower(n_sub)
    total = np.zeros((ny, nx))
    for _label, s, intensity, diameter in SOURCES:
        to_s = s - p
        r2 = np.einsum("...k,...k->...", to_s, to_s)
        r = np.sqrt(r2)
        cos_t = np.einsum("...k,k->...", to_s, WALL_N) / r
        lit = cos_t > 0.0
        unocc = np.where(lit, intensity * cos_t / (r2 + EPS), 0.0)
        if diameter is None:
            vis = np.where(blocked(p, np.broadcast_to(s, p.shape)), 0.0, 1.0)
        else:
            w = -to_s / r[..., None]
            e1, e2 = basis(w)
            clear = np.zeros((ny, nx))
            for oa, ob in offsets:
                q = s + (diameter / 2) * (oa * e1 + ob * e2)
                clear += ~blocked(p, q)
            vis = clear / n_sub
        total += np.where(lit, vis * unocc, 0.0)
    return total


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", default="800x400")
    ap.add_argument("--subsources", type=int, default=64)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--compare", help="a .npy written by `scaena render` for the same size")
    args = ap.parse_args()
    nx, ny = (int(x) for x in args.size.lower().split("x"))
    times = []
    for _ in range(args.repeat):
        t = time.perf_counter()
        e = render(nx, ny, args.subsources)
        times.append(time.perf_counter() - t)
    times.sort()
    print(f"numpy method, scenario B {nx}x{ny}x{args.subsources}: "
          f"median {times[len(times) // 2]:.2f} s, best {times[0]:.2f} s over {args.repeat} runs "
          f"(numpy {np.__version__})")
    if args.compare:
        rgb = np.load(args.compare).astype(np.float64)
        # Scenario B's lamps share one colour: the scalar illuminance times
        # that colour is the RGB; compare the green channel after scaling.
        scale = rgb[..., 1].sum() / e.sum()
        rel = np.abs(rgb[..., 1] - scale * e) / np.maximum(np.abs(scale * e), 1e-12)
        print(f"against {args.compare}: max relative difference {rel.max():.2e} (scale {scale:.6f})")


if __name__ == "__main__":
    main()
