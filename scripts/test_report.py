#!/usr/bin/env python3
"""Tests of scripts/report.py (run by ctest; also by hand).

  /usr/bin/python3 scripts/test_report.py --data tests/data   # the committed fixtures
  /usr/bin/python3 scripts/test_report.py --real results.json # a file sph-bench just wrote

The expectations are computed here from the JSON directly, with none of report.py's code: the
table cells must show exactly those numbers, and the plots must be real PNG images.
"""

import argparse
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
REPORT = os.path.join(HERE, "report.py")
PLOTS = ["particles.png", "workgroup.png", "cpu_overhead.png"]
ARGS = None


def run_report(files, out, *extra):
    return subprocess.run([sys.executable, REPORT, *files, "--out", out, *extra],
                          capture_output=True, text=True)


def tables(markdown):
    """Every Markdown table as (caption, header, rows); the caption is the last heading above it."""
    found, caption, lines = [], "", markdown.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("#"):
            caption = line.lstrip("#").strip()
        if line.startswith("| ") and i + 1 < len(lines) and lines[i + 1].startswith("| ---"):
            header = [c.strip() for c in line.strip("|").split("|")]
            rows = []
            i += 2
            while i < len(lines) and lines[i].startswith("| "):
                rows.append([c.strip() for c in lines[i].strip("|").split("|")])
                i += 1
            found.append((caption, header, rows))
            continue
        i += 1
    return found


def column(table, name):
    caption, header, rows = table
    j = header.index(name)
    return {r[0]: r[j] for r in rows}


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    assert head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


def steps_per_s(doc, name):
    """What the table must show for `name`: the median aggregate, else the single repetition;
    nothing when any repetition failed."""
    runs = [b for b in doc["benchmarks"] if b.get("run_name") == name]
    if not runs or any(b.get("error_occurred") for b in runs):
        return None
    median = [b for b in runs if b.get("aggregate_name") == "median"]
    return (median or runs)[0]["steps_per_s"]


def shown(v):
    """The report's format: 3 significant digits, thousands separated."""
    import math
    decimals = 2 - int(math.floor(math.log10(abs(v))))
    return f"{round(v):,.0f}" if decimals <= 0 else f"{v:,.{decimals}f}"


