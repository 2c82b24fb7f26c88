#!/usr/bin/env python3
"""How a column's particles move away from their start lattice: per saved state of an `sph run
--series DIR` (CSV files), the mean of v^2 / 2 (kinetic energy per unit mass), the rms
horizontal speed and the largest horizontal displacement in lattice spacings (dx from the
column's first two particles).

usage: python3 spread.py SERIES_DIR
"""
import csv
import glob
import math
import os
import sys


def load(path):
    return list(csv.DictReader(open(path)))


def main():
    files = sorted(glob.glob(os.path.join(sys.argv[1], "particles_*.csv")))
    start = load(files[0])
    dx = abs(float(start[1]["x"]) - float(start[0]["x"]))
    print("step  mean_v2_over_2_J_per_kg  rms_vx_m_s  max_dx_over_spacing  at_x  at_y")
    for f in files:
        p = load(f)
        ke = sum(0.5 * (float(q["vx"]) ** 2 + float(q["vy"]) ** 2) for q in p) / len(p)
        vx = math.sqrt(sum(float(q["vx"]) ** 2 for q in p) / len(p))
        moved = [abs(float(q["x"]) - float(a["x"])) / dx for q, a in zip(p, start)]
        i = max(range(len(moved)), key=moved.__getitem__)
        step = int(os.path.basename(f)[len("particles_"):-len(".csv")])
        print(f"{step:5d}  {ke:.3e}  {vx:.3e}  {moved[i]:.3f}  {float(start[i]['x']):+.3f}  {float(start[i]['y']):+.3f}")


if __name__ == "__main__":
    main()
