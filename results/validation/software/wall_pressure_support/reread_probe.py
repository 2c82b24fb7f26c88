#!/usr/bin/env python3
"""Re-reads Buchner's sensor P1 from a wall-pressure run's --series states with several
interpolation radii: whether the probe's radius decides the load it reads.

  reread_probe.py SERIES_DIR H_OVER_DX
Wendland C2 (2D) of radius R = 2, 4, 8, 14 lattice spacings, Shepard-normalised, each particle and
its image in the right wall, five points over the sensor (0.2517-0.2667 H), 0 where the kernel
weight is below 0.1 (the study's probe with R = its smoothing length). The built-in tank."""
import sys

import numpy as np

from flow_snapshots import H, G, RHO0, states

X_WALL = 5.366 * H
RADII = (2, 4, 8, 14)


def wendland(r, R):
    q = np.clip(r / R, 0.0, 1.0)
    return 7.0 / (np.pi * R * R) * (1.0 - q) ** 4 * (1.0 + 4.0 * q)


def main():
    folder, dx = sys.argv[1], H / float(sys.argv[2])
    mass = RHO0 * dx * dx
    ys = [H * (0.2517 + (0.2667 - 0.2517) * (k + 0.5) / 5) for k in range(5)]
    print("T     " + "  ".join(f"R={k}dx" for k in RADII))
    for T, a in states(folder):
        if T < 2.3:
            continue
        x, y, rho, p = a[:, 0], a[:, 1], a[:, 4], a[:, 5]
        row = []
        for k in RADII:
            values = []
            for yy in ys:
                weight = total = 0.0
                for xx in (x, 2.0 * X_WALL - x):
                    w = wendland(np.hypot(xx - X_WALL, y - yy), k * dx) * mass / rho
                    weight += w.sum()
                    total += (w * p).sum()
                values.append(total / weight if weight >= 0.1 else 0.0)
            row.append(np.mean(values) / (RHO0 * G * H))
        print(f"{T:.2f}  " + "  ".join(f"{v:6.3f}" for v in row))


if __name__ == "__main__":
    main()