class FixtureReport(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.files = sorted(os.path.join(ARGS.data, f) for f in os.listdir(ARGS.data)
                           if f.startswith("bench_fixture_") and f.endswith(".json"))
        cls.docs = {os.path.basename(f): json.load(open(f)) for f in cls.files}
        cls.out = tempfile.mkdtemp(prefix="sph-report-test-")
        cls.result = run_report(cls.files, cls.out, "--link-prefix", "results/")
        with open(os.path.join(cls.out, "report.md"), encoding="utf-8") as f:
            cls.md = f.read()
        cls.tables = tables(cls.md)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.out, ignore_errors=True)

    def table(self, starts, section=0):
        matching = [t for t in self.tables if t[0].startswith(starts)]
        self.assertGreater(len(matching), section, f"no table '{starts}' #{section} in:\n{self.md}")
        return matching[section]

    def test_runs_cleanly(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)
        self.assertEqual(sorted(os.listdir(self.out)), sorted(PLOTS + ["report.md"]), "no temporary files left")

    def test_table_one_has_the_papers_figures_ours_and_the_ratio(self):
        t = self.table("Table I")
        doc = self.docs["bench_fixture_gpu_compute.json"]
        frame = self.docs["bench_fixture_gpu_frame.json"]
        self.assertIn("work-group size 128", t[0])
        self.assertEqual(column(t, "paper Vulkan fps")["5,000"], "486.80")
        self.assertEqual(column(t, "paper OpenGL fps")["20,000"], "120.80")
        self.assertEqual(column(t, "paper Vulkan/OpenGL")["5,000"], f"{486.80 / 602.90:.2f}")
        for n in (5000, 20000):
            vk = steps_per_s(doc, f"vulkan/dam_break/brute/n:{n}/wg:128/mode:compute")
            gl = steps_per_s(doc, f"opengl/dam_break/brute/n:{n}/wg:128/mode:compute")
            row = f"{n:,}"
            self.assertEqual(column(t, "Vulkan steps/s")[row], shown(vk))
            self.assertEqual(column(t, "OpenGL steps/s")[row], shown(gl))
            self.assertEqual(column(t, "Vulkan/OpenGL (compute)")[row], f"{vk / gl:.2f}")
            # Frame mode comes from the other file of the same devices: one section, merged.
            fvk = steps_per_s(frame, f"vulkan/dam_break/brute/n:{n}/wg:128/mode:frame")
            fgl = steps_per_s(frame, f"opengl/dam_break/brute/n:{n}/wg:128/mode:frame")
            self.assertEqual(column(t, "Vulkan fps")[row], shown(fvk))
            self.assertEqual(column(t, "Vulkan/OpenGL (frame)")[row], f"{fvk / fgl:.2f}")

    def test_repetitions_use_the_median_and_a_failed_repetition_invalidates_the_case(self):
        t = self.table("Table I")
        runs = [b for b in self.docs["bench_fixture_gpu_compute.json"]["benchmarks"]
                if b["run_name"] == "vulkan/dam_break/brute/n:5000/wg:128/mode:compute"]
        self.assertEqual(len([b for b in runs if b["run_type"] == "iteration"]), 2)
        self.assertEqual(column(t, "Vulkan steps/s")["5,000"], "2,000")  # the median, not a repetition
        # OpenGL at 10000: one valid repetition, one unstable: never reported as a timing.
        self.assertEqual(column(t, "OpenGL steps/s")["10,000"], "error")
        self.assertEqual(column(t, "Vulkan/OpenGL (compute)")["10,000"], "—")
        self.assertIn("unstable: 3 particles more than 1 h outside the box", self.md)

    def test_figure_one_marks_the_optimum_and_lists_the_refused_size(self):
        t = self.table("Fig. 1")
        self.assertIn("N = 20,000", t[0])
        vk = column(t, "Vulkan steps/s")
        self.assertEqual(vk["256"], "**260**")
        self.assertEqual(vk["128"], "250")
        self.assertEqual(column(t, "OpenGL steps/s")["128"], "**200**")
        self.assertEqual(column(t, "OpenGL steps/s")["1024"], "error")
        self.assertEqual(column(t, "paper OpenGL fps")["128"], "**121.30**")
        self.assertEqual(column(t, "paper OpenGL fps")["1024"], "83.40")
        self.assertIn("OpenGL, compute mode (n:20000/wg:1024): work-group size 1024 exceeds this device's limit of 512",
                      self.md)

    def test_time_per_step_shows_gpu_time_and_cpu_overhead(self):
        t = self.table("Time per step, compute mode")
        doc = self.docs["bench_fixture_gpu_compute.json"]
        b = [x for x in doc["benchmarks"] if x["run_name"] == "opengl/dam_break/brute/n:20000/wg:128/mode:compute"][0]
        self.assertEqual(column(t, "OpenGL GPU ms")["20,000"], shown(b["gpu_ms_per_step"]))
        self.assertEqual(column(t, "OpenGL CPU µs")["20,000"], shown(b["cpu_us_per_step"]))
        self.assertEqual(column(t, "GPU time Vulkan/OpenGL")["20,000"], "0.80")

    def test_devices_are_named_and_software_drivers_labelled_as_cpu(self):
        self.assertIn("### Fixture GPU 9000 (synthetic)", self.md)
        self.assertIn("### CPU (software driver): llvmpipe (LLVM 15.0.6, 256 bits)", self.md)
        self.assertIn("- OpenGL: llvmpipe (LLVM 15.0.6, 256 bits); driver Mesa 22.3.6; API 4.5 (Core Profile) "
                      "Mesa 22.3.6; CPU (software driver)", self.md)
        self.assertIn("- Vulkan: Fixture GPU 9000 (synthetic); driver fixture 1.0; API 1.3.0; hardware", self.md)
        self.assertIn("`bench_fixture_gpu_frame.json`", self.md)
        software = self.table("Table I", section=1)
        self.assertEqual(column(software, "OpenGL steps/s")["10,000"], "1.00")
        self.assertNotIn("Vulkan steps/s", software[1])

    def test_plots_are_images_and_linked_with_the_prefix(self):
        for p in PLOTS:
            w, h = png_size(os.path.join(self.out, p))
            self.assertGreater(w, 300)
            self.assertGreater(h, 200)
            self.assertIn(f"](results/{p})", self.md)

    def test_output_is_reproducible(self):
        out = tempfile.mkdtemp(prefix="sph-report-test-")
        try:
            self.assertEqual(run_report(self.files, out, "--link-prefix", "results/").returncode, 0)
            with open(os.path.join(out, "report.md"), encoding="utf-8") as f:
                self.assertEqual(f.read(), self.md)
        finally:
            shutil.rmtree(out, ignore_errors=True)

    def test_bad_input_is_one_line_and_exit_1(self):
        out = tempfile.mkdtemp(prefix="sph-report-test-")
        try:
            bad = os.path.join(out, "bad.json")
            with open(bad, "w") as f:
                f.write("{ not json")
            for files, expected in (([os.path.join(out, "missing.json")], "cannot read"),
                                    ([bad], "is not JSON"),
                                    ([os.path.join(ARGS.data, "core_mixed_scene.json")], "not a Google Benchmark")):
                r = run_report(files, os.path.join(out, "report"))
                self.assertEqual(r.returncode, 1, r.stderr)
                self.assertIn(expected, r.stderr)
                self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertFalse(os.path.exists(os.path.join(out, "report")), "nothing written on bad input")
        finally:
            shutil.rmtree(out, ignore_errors=True)


