#!/usr/bin/env python3
"""Tests of scripts/scaling_report.py (run by ctest; also by hand: /usr/bin/python3 scripts/test_scaling_report.py).

A synthetic sph-bench file with known timings: the expectations (medians, ratios, slopes, the
spread mark, the failure list) are computed here from the numbers written, not by the script's code.
"""

import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "scaling_report.py")


def entry(backend, mode, n, wg, ms, error=None, variant=""):
    b = {"name": f"{backend}/dam_break/{mode}/n:{n}/wg:{wg}/mode:compute{variant}", "run_type": "iteration",
         "gpu_ms_per_step": ms, "steps_per_s": 1000.0 / ms, "particle_updates_per_s": n * 1000.0 / ms,
         "stable": 1.0}
    if error:
        b.update({"error_occurred": True, "error_message": error, "stable": 0.0})
    return b


def document(benchmarks):
    ctx = {"preset": "paper", "git_commit": "abc", "date": "2026-12-12T00:00:00",
           "vulkan.device": "Fake GPU", "vulkan.driver": "fake 1", "vulkan.software": "false",
           "opengl.device": "llvmpipe", "opengl.driver": "Mesa", "opengl.software": "true"}
    return {"context": ctx, "benchmarks": benchmarks}


def tables(md):
    out, caption, lines = {}, "", md.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("#"):
            caption = line.lstrip("#").strip()
        if line.startswith("| ") and i + 1 < len(lines) and lines[i + 1].startswith("| ---"):
            header = [c.strip() for c in line.strip("|").split("|")]
            rows = []
            for row in lines[i + 2:]:
                if not row.startswith("| "):
                    break
                rows.append(dict(zip(header, [c.strip() for c in row.strip("|").split("|")])))
            out[caption] = rows
    return out


class ScalingReport(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp()
        benchmarks = [
            entry("vulkan", "brute_tiled", 1000, 128, 2.0), entry("vulkan", "brute_tiled", 4000, 128, 32.0),
            entry("vulkan", "grid", 1000, 128, 1.0), entry("vulkan", "grid", 4000, 128, 4.0),
            entry("vulkan", "grid", 4000, 128, 8.0), entry("vulkan", "grid", 4000, 128, 5.0),  # median 5
            entry("opengl", "grid", 1000, 128, 0.5, error="unstable: density"),
            entry("vulkan", "brute_tiled", 4000, 64, 16.0),
            # A --variant's entry: its own table, not a fourth repetition of the baseline's 4000.
            entry("vulkan", "grid", 4000, 128, 0.5, variant="/list_bits:true/grid_unroll:4"),
        ]
        self.path = os.path.join(self.dir, "r.json")
        with open(self.path, "w") as f:
            json.dump(document(benchmarks), f)
        r = subprocess.run([sys.executable, SCRIPT, self.path, "--out", self.dir], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(self.dir, "scaling.md")) as f:
            self.md = f.read()
        self.t = tables(self.md)

    def test_medians_and_ratio(self):
        rows = {r["particles"]: r for r in self.t["dam_break, paper, compute mode, work-group size 128: steps/s (particle-updates/s)"]}
        self.assertEqual(rows["4,000"]["vulkan grid"], "200.0 † (800,000/s)")
        self.assertEqual(rows["1,000"]["vulkan brute_tiled"], "500.0 (500,000/s)")
        self.assertEqual(rows["4,000"]["vulkan grid / brute_tiled"], f"{32.0 / 5.0:.2f}x")

    def test_variant_is_its_own_configuration(self):
        caption = ("dam_break, paper + list_bits=true, grid_unroll=4, compute mode, work-group size 128: "
                   "steps/s (particle-updates/s)")
        rows = {r["particles"]: r for r in self.t[caption]}
        self.assertEqual(rows["4,000"]["vulkan grid"], "2,000 (8.0 M/s)")
        self.assertIn("3 measurements from 4 to 8 ms a step", self.md)  # the baseline's alone

    def test_slope(self):
        expected = math.log(32.0 / 2.0) / math.log(4.0)  # 2.00: quadratic
        self.assertIn(f"vulkan brute_tiled {expected:.2f} (N = 1,000 to 4,000)", self.md)
        self.assertIn(f"vulkan grid {math.log(5.0) / math.log(4.0):.2f}", self.md)

    def test_workgroup_table_and_marks(self):
        rows = {r["work-group size"]: r for r in self.t["dam_break, paper, compute mode, N = 4,000: steps/s against work-group size"]}
        self.assertEqual(rows["64"]["vulkan brute_tiled"], "**62.5**")
        self.assertEqual(rows["128"]["vulkan brute_tiled"], "31.2")
        self.assertIn("3 measurements from 4 to 8 ms a step", self.md)

    def test_software_and_failures_labelled(self):
        self.assertIn("llvmpipe; driver Mesa; CPU (software driver)", self.md)
        self.assertIn("unstable: density", self.md)
        self.assertNotIn("opengl grid", self.t["dam_break, paper, compute mode, work-group size 128: steps/s (particle-updates/s)"][0])

    def test_png(self):
        with open(os.path.join(self.dir, "scaling.png"), "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")

    def test_bad_input(self):
        r = subprocess.run([sys.executable, SCRIPT, os.path.join(self.dir, "missing.json"), "--out", self.dir],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1)


if __name__ == "__main__":
    unittest.main()
