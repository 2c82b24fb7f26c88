#!/usr/bin/env python3
"""What the wall-pressure probe at Buchner's P1 sees while its reading is 0: from the series of a
`sph validate wall-pressure --series DIR` run (one variant, one resolution), for each kept state
between T = 2.4 and 3.3, the highest particle within 2 spacings of the right wall, the particles
in the band y = 0.2 ... 0.32 H and their distance from the wall (in spacings), and at the
sensor's centre (0.259 H on the wall) the Shepard kernel weight and pressure over the particles
and their mirror images (Wendland C2 of support h = 2 dx, the study's probe, and of support
2h). Usage: diagnose.py SERIES_DIR H_OVER_DX"""
import csv
import math
import re
import sys

H, G, RHO0 = 0.6, 9.81, 1000.0


def wendland(r, h):
    if r >= h:
        return 0.0
    q = r / h
    return 7.0 / (math.pi * h * h) * (1.0 - q) ** 4 * (1.0 + 4.0 * q)


def main(series, resolution):
    dx = H / resolution
    L = 5.366 * H
    h = 2.0 * dx
    pvd = open(f"{series}/particles.pvd").read()
    for t, f in re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', pvd):
        T = float(t) * math.sqrt(G / H)
        if not 2.4 <= T <= 3.3:
            continue
        rows = [(float(r["x"]), float(r["y"]), float(r["density"]), float(r["pressure"]))
                for r in csv.DictReader(open(f"{series}/{f.replace('.vtp', '.csv')}"))]
        near = [y for x, y, _, _ in rows if x > L - 2.0 * dx]
        band = sorted((L - x) / dx for x, y, _, _ in rows if 0.2 * H <= y <= 0.32 * H and x > L - 8.0 * dx)
        probes = []
        for support in (h, 2.0 * h):
            weight = total = 0.0
            for x, y, rho, p in rows:
                v = RHO0 * dx * dx / rho  # m / rho, m = rho0 dx^2 to the lattice's kernel sum
                for xi, yi in ((x, y), (2 * L - x, y), (x, -y), (2 * L - x, -y)):
                    w = wendland(math.hypot(L - xi, 0.259 * H - yi), support)
                    weight += v * w
                    total += v * w * p
            probes.append((weight, total / weight / (RHO0 * G * H) if weight > 0 else float("nan")))
        print(f"T {T:.2f}: highest within 2 dx of the wall {max(near, default=0.0) / H:.3f} H; "
              f"{len(band)} particles at y 0.2-0.32 H within 8 dx, nearest {band[0] if band else float('nan'):.2f} dx; "
              f"at the sensor, support h: weight {probes[0][0]:.3f}, p {probes[0][1]:.3f}; "
              f"support 2h: weight {probes[1][0]:.3f}, p {probes[1][1]:.3f} rho0 g H")


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]))