class AsRunReport(unittest.TestCase):
    """Table I "as run" (sph-bench --variant layout=authors) beside the default, from a synthetic
    fixture: names with a /layout:authors suffix are that variant's entries."""

    @classmethod
    def setUpClass(cls):
        cls.file = os.path.join(ARGS.data, "bench_as_run_fixture.json")
        cls.doc = json.load(open(cls.file))
        cls.out = tempfile.mkdtemp(prefix="sph-report-test-")
        cls.result = run_report([cls.file], cls.out)
        with open(os.path.join(cls.out, "report.md"), encoding="utf-8") as f:
            cls.md = f.read()
        cls.tables = tables(cls.md)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.out, ignore_errors=True)

    def value(self, name, key="steps_per_s"):
        runs = [b for b in self.doc["benchmarks"] if b["run_name"] == name and not b.get("error_occurred")]
        return runs[0][key] if runs else None

    def test_table_one_keeps_the_baseline(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)
        t = [t for t in self.tables if t[0].startswith("Table I:")][0]
        for n in (5000, 30000, 60000):
            self.assertEqual(column(t, "Vulkan steps/s")[f"{n:,}"],
                             shown(self.value(f"vulkan/dam_break/brute/n:{n}/wg:128/mode:compute")))

    def test_as_run_beside_as_meant_with_the_particles_outside_and_the_non_finite_count(self):
        t = [t for t in self.tables if t[0].startswith("Table I as run")][0]
        for n in (5000, 20000, 30000, 60000):
            row = f"{n:,}"
            base = f"vulkan/dam_break/brute/n:{n}/wg:128/mode:compute"
            meant, run = self.value(base), self.value(base + "/layout:authors")
            self.assertEqual(column(t, "Vulkan steps/s as meant")[row], shown(meant))
            self.assertEqual(column(t, "Vulkan steps/s as run")[row], shown(run))
            self.assertEqual(column(t, "Vulkan run/meant (compute)")[row], f"{run / meant:.2f}")
            # The paper programs' rule: 100 columns, rows past row 200 outside the box.
            outside = max(0, n - 201 * 100)
            self.assertEqual(column(t, "started outside the box")[row],
                             f"{outside:,} ({100 * outside / n:.0f} %)" if outside else "0")
            self.assertEqual(column(t, "non-finite at the end (as run)")[row],
                             f"{int(self.value(base + '/layout:authors', 'non_finite')):,}")
        # An as-run entry that blew up is an error, never a timing, and is listed with its variant.
        self.assertEqual(column(t, "OpenGL steps/s as run")["60,000"], "error")
        self.assertEqual(column(t, "OpenGL run/meant (compute)")["60,000"], "—")
        self.assertIn("(n:60000/wg:128/layout:authors): unstable: particle 7", self.md)

    def test_the_rows_that_would_have_timed_partly_nan_runs_are_named(self):
        self.assertIn("Rows of the paper's Table I that would have timed partly-NaN runs under that layout: "
                      "30,000, 60,000.", self.md)
        self.assertIn("above the top wall at N = 30,000 (9,900, 33 %), 60,000 (39,900, 66 %)", self.md)


