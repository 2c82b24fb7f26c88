#!/usr/bin/python3
"""Candidates per particle of each grid search (kernels/README.md, "Grid options"), counted on the
host from a state that `sph run --dump` wrote and the run's `--json` (for the box and h).

The search is modelled in double precision as the kernels do it in float, without the margins
(which add under 3e-3 of a cell): the default's 3 cells of at least h on each axis around the
particle's own; the pruned search's rows of cells of h / K reaching the sphere of radius h (the
mirror image's reach near a wall included), each row's x range from the sphere's chord. The cell
layout follows core/cell_list.cpp's grid_layout (cells wider than the minimum by its float
margin, at most 8 N + 65536 of them). A pass's candidates are what its loop tests: density and
force both run the search, except that with the neighbour list the force pass reads the listed
particles (the pairs, or mirror images, within h) instead.

usage: candidates.py STATE.csv RUN.json [--mirror]   (the physical preset's walls are mirrors)
"""
import argparse
import json
import math

import numpy as np
from scipy.spatial import cKDTree


def float_margin(across):
    return 16.0 * 2.0 ** -24 * (across + 2.0)


def grid_layout(lo, hi, min_cell, max_cells):
    size = min_cell
    while True:
        dims = []
        for a in range(3):
            extent = hi[a] - lo[a]
            wide = size * (1.0 + float_margin(extent / size))
            dims.append(int(min(max(math.floor(extent / wide), 1), 1e9)))
        if np.prod(dims, dtype=float) <= max_cells:
            return np.array(dims)
        size *= (np.prod(dims, dtype=float) / max_cells) ** (1.0 / 3.0) * (1.0 + 1e-6)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("state")
    ap.add_argument("run")
    ap.add_argument("--mirror", action="store_true", help="mirror walls (images near a wall)")
    args = ap.parse_args()
    run = json.load(open(args.run))
    cfg = run["config"]
    lo = np.array(cfg["box"]["min"], float)
    hi = np.array(cfg["box"]["max"], float)
    h = float(cfg["h"])
    x = np.loadtxt(args.state, delimiter=",", skiprows=1, usecols=(0, 1, 2))
    n = len(x)
    max_cells = 8 * n + 65536

    # Neighbours (self included) within h, and with mirror walls the images within h of each
    # particle near a wall whose particle is not itself within h: what the list holds.
    tree = cKDTree(x)
    neighbours = np.array([len(v) for v in tree.query_ball_point(x, h)])
    listed = neighbours.copy()
    if args.mirror:
        for a in range(3):
            for wall, side in ((lo[a], -1), (hi[a], 1)):
                near = np.where(np.abs(x[:, a] - wall) < h)[0]
                mirrored = x[near].copy()
                mirrored[:, a] = 2 * wall - mirrored[:, a]
                # Images across one wall (corners add a few more; not counted here).
                extra = [len(v) for v in tree.query_ball_point(mirrored, h)]
                listed[near] += np.array(extra, dtype=int)

    rows = []
    for label, k, prune in (("default (3 cells of h per axis)", 1, False), ("grid_prune, K = 1", 1, True),
                            ("grid_prune, K = 2", 2, True), ("grid_prune, K = 3", 3, True)):
        dims = grid_layout(lo, hi, h / k, max_cells)
        inv = dims / (hi - lo)
        f = (x - lo) * inv  # cell units
        cell = np.clip(np.floor(f), 0, dims - 1).astype(int)
        counts = np.zeros(dims[::-1], dtype=np.int64)  # [z, y, x]
        np.add.at(counts, (cell[:, 2], cell[:, 1], cell[:, 0]), 1)
        prefix = np.zeros((dims[2], dims[1], dims[0] + 1), dtype=np.int64)
        prefix[:, :, 1:] = np.cumsum(counts, axis=2)
        cand = np.zeros(n, dtype=np.int64)
        if not prune:
            clo = np.maximum(cell - 1, 0)
            chi = np.minimum(cell + 1, dims - 1)
            for dz in range(3):
                for dy in range(3):
                    z = clo[:, 2] + dz
                    y = clo[:, 1] + dy
                    ok = (z <= chi[:, 2]) & (y <= chi[:, 1])
                    zz, yy = np.minimum(z, dims[2] - 1), np.minimum(y, dims[1] - 1)
                    cand += np.where(ok, prefix[zz, yy, chi[:, 0] + 1] - prefix[zz, yy, clo[:, 0]], 0)
        else:
            fm = f.copy()
            if args.mirror:
                for a in range(3):
                    near_lo = x[:, a] - lo[a] < h
                    near_hi = (hi[a] - x[:, a] < h) & ~near_lo
                    fm[near_lo, a] = -f[near_lo, a]
                    fm[near_hi, a] = 2 * dims[a] - f[near_hi, a]
            r = h * inv
            flo = np.clip(np.floor(np.minimum(f, fm) - r), 0, dims - 1).astype(int)
            fhi = np.clip(np.floor(np.maximum(f, fm) + r), 0, dims - 1).astype(int)

            def gap(fv, c, a):
                below = np.where(c == 0, 0.0, c - fv)
                above = np.where(c + 1 >= dims[a], 0.0, fv - (c + 1))
                return np.maximum(np.maximum(below, above), 0.0)

            span = int((fhi - flo).max()) + 1
            for oz in range(span):
                z = flo[:, 2] + oz
                zok = z <= fhi[:, 2]
                zc = np.minimum(z, dims[2] - 1)
                gz = (np.minimum(gap(f[:, 2], zc, 2), gap(fm[:, 2], zc, 2)) / inv[2]) ** 2
                for oy in range(span):
                    y = flo[:, 1] + oy
                    ok = zok & (y <= fhi[:, 1])
                    yc = np.minimum(y, dims[1] - 1)
                    g2 = gz + (np.minimum(gap(f[:, 1], yc, 1), gap(fm[:, 1], yc, 1)) / inv[1]) ** 2
                    ok &= g2 < h * h
                    chord = np.sqrt(np.maximum(h * h - g2, 0.0)) * inv[0]
                    xl = np.clip(np.floor(np.minimum(f[:, 0], fm[:, 0]) - chord), 0, dims[0] - 1).astype(int)
                    xh = np.clip(np.floor(np.maximum(f[:, 0], fm[:, 0]) + chord), 0, dims[0] - 1).astype(int)
                    cand += np.where(ok, prefix[zc, yc, xh + 1] - prefix[zc, yc, xl], 0)
        width = (hi[0] - lo[0]) / dims[0]
        rows.append((label, dims, width / h, cand))

    print(f"state {args.state}: N = {n}, h = {h:.6g}, box {lo.tolist()} .. {hi.tolist()}"
          f"{', mirror walls' if args.mirror else ''}")
    print(f"neighbours within h (self included): mean {neighbours.mean():.1f}, max {neighbours.max()}; "
          f"listed (with images): mean {listed.mean():.1f}, max {listed.max()}, over 64: {(listed > 64).mean() * 100:.2f} %")
    print("| search | cells | cell width / h | candidates a particle a pass (mean) | max | within h |")
    print("| --- | --- | --- | --- | --- | --- |")
    for label, dims, w, cand in rows:
        print(f"| {label} | {dims[0]} x {dims[1]} x {dims[2]} | {w:.3f} | {cand.mean():.1f} | {cand.max()} | "
              f"{neighbours.mean() / cand.mean() * 100:.0f} % |")


if __name__ == "__main__":
    main()
