#!/usr/bin/env python3
"""The front and the flow at the right wall from a wall-pressure run's --series folder.

  flow_snapshots.py SERIES_DIR OUT.png
prints the leading particle's x/H against T and draws the particles near the right wall at
T = 2.2-3.2 coloured by p/(rho0 g H), Buchner's sensor P1 marked. The built-in tank: H = 0.6 m,
5.366 H long, g = 9.81. Needs numpy and matplotlib (Debian's /usr/bin/python3)."""
import re
import sys

import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

H, G, RHO0 = 0.6, 9.81, 1000.0
T_SCALE = (G / H) ** 0.5


def states(folder):
    """(T, columns x, y, vx, vy, density, pressure) for every state the series kept."""
    pvd = open(folder + "/particles.pvd").read()
    for t, name in re.findall(r'timestep="([^"]*)" part="0" file="([^"]*)"', pvd):
        yield float(t) * T_SCALE, np.loadtxt(folder + "/" + name.replace(".vtp", ".csv"), delimiter=",", skiprows=1)


def main():
    folder, out = sys.argv[1], sys.argv[2]
    wanted = (2.2, 2.4, 2.6, 2.8, 3.0, 3.2)
    snaps = {}
    for T, a in states(folder):
        if T > 1.0:
            print(f"T {T:.2f} front x/H {a[:, 0].max() / H:.3f}")
        for w in wanted:
            if abs(T - w) < 0.05:
                snaps[w] = a
    fig, axs = plt.subplots(2, 3, figsize=(15, 8))
    for ax, (T, a) in zip(axs.flat, sorted(snaps.items())):
        near = a[:, 0] > 4.0 * H
        sc = ax.scatter(a[near, 0] / H, a[near, 1] / H, c=a[near, 5] / (RHO0 * G * H), s=2, vmin=0, vmax=1.5, cmap="jet")
        ax.set_title(f"T = {T}")
        ax.set_xlim(4.2, 5.4)
        ax.set_ylim(0, 1.0)
        ax.set_aspect("equal")
        ax.axhspan(0.2517, 0.2667, xmin=0.97, color="k")
    fig.colorbar(sc, ax=axs, label="p / (rho0 g H)")
    fig.savefig(out, dpi=70)


if __name__ == "__main__":
    main()