class SummaryAndClocks(unittest.TestCase):
    """The report's summary (per backend pair the geometric mean of the steps/s ratio over the
    entries both measured; each backend's best entry by particle updates/s) and the marks of
    ratios whose two entries were timed by different clocks. The fixture as committed (every
    entry timed by GPU timestamps) and a copy whose OpenGL entries say wall clock (llvmpipe's
    fallback, in the label form of files older than the clock: token)."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="sph-report-summary-")
        src = os.path.join(ARGS.data, "bench_fixture_gpu_compute.json")
        cls.doc = json.load(open(src))
        mixed = json.loads(json.dumps(cls.doc))
        for b in mixed["benchmarks"]:
            if b["run_name"].startswith("opengl/") and b.get("label"):
                b["label"] = b["label"].replace("timing:gpu_timestamps", "timing:wall_clock_fallback")
        cls.mixed_path = os.path.join(cls.tmp, "mixed.json")
        with open(cls.mixed_path, "w") as f:
            json.dump(mixed, f)
        cls.md = {}
        for key, path in (("same", src), ("mixed", cls.mixed_path)):
            out = os.path.join(cls.tmp, key)
            r = run_report([path], out)
            assert r.returncode == 0, r.stderr
            with open(os.path.join(out, "report.md"), encoding="utf-8") as f:
                cls.md[key] = f.read()

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def expected(self):
        import math
        names = {b["run_name"] for b in self.doc["benchmarks"]}
        configs = {n.split("/", 1)[1] for n in names}
        ratios = []
        for c in sorted(configs):
            vk, gl = steps_per_s(self.doc, "vulkan/" + c), steps_per_s(self.doc, "opengl/" + c)
            if vk and gl:
                ratios.append(vk / gl)
        return len(ratios), math.exp(sum(math.log(r) for r in ratios) / len(ratios))

    def summary_line(self, md, start):
        lines = [l for l in md.splitlines() if l.startswith(start)]
        self.assertEqual(len(lines), 1, f"no single '{start}' line in:\n{md}")
        return lines[0]

    def test_geometric_mean_over_matching_entries(self):
        count, g = self.expected()
        self.assertGreater(count, 1)
        line = self.summary_line(self.md["same"], "- **Vulkan/OpenGL**: steps/s ratio ")
        self.assertIn(f"steps/s ratio {g:.3g}x, the geometric mean over {count} matching entries", line)
        self.assertNotIn("Warning", line)

    def test_best_entry_per_backend_by_particle_updates(self):
        for backend, title in (("vulkan", "Vulkan"), ("opengl", "OpenGL")):
            runs = [b for b in self.doc["benchmarks"] if b["run_name"].startswith(backend + "/")]
            valid = {}
            for b in runs:
                if b.get("error_occurred"):
                    valid[b["run_name"]] = None
                elif valid.get(b["run_name"], 0) is not None and b.get("aggregate_name") in (None, "median"):
                    if b.get("aggregate_name") == "median" or b["run_name"] not in valid:
                        valid[b["run_name"]] = b["particle_updates_per_s"]
            best = max((n for n, v in valid.items() if v), key=lambda n: valid[n])
            line = self.summary_line(self.md["same"], f"- best {title} (most particle updates/s): ")
            self.assertIn(f"`{best.split('/', 1)[1]}`", line)

    def test_mixed_clock_ratios_are_marked_and_warned(self):
        self.assertNotIn("†", self.md["same"])
        t = [x for x in tables(self.md["mixed"]) if x[0].startswith("Table I")][0]
        ratios = column(t, "Vulkan/OpenGL (compute)")
        marked = [r for r, v in ratios.items() if v != "—"]
        self.assertTrue(marked)
        for r in marked:
            self.assertTrue(ratios[r].endswith(" †"), f"row {r}: {ratios[r]}")
        self.assertIn("† the two entries were timed by different clocks", self.md["mixed"])
        count, _ = self.expected()
        line = self.summary_line(self.md["mixed"], "- **Vulkan/OpenGL**: steps/s ratio ")
        self.assertIn(f"**Warning**: {count} of the {count} compare different clocks (Vulkan gpu_timestamp, "
                      "OpenGL wall)", line)


def noisy_names(doc, threshold=0.2):
    """The entries whose valid repetitions' steps/s lie more than `threshold` apart, from the JSON."""
    by_name = {}
    for b in doc["benchmarks"]:
        if b.get("run_type") == "iteration" and not b.get("error_occurred"):
            by_name.setdefault(b["run_name"], []).append(b["steps_per_s"])
    return sorted(n for n, v in by_name.items() if len(v) > 1 and max(v) > (1 + threshold) * min(v))


