#!/usr/bin/env python3
"""Vectorised numpy evaluation of the same 10^6-point workspace summary that
`cspr bench` times (field workspace_summary_1e6_points_s): the built-in general
design (reference geometry, P moved by (0.013, -0.021, 0.008) m), a 100^3 grid
over [-0.5, 0.5]^2 x [-1.5, -0.2] m, tension limits 1..60 N, payload 0..1 kg,
accelerations up to (1, 1, 2) m/s^2. Independent route: numerical inverse of M
for every pose, all 32 sign vectors, tensions at all 16 wrench vertices.

Usage: python3 bench/numpy_workspace.py   (needs numpy: pip install numpy)
Prints one JSON object; the summary numbers can be compared with
`cspr workspace` on the same design and grid."""
import itertools
import json
import math
import time

import numpy as np


def design():
    a, b = np.zeros((6, 3)), np.zeros((6, 3))
    off = np.array([0.013, -0.021, 0.008])
    for k in range(3):
        th = math.pi / 2 + 2 * math.pi * k / 3
        c = np.array([math.cos(th), math.sin(th), 0.0])
        t = np.array([-math.sin(th), math.cos(th), 0.0]) * 0.1
        b[2 * k], b[2 * k + 1] = t - off, -t - off
        a[2 * k], a[2 * k + 1] = c + t, c - t
    return a, b


def main():
    a, b = design()
    mass, g = 1.0, 9.81
    n = 100
    xs = np.linspace(-0.5, 0.5, n)
    ys = np.linspace(-0.5, 0.5, n)
    zs = np.linspace(-1.5, -0.2, n)
    t0 = time.perf_counter()
    z, y, x = np.meshgrid(zs, ys, xs, indexing="ij")
    p = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)  # (N, 3), x fastest
    l = a[None, :, :] - p[:, None, :] - b[None, :, :]  # (N, 6, 3)
    e = l / np.linalg.norm(l, axis=2, keepdims=True)
    mom = np.cross(b[None, :, :], e)
    m = np.concatenate([e, mom], axis=2).transpose(0, 2, 1)  # (N, 6 rows, 6 cols)
    j = np.linalg.inv(m).transpose(0, 2, 1)  # J = M^-T
    jp, jr = j[:, :3, :], j[:, 3:, :]
    signs = np.array([s for s in itertools.product([1.0, -1.0], repeat=6) if s[0] > 0]).T  # (6, 32)
    sigma_p = np.linalg.norm(jp @ signs, axis=1).max(axis=1)
    sigma_r = np.linalg.norm(jr @ signs, axis=1).max(axis=1)
    tau = mass * g * jp[:, 2, :]
    in_sew = (tau > 0).all(axis=1)
    forces = []
    for dm in (0.0, 1.0):
        for sx, sy, sz in itertools.product([-1, 1], repeat=3):
            forces.append((mass + dm) * np.array([sx * 1.0, sy * 1.0, sz * 2.0 + g]))
    f = np.array(forces).T  # (3, 16)
    tk = np.einsum("nri,rk->nik", jp, f)  # (N, 6, 16)
    margin = np.minimum(tk - 1.0, 60.0 - tk).min(axis=(1, 2))
    sp, sr = sigma_p[in_sew], sigma_r[in_sew]
    stats = lambda v: {"mean": float(v.mean()), "p95": float(np.sort(v)[math.ceil(0.95 * len(v)) - 1]), "max": float(v.max())}
    out = {
        "points": int(len(p)),
        "in_sew": int(in_sew.sum()),
        "wrench_feasible": int((margin >= 0).sum()),
        "sigma_p": stats(sp),
        "sigma_r": stats(sr),
        "min_tension_margin": float(margin.min()),
        "elapsed_s": time.perf_counter() - t0,
        "numpy": np.__version__,
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
