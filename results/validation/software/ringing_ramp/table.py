#!/usr/bin/env python3
"""The tables of README.md from the hydrostatic.json files beside this script (run.sh's output).

usage: python3 results/validation/software/ringing_ramp/table.py
"""
import glob
import json
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def pct(v, digits=2):
    return "n/a" if v is None else f"{100 * v:.{digits}f} %"


def load(name):
    path = os.path.join(HERE, name, "hydrostatic.json")
    return json.load(open(path)) if os.path.exists(path) else None


def result(doc, scene):
    return next((r for r in doc["results"] if r["scene"] == scene), None) if doc else None


def sweep():
    print("| ramp (periods 4H/c) | 2D N = 800 Vulkan | 2D N = 800 CPU | 3D N = 1000 Vulkan | 3D N = 1000 CPU |")
    print("| --- | --- | --- | --- | --- |")
    periods = ["0.5", "1", "1.5", "2", "4", "8"]
    # Every file runs the unramped start too: the first one's.
    first = {b: load(f"{b}_p{periods[0]}") for b in ("vulkan", "cpu")}
    row = ["0 (gravity from the start)"]
    for scene in ("hydrostatic", "hydrostatic_3d"):
        for b in ("vulkan", "cpu"):
            r = result(first[b], scene)
            row.append(pct(r["ringing"]["amplitude"]) if r else "n/a")
    print("| " + " | ".join(row) + " |")
    for P in periods:
        row = [P]
        docs = {b: load(f"{b}_p{P}") for b in ("vulkan", "cpu")}
        for scene in ("hydrostatic", "hydrostatic_3d"):
            for b in ("vulkan", "cpu"):
                r = result(docs[b], scene)
                g = r.get("ringing_ramp") if r else None
                row.append(f"{pct(g['amplitude'])} ({g['ramp_time']:.3f} s)" if g else "n/a")
        print("| " + " | ".join(row) + " |")


def end_state():
    print("| run | ringing after 1 s | mean load | profile error at 1 s | mean / max density deviation at 1 s |")
    print("| --- | --- | --- | --- | --- |")
    for label, name, scene in (("2D N = 800", "vulkan_p8", "hydrostatic"), ("3D N = 1000", "vulkan_p8", "hydrostatic_3d"),
                               ("2D N = 3200", "vulkan_n3200_p8", "hydrostatic"),
                               ("2D N = 10000", "vulkan_n10000_p8", "hydrostatic")):
        r = result(load(name), scene)
        if not r:
            continue
        for key, how in (("ringing", "gravity from the start"), ("ringing_ramp", "ramp 8 periods")):
            g = r[key]
            print(f"| {label}, {how} | {pct(g['amplitude'])} | {g['mean']:.3f} | {pct(g['end_layer_profile_error'])} | "
                  f"{g['end_density_dev_mean_pct']:.2f} / {g['end_density_dev_max_pct']:.2f} % |")
        if name != "vulkan_n10000_p8":
            print(f"| {label}, settled (alpha 1, held, averaged) | | | {pct(r['layer_profile_error'])} | "
                  f"{r['density_dev_mean_pct']:.2f} / {r['density_dev_max_pct']:.2f} % |")


def fine():
    print("| 2D N | gravity from the start | ramp 1 | ramp 2 | ramp 4 | ramp 8 | ramp 9.5 | ramp 16, after 2 s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")

    def amp(name, key="ringing_ramp"):
        r = result(load(name), "hydrostatic")
        return pct(r[key]["amplitude"], 1 if r[key]["amplitude"] > 0.1 else 2) if r and r.get(key) else ""

    print(f"| 800 | {amp('vulkan_p1', 'ringing')} | {amp('vulkan_p1')} | {amp('vulkan_p2')} | {amp('vulkan_p4')} | "
          f"{amp('vulkan_p8')} | | |")
    print(f"| 3200 | {amp('vulkan_n3200_p1', 'ringing')} | {amp('vulkan_n3200_p1')} | {amp('vulkan_n3200_p2')} | "
          f"{amp('vulkan_n3200_p4')} | {amp('vulkan_n3200_p8')} | | |")
    print(f"| 10000 | {amp('vulkan_n10000_p8', 'ringing')} (CPU {amp('cpu_n10000_p8', 'ringing')}) | | | "
          f"{amp('cpu_n10000_p4')} (CPU) | {amp('vulkan_n10000_p8')} (CPU {amp('cpu_n10000_p8')}) | "
          f"{amp('cpu_n10000_p9.5')} (CPU) | {amp('cpu_n10000_p16_t2')} (CPU; unramped {amp('cpu_n10000_p16_t2', 'ringing')}) |")


def repeats():
    print("| ramp (periods) | 3D N = 1000, three runs without deterministic: gravity from the start | with the ramp |")
    print("| --- | --- | --- |")
    for P in ("4", "8"):
        a, b = [], []
        for k in (1, 2, 3):
            r = result(load(f"vulkan_3d_p{P}_run{k}"), "hydrostatic_3d")
            if r:
                a.append(pct(r["ringing"]["amplitude"]))
                b.append(pct(r["ringing_ramp"]["amplitude"]))
        print(f"| {P} | {', '.join(a)} | {', '.join(b)} |")


if __name__ == "__main__":
    for f in (sweep, repeats, fine, end_state):
        f()
        print()