class NoiseAndDuplicates(unittest.TestCase):
    """Entries whose repetitions spread more than the threshold are listed, with their range as
    the JSON has it; a case that two input files hold is named in a warning and in the report."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="sph-report-noise-")
        src = os.path.join(ARGS.data, "bench_fixture_gpu_compute.json")
        doc = json.load(open(src))
        cls.noisy = "vulkan/dam_break/brute/n:5000/wg:128/mode:compute"
        reps = [b for b in doc["benchmarks"] if b["run_name"] == cls.noisy and b.get("run_type") == "iteration"]
        assert len(reps) == 2
        reps[1]["steps_per_s"] = reps[0]["steps_per_s"] * 1.5  # 50 % apart
        cls.path = os.path.join(cls.tmp, "noisy.json")
        with open(cls.path, "w") as f:
            json.dump(doc, f)
        cls.expected = noisy_names(doc)
        cls.copy = os.path.join(cls.tmp, "copy.json")
        shutil.copy(src, cls.copy)
        cls.runs = {}
        for key, files in (("noisy", [cls.path]), ("twice", [src, cls.copy])):
            out = os.path.join(cls.tmp, key)
            r = run_report(files, out)
            assert r.returncode == 0, r.stderr
            with open(os.path.join(out, "report.md"), encoding="utf-8") as f:
                cls.runs[key] = (r.stderr, f.read())

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def listed(self, md, heading):
        lines, inside = [], False
        for line in md.splitlines():
            if line.startswith("#### "):
                inside = line.startswith(heading)
            elif inside and line.startswith("- `"):
                lines.append(line.split("`")[1])
        return lines

    def test_noisy_entries_are_the_ones_spread_beyond_the_threshold(self):
        _, md = self.runs["noisy"]
        self.assertIn(self.noisy, self.expected)
        self.assertEqual(sorted(self.listed(md, "#### Noisy entries")), self.expected)
        line = [l for l in md.splitlines() if l.startswith(f"- `{self.noisy}`")][0]
        self.assertIn("50 % apart", line)

    def test_a_case_in_two_files_is_warned_about_and_listed(self):
        stderr, md = self.runs["twice"]
        doc = json.load(open(self.copy))
        names = sorted({b["run_name"] for b in doc["benchmarks"]})
        self.assertEqual(sorted(self.listed(md, "#### Entries in more than one file")), names)
        self.assertEqual(stderr.count("report.py: warning: "), len(names))
        self.assertIn("copy.json", stderr)
        # The same entries in both copies do not make them noisy: only the fixture's own spreads
        # (computed here) may be listed.
        fixture = json.load(open(os.path.join(ARGS.data, "bench_fixture_gpu_compute.json")))
        self.assertEqual(sorted(set(self.listed(md, "#### Noisy entries"))), noisy_names(fixture))


class RealReport(unittest.TestCase):
    """The report of a file sph-bench wrote: every valid timing appears where it belongs."""

    def test_report_of_a_real_run(self):
        doc = json.load(open(ARGS.real))
        out = tempfile.mkdtemp(prefix="sph-report-test-")
        try:
            r = run_report([ARGS.real], out)
            self.assertEqual(r.returncode, 0, r.stderr)
            md = open(os.path.join(out, "report.md"), encoding="utf-8").read()
            for p in PLOTS:
                png_size(os.path.join(out, p))
            ctx = doc["context"]
            for b in ctx["backends"].split(","):
                self.assertIn(ctx[f"{b}.device"], md)
                if ctx[f"{b}.software"] == "true":
                    self.assertIn("CPU (software driver)", md)
            found = tables(md)
            fig = [t for t in found if t[0].startswith("Fig. 1")]
            valid = 0
            for b in doc["benchmarks"]:
                if b.get("run_type") != "iteration" or b.get("error_occurred"):
                    if b.get("error_occurred"):
                        self.assertIn(b["error_message"], md)
                    continue
                backend, _, _, n, wg, mode = b["run_name"].split("/")
                if mode != "mode:compute":
                    continue
                n, wg = int(n[2:]), int(wg[3:])
                matching = [t for t in fig if f"N = {n:,}" in t[0]]
                self.assertTrue(matching, f"no work-group table for N = {n}")
                title = {"cpu": "CPU reference", "vulkan": "Vulkan", "opengl": "OpenGL"}[backend]
                cell = column(matching[0], f"{title} steps/s")[str(wg)].strip("*")
                self.assertEqual(cell, shown(steps_per_s(doc, b["run_name"])))
                valid += 1
            self.assertGreater(valid, 0, "the run produced no valid timing")
        finally:
            shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", help="folder with the bench_fixture_*.json and bench_as_run_fixture.json files")
    parser.add_argument("--real", help="a results file written by sph-bench")
    ARGS, rest = parser.parse_known_args()
    suites = []
    if ARGS.data:
        suites.append(unittest.defaultTestLoader.loadTestsFromTestCase(FixtureReport))
        suites.append(unittest.defaultTestLoader.loadTestsFromTestCase(AsRunReport))
        suites.append(unittest.defaultTestLoader.loadTestsFromTestCase(SummaryAndClocks))
        suites.append(unittest.defaultTestLoader.loadTestsFromTestCase(NoiseAndDuplicates))
    if ARGS.real:
        suites.append(unittest.defaultTestLoader.loadTestsFromTestCase(RealReport))
    if not suites:
        parser.error("give --data and/or --real")
    result = unittest.TextTestRunner(verbosity=2).run(unittest.TestSuite(suites))
    sys.exit(0 if result.wasSuccessful() else 1)
