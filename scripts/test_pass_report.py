#!/usr/bin/env python3
"""Tests of scripts/pass_report.py (run by ctest; also by hand: /usr/bin/python3 scripts/test_pass_report.py).

A synthetic sph-bench file with known per-pass counters: the expected medians, ratios and the
variants' columns are computed here from the numbers written, not by the script's code.
"""

import json
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "pass_report.py")


def entry(backend, variant, ms, passes, gap, error=None):
    name = f"{backend}/dam_break_3d/grid/n:1000000/wg:128/mode:compute" + "".join(f"/{k}:{v}" for k, v in variant)
    b = {"name": name, "run_name": name, "run_type": "iteration", "gpu_ms_per_step": ms,
         "profiled_ms_per_step": sum(passes.values()) + gap, "gap_ms": gap}
    for p, v in passes.items():
        b[f"pass_ms/{p}"] = v
    if error:
        b = {"name": name, "run_name": name, "run_type": "iteration", "error_occurred": True, "error_message": error}
    return b


def document(benchmarks):
    ctx = {"vulkan.device": "Test GPU", "vulkan.driver": "1.0", "vulkan.software": "false",
           "opengl.device": "Test GPU", "opengl.driver": "1.0", "opengl.software": "false"}
    return {"context": ctx, "benchmarks": benchmarks}


class PassReport(unittest.TestCase):
    def run_report(self, benchmarks):
        d = tempfile.mkdtemp()
        path = os.path.join(d, "in.json")
        with open(path, "w") as f:
            json.dump(document(benchmarks), f)
        out = os.path.join(d, "out")
        r = subprocess.run([sys.executable, SCRIPT, path, "--out", out], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(out, "passes.md")) as f:
            return f.read(), out

    def test_medians_ratios_and_variants(self):
        vk = {"density_pressure": 0.4, "force": 0.5}
        gl = {"density_pressure": 0.8, "force": 1.0}
        benchmarks = [entry("vulkan", [], 1.0, vk, 0.1), entry("vulkan", [], 3.0, vk, 0.1),
                      entry("vulkan", [], 1.2, vk, 0.1),  # median 1.2
                      entry("opengl", [], 2.4, gl, 0.2),
                      entry("opengl", [("gl_source", "glsl")], 1.8, {"density_pressure": 0.6, "force": 0.7}, 0.2),
                      entry("vulkan", [("vk_robust", "on")], 0.0, {}, 0.0, error="refused")]
        text, out = self.run_report(benchmarks)
        self.assertIn("| pass | vulkan | opengl | vulkan vk_robust=on | opengl gl_source=glsl |", text)
        self.assertIn("| density_pressure | 0.4 | 0.8 | - | 0.6 |", text)
        self.assertIn("| **step** | 1.2 | 2.4 | - | 1.8 |", text)
        # OpenGL / Vulkan = 2.4 / 1.2 = 2; the GLSL variant against its own baseline 1.8 / 2.4 = 0.75,
        # against Vulkan 1.8 / 1.2 = 1.5.
        self.assertIn("| 1.2 | 2.4 | 2 | ", text)
        self.assertIn("opengl gl_source=glsl 0.75 (1.5)", text)
        self.assertIn("vulkan vk_robust=on: no timing (refused)", text)

    def test_fastest_and_slowest_batch(self):
        vk = {"density_pressure": 0.4, "force": 0.5}
        a, b = entry("vulkan", [], 1.5, vk, 0.1), entry("vulkan", [], 1.7, vk, 0.1)
        a.update(batch_ms_per_step_min=1.0, batch_ms_per_step_max=2.0)
        b.update(batch_ms_per_step_min=1.2, batch_ms_per_step_max=3.5)
        # Over both runs: the fastest batch 1.0, the slowest 3.5; OpenGL's entry has no such counters.
        text, _ = self.run_report([a, b, entry("opengl", [], 2.4, vk, 0.2)])
        self.assertIn("| timed batches, fastest / slowest | 1 / 3.5 | - |", text)
        # Results without the counters get no such row.
        text, _ = self.run_report([entry("vulkan", [], 1.5, vk, 0.1)])
        self.assertNotIn("| timed batches,", text)

    def test_host_seconds(self):
        vk = {"density_pressure": 0.4, "force": 0.5}
        a = entry("vulkan", [], 1.5, vk, 0.1)
        a.update({"host_s/scene": 2.0, "host_s/load": 0.5, "host_s/first_check": 1.0, "host_s/read_back": 0.25,
                  "host_s/check": 0.75, "host_s/calibrate": 9.0})
        # scene + load = 2.5; the checks with the read-back 1.0 + 0.25 + 0.75 = 2; OpenGL has none.
        text, _ = self.run_report([a, entry("opengl", [], 2.4, vk, 0.2)])
        self.assertIn("| host s: scene + load / checks | 2.5 / 2 | - |", text)
        text, _ = self.run_report([entry("vulkan", [], 1.5, vk, 0.1)])
        self.assertNotIn("| host s:", text)

    def test_buffer_memory(self):
        vk = {"density_pressure": 0.4, "force": 0.5}
        a, b = entry("vulkan", [], 1.5, vk, 0.1), entry("opengl", [], 2.4, vk, 0.2)
        a["buffer_mib"], b["buffer_mib"] = 1602.5, 1602.5
        text, _ = self.run_report([a, b, entry("vulkan", [("vk_robust", "on")], 1.5, vk, 0.1)])
        self.assertIn("| buffers, MiB | 1602 | 1602 | - |", text)
        text, _ = self.run_report([entry("vulkan", [], 1.5, vk, 0.1)])
        self.assertNotIn("| buffers, MiB", text)

    def test_steps_without_passes_give_a_table_and_no_plot(self):
        # Entries timed without --profile passes: the steps and ratios, a warning, no plot.
        benchmarks = [entry("vulkan", [], 1.2, {}, 0.0), entry("opengl", [], 2.4, {}, 0.0)]
        text, out = self.run_report(benchmarks)
        self.assertIn("| **step** | 1.2 | 2.4 |", text)
        self.assertFalse(os.path.exists(os.path.join(out, "passes.png")))

    def test_no_entries_is_an_error(self):
        d = tempfile.mkdtemp()
        path = os.path.join(d, "in.json")
        with open(path, "w") as f:
            json.dump(document([{"name": "other/thing", "run_type": "iteration"}]), f)
        r = subprocess.run([sys.executable, SCRIPT, path, "--out", os.path.join(d, "o")], capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)


if __name__ == "__main__":
    unittest.main()
