#!/usr/bin/env python3
"""Tables and plots from sph-bench results (Google Benchmark JSON).

usage: /usr/bin/python3 scripts/report.py RESULTS.json [RESULTS.json ...] --out DIR [--link-prefix P]

Writes into DIR:
  report.md         Markdown, ready to include verbatim in README: per device, Table I in the
                    paper's form (our steps/s and fps beside the paper's GTX 1070 fps, with the
                    Vulkan/OpenGL ratio per row), the Fig. 1 work-group table, GPU time against
                    CPU overhead per step, the entries that produced no timing, and the sources.
  particles.png     steps/s against particle count, log-log, every backend, the paper's points.
  workgroup.png     steps/s against work-group size (the Fig. 1 analogue), the paper's points.
  cpu_overhead.png  CPU time per step (recording and submission) against particle count.
  passes.md, passes.png
                    with results measured with --profile passes: scripts/pass_report.py's per-pass
                    tables and stacked bars, one bar per backend and variant.

Files whose backends ran on the same devices and drivers (say a compute-mode and a frame-mode run
on one machine) are merged into one section; different devices get sections of their own.
Results from software drivers (lavapipe, llvmpipe, the CPU reference) are labelled
"CPU (software driver)". Needs matplotlib (Debian's /usr/bin/python3 has it after scripts/setup.sh);
where the python3 first on PATH lacks it, one line says how to get it.
"""

import argparse
import math
import os
import statistics
import sys
from collections import OrderedDict

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
import needs  # noqa: E402
import outputs  # noqa: E402
from pass_report import ReportError, parse_name, load as load_benchmark_json  # noqa: E402  (one reader of results files and names)

# The paper: S. I. Gunadi and P. Yugopuspito, "Real-Time GPU-based SPH Fluid Simulation Using
# Vulkan and OpenGL Compute Shaders", Universitas Pelita Harapan. Measured on a GTX 1070 with an
# i5-6600K, Windows 10, NVIDIA driver 390.77, Vulkan SDK 1.0.65.1: frames per second counted over
# 20 s of wall-clock time, one simulation step and one rendered frame (1000 x 1000, vsync off) per
# loop iteration, work-group size 128.
PAPER_SOURCE = ("Gunadi & Yugopuspito, *Real-Time GPU-based SPH Fluid Simulation Using Vulkan and "
                "OpenGL Compute Shaders*: GTX 1070, i5-6600K, Windows 10, NVIDIA driver 390.77, "
                "Vulkan SDK 1.0.65.1; fps over 20 s of wall-clock time, one step and one rendered "
                "frame per loop, vsync off")
# Table I, frame rates (fps): particles -> (Vulkan, OpenGL).
PAPER_TABLE_I = OrderedDict([
    (5000, (486.80, 602.90)),
    (10000, (271.80, 302.65)),
    (20000, (115.95, 120.80)),
    (30000, (59.15, 58.65)),
    (40000, (39.70, 27.50)),
    (50000, (35.75, 20.80)),
    (60000, (28.40, 15.25)),
])
PAPER_TABLE_I_WORKGROUP = 128
# Fig. 1, work-group size -> frame rate (fps), OpenGL, 20000 particles (read from the figure).
PAPER_FIG_1 = OrderedDict([(16, 52.0), (32, 76.45), (64, 119.8), (128, 121.3), (256, 112.1),
                           (512, 110.65), (1024, 83.4)])
PAPER_FIG_1_PARTICLES = 20000
# The paper programs' own layout (sph-bench --variant layout=authors): their fixed lattice of
# spacing 0.01 filled row by row, this many columns. Row 200 lies on the wall; every particle
# past row 200 starts outside the box (dam_break above the top wall, cube_drop below the floor),
# and their programs turn those into NaN within two steps.
AUTHORS_COLUMNS = {"dam_break": 100, "cube_drop": 125}
AS_RUN = "layout:authors"  # the name suffix of that variant


def authors_outside(scene, n):
    """Particles that the paper programs' layout puts outside the box at N = n, or None."""
    columns = AUTHORS_COLUMNS.get(scene)
    return None if columns is None else max(0, n - 201 * columns)


BACKEND_ORDER = ["vulkan", "opengl", "cpu"]
BACKEND_TITLE = {"vulkan": "Vulkan", "opengl": "OpenGL", "cpu": "CPU reference"}
BACKEND_COLOR = {"vulkan": "tab:red", "opengl": "tab:blue", "cpu": "tab:green"}
GROUP_MARKERS = ["o", "s", "^", "D", "v", "P"]
SOFTWARE = "CPU (software driver)"


def title(backend):
    return BACKEND_TITLE.get(backend, backend)


def backend_rank(backend):
    return (BACKEND_ORDER.index(backend) if backend in BACKEND_ORDER else len(BACKEND_ORDER), backend)


# ---------------------------------------------------------------------------------------------
# Reading results

COUNTERS = ["steps_per_s", "frames_per_s", "gpu_ms_per_step", "cpu_us_per_step", "wall_ms_per_step",
            "particle_updates_per_s", "batch_steps", "non_finite", "started_outside"]


class Case:
    """One benchmark name in one file: its repetitions, aggregates and errors."""

    def __init__(self, fields):
        self.fields = fields
        self.iterations = []
        self.aggregates = {}
        self.errors = []
        self.label = ""

    def value(self):
        """The counters of this case (the median over repetitions), or None after any error:
        an unstable or failed repetition makes the whole case invalid, never a timing."""
        if self.errors or not (self.iterations or "median" in self.aggregates):
            return None
        if "median" in self.aggregates:
            source = [self.aggregates["median"]]
        else:
            source = self.iterations
        out = {}
        for c in COUNTERS:
            values = [b[c] for b in source if isinstance(b.get(c), (int, float))]
            if values:
                out[c] = statistics.median(values)
        # With --benchmark_report_aggregates_only the repetitions themselves are not in the file.
        out["repetitions"] = max(1, len(self.iterations),
                                 int(self.aggregates.get("median", {}).get("repetitions", 1)))
        return out

    def spread(self):
        """(lowest, highest) steps/s over the repetitions, or None with fewer than two."""
        values = [b["steps_per_s"] for b in self.iterations if isinstance(b.get("steps_per_s"), (int, float))]
        if self.errors or len(values) < 2:
            return None
        return min(values), max(values)


def load_results(path):
    doc = load_benchmark_json(path)
    context = doc.get("context", {})
    cases = OrderedDict()
    skipped = 0
    for b in doc["benchmarks"]:
        name = b.get("run_name", b.get("name", ""))
        fields = parse_name(name)
        if fields is None:
            skipped += 1
            continue
        case = cases.setdefault(name if not name.endswith("/manual_time") else name[:-len("/manual_time")],
                                Case(fields))
        if b.get("label"):
            case.label = b["label"]
        if b.get("error_occurred"):
            case.errors.append(b.get("error_message", "error"))
        elif b.get("run_type") == "aggregate":
            case.aggregates[b.get("aggregate_name", "")] = b
        else:
            case.iterations.append(b)
    if not cases:
        raise ReportError(f"'{path}' holds no sph-bench results (names backend/scene/neighbour/n:N/wg:W/mode:M)")
    if skipped:
        print(f"report.py: {path}: skipped {skipped} entries with other names", file=sys.stderr)
    backends = sorted({c.fields["backend"] for c in cases.values()}, key=backend_rank)
    return {"path": path, "context": context, "cases": cases, "backends": backends}


def device_of(context, backend):
    get = lambda key, default="?": context.get(f"{backend}.{key}", default)
    return {
        "api": get("api", backend),
        "api_version": get("api_version"),
        "device": get("device"),
        "driver": get("driver"),
        "software": get("software", "false") == "true",
    }


class Group:
    """Result files whose backends ran on the same devices and drivers."""

    def __init__(self, devices):
        self.devices = devices  # backend -> device dict
        self.files = []
        self.cases = OrderedDict()  # name -> [Case, ...] (one per file)
        self.duplicates = OrderedDict()  # name -> the files that each hold it, when more than one
        self.file_of = {}  # id(Case) -> its file

    @property
    def software(self):
        return all(d["software"] for d in self.devices.values())

    def title(self):
        names = []
        for b in sorted(self.devices, key=backend_rank):
            if b == "cpu" and len(self.devices) > 1:
                continue  # the CPU reference runs beside a GPU: name the GPU
            if self.devices[b]["device"] not in names:
                names.append(self.devices[b]["device"])
        text = " / ".join(names)
        return f"{SOFTWARE}: {text}" if self.software else text

    def backends(self):
        return sorted(self.devices, key=backend_rank)

    def value(self, backend, scene, neighbour, n, wg, mode, variant=""):
        """(counters, None), (None, error message) or (None, None) when not measured."""
        name = f"{backend}/{scene}/{neighbour}/n:{n}/wg:{wg}/mode:{mode}" + (f"/{variant}" if variant else "")
        cases = self.cases.get(name, [])
        values = [c.value() for c in cases]
        valid = [v for v in values if v is not None]
        if valid:  # another file may have measured what one could not
            return {k: statistics.median([v[k] for v in valid if k in v])
                    for k in valid[0]}, None
        for c in cases:
            if c.errors:
                return None, c.errors[0]
        return None, None

    def clock(self, name):
        """The clock that timed case `name` in this group: "gpu_timestamp" or "wall" (the label's
        clock:, or for files older than it, its timing: source), None when unknown."""
        for c in self.cases.get(name, []):
            tokens = dict(t.partition(":")[::2] for t in c.label.split())
            if tokens.get("clock"):
                return tokens["clock"]
            if tokens.get("timing"):
                return "gpu_timestamp" if tokens["timing"] == "gpu_timestamps" else "wall"
        return None

    def mixed_clocks(self, a, b, scene, neighbour, n, wg, mode, variant=""):
        """Whether backends a and b timed this configuration by different clocks."""
        suffix = f"/{scene}/{neighbour}/n:{n}/wg:{wg}/mode:{mode}" + (f"/{variant}" if variant else "")
        ca, cb = self.clock(a + suffix), self.clock(b + suffix)
        return ca is not None and cb is not None and ca != cb

    def labels(self, backend, mode):
        out = []
        for cases in self.cases.values():
            for c in cases:
                if (c.fields["backend"] == backend and c.fields["mode"] == mode and not c.fields["variant"]
                        and c.label and not c.errors):
                    timing = c.label.split()[0].partition(":")[2]
                    if timing and timing not in out:
                        out.append(timing)
        return out


def group_results(results):
    groups = OrderedDict()
    for r in results:
        devices = {b: device_of(r["context"], b) for b in r["backends"]}
        key = tuple(sorted((b, d["device"], d["driver"], d["api_version"]) for b, d in devices.items()))
        group = groups.setdefault(key, Group(devices))
        group.files.append(r)
        for name, case in r["cases"].items():
            before = group.cases.setdefault(name, [])
            if before:
                group.duplicates.setdefault(name, [group.file_of[id(c)] for c in before])
                group.duplicates[name].append(r["path"])
            before.append(case)
            group.file_of[id(case)] = r["path"]
    for g in groups.values():
        for name, paths in g.duplicates.items():
            print(f"report.py: warning: {name} is in {len(paths)} files ({', '.join(paths)}): "
                  "the tables show the median of their values", file=sys.stderr)
    return list(groups.values())


def studies(group):
    """(scene, neighbour) pairs measured in this group (baseline entries), in first-seen order."""
    out = []
    for cases in group.cases.values():
        f = cases[0].fields
        if not f["variant"] and (f["scene"], f["neighbour"]) not in out:
            out.append((f["scene"], f["neighbour"]))
    return out


def points(group, scene, neighbour, variant=""):
    pts = set()
    for cases in group.cases.values():
        f = cases[0].fields
        if f["scene"] == scene and f["neighbour"] == neighbour and f["variant"] == variant:
            pts.add((f["n"], f["wg"]))
    return pts


def particle_sweep_workgroup(pts):
    """The work-group size of the particle-count table: the paper's 128 when measured at two or
    more counts, else the size measured at the most counts."""
    by_wg = {}
    for n, wg in pts:
        by_wg.setdefault(wg, set()).add(n)
    if not by_wg:
        return None
    if len(by_wg.get(PAPER_TABLE_I_WORKGROUP, ())) >= 2:
        return PAPER_TABLE_I_WORKGROUP
    return max(sorted(by_wg), key=lambda wg: (len(by_wg[wg]), wg == PAPER_TABLE_I_WORKGROUP))


def workgroup_sweep_counts(pts):
    by_n = {}
    for n, wg in pts:
        by_n.setdefault(n, set()).add(wg)
    return sorted(n for n, wgs in by_n.items() if len(wgs) >= 2)


def modes_measured(group, backend, variant=""):
    """The modes with at least one valid timing for `backend` (the rest only has error entries,
    listed under "Entries without a timing")."""
    return [m for m in ("compute", "frame")
            if any(cs[0].fields["backend"] == backend and cs[0].fields["mode"] == m
                   and cs[0].fields["variant"] == variant
                   and any(c.value() is not None for c in cs) for cs in group.cases.values())]


# ---------------------------------------------------------------------------------------------
# Formatting

def sig(v, digits=3):
    """3 significant digits, thousands separated: 0.0123, 1.23, 123, 12,345."""
    if v == 0 or not math.isfinite(v):
        return "0" if v == 0 else str(v)
    decimals = digits - 1 - int(math.floor(math.log10(abs(v))))
    if decimals <= 0:
        return f"{round(v):,.0f}"
    return f"{v:,.{decimals}f}"


def ratio(a, b, mixed=False):
    """a / b, marked with MIXED_CLOCKS when the two were timed by different clocks."""
    return (f"{a / b:.2f}" + (MIXED_CLOCKS if mixed else "")) if a and b else "—"


# The mark of a ratio between entries timed by different clocks, and its footnote.
MIXED_CLOCKS = " †"
MIXED_CLOCKS_NOTE = ("† the two entries were timed by different clocks (one by GPU timestamps, the other by the "
                     "wall clock, as llvmpipe's GL timer reads zero): not a like-for-like ratio.")


def summary_section(group):
    """The lines a user can quote, as sph-bench prints at the end of a sweep: per backend pair the
    geometric mean of the steps/s ratio over the configurations both measured (baseline and
    variants alike), a warning when those ratios mix clocks, and each backend's best configuration
    by particle updates per second."""
    by_backend = OrderedDict((b, {}) for b in group.backends())
    for name in group.cases:
        backend, _, config = name.partition("/")
        if backend not in by_backend:
            continue
        v, _ = group.value(*name_args(name))
        if v and v.get("steps_per_s"):
            by_backend[backend][config] = v
    lines = []
    names = list(by_backend)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            common = [c for c in by_backend[a] if c in by_backend[b]]
            if not common:
                continue
            ratios = [by_backend[a][c]["steps_per_s"] / by_backend[b][c]["steps_per_s"] for c in common]
            g = math.exp(sum(math.log(r) for r in ratios) / len(ratios))
            text = (f"- **{title(a)}/{title(b)}**: steps/s ratio {g:.3g}x, the geometric mean over {len(common)} "
                    f"matching {'entry' if len(common) == 1 else 'entries'}")
            if len(common) > 1:
                text += f" (range {min(ratios):.3g}x to {max(ratios):.3g}x)"
            mixed = sum(group.clock(f"{a}/{c}") != group.clock(f"{b}/{c}") for c in common)
            if mixed:
                text += (f". **Warning**: {mixed} of the {len(common)} compare different clocks "
                         f"({title(a)} {group.clock(a + '/' + common[0]) or '?'}, "
                         f"{title(b)} {group.clock(b + '/' + common[0]) or '?'}): not a like-for-like comparison")
            lines.append(text)
    for b, configs in by_backend.items():
        best = max(configs, key=lambda c: configs[c].get("particle_updates_per_s", 0.0), default=None)
        if best:
            v = configs[best]
            lines.append(f"- best {title(b)} (most particle updates/s): `{best}`, {sig(v['steps_per_s'])} steps/s, "
                         f"{v.get('particle_updates_per_s', 0.0):.3g} particle updates/s "
                         f"({group.clock(b + '/' + best) or '?'} clock)")
    if not lines:
        return ""
    return "\n".join(["#### Summary", ""] + lines)


def name_args(name):
    """The Group.value arguments of a benchmark name."""
    f = parse_name(name)
    return f["backend"], f["scene"], f["neighbour"], f["n"], f["wg"], f["mode"], f["variant"]


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def cell(group, backend, scene, neighbour, n, wg, mode, counter, fmt=sig, variant=""):
    v, err = group.value(backend, scene, neighbour, n, wg, mode, variant)
    if err:
        return "error", None
    if v is None or counter not in v:
        return "—", None
    return fmt(v[counter]), v[counter]


# ---------------------------------------------------------------------------------------------
# The report

def preset_of(group):
    presets = {r["context"].get("preset", "?") for r in group.files}
    return presets.pop() if len(presets) == 1 else "/".join(sorted(presets))


def table_one(group, scene, neighbour, pts):
    wg = particle_sweep_workgroup(pts)
    counts = sorted({n for n, w in pts if w == wg})
    backends = group.backends()
    paper = preset_of(group) == "paper" and any(n in PAPER_TABLE_I for n in counts)
    compute = [b for b in backends if "compute" in modes_measured(group, b)]
    frame = [b for b in backends if "frame" in modes_measured(group, b)]
    pair = lambda bs: "vulkan" in bs and "opengl" in bs
    header = ["particles"]
    if paper:
        header += ["paper Vulkan fps", "paper OpenGL fps", "paper Vulkan/OpenGL"]
    header += [f"{title(b)} steps/s" for b in compute]
    if pair(compute):
        header.append("Vulkan/OpenGL (compute)")
    header += [f"{title(b)} fps" for b in frame]
    if pair(frame):
        header.append("Vulkan/OpenGL (frame)")
    rows = []
    marked = False
    for n in counts:
        row = [f"{n:,}"]
        if paper:
            pv = PAPER_TABLE_I.get(n)
            row += [f"{pv[0]:.2f}", f"{pv[1]:.2f}", ratio(*pv)] if pv else ["—", "—", "—"]
        for mode, bs, counter in (("compute", compute, "steps_per_s"), ("frame", frame, "steps_per_s")):
            values = {}
            for b in bs:
                text, values[b] = cell(group, b, scene, neighbour, n, wg, mode, counter)
                row.append(text)
            if pair(bs):
                mixed = group.mixed_clocks("vulkan", "opengl", scene, neighbour, n, wg, mode)
                marked = marked or (mixed and values.get("vulkan") and values.get("opengl"))
                row.append(ratio(values.get("vulkan"), values.get("opengl"), mixed))
        rows.append(row)
    caption = (f"#### Table I: steps per second against particle count ({scene}, {preset_of(group)} preset, "
               f"{neighbour} neighbour search, work-group size {wg})")
    notes = ("steps/s: simulation steps per second of GPU time (compute mode); fps: frames per second "
             "of GPU time, each frame one step and one offscreen draw of the particles (1000 x 1000, "
             "5-pixel points; frame mode). Ratios above 1: Vulkan faster.")
    if marked:
        notes += " " + MIXED_CLOCKS_NOTE
    if paper:
        notes += (" The paper's fps are wall-clock frames (one step and one presented frame, vsync off) "
                  "on a GTX 1070.")
        caveat = partly_nan_caveat(scene, [n for n in counts if n in PAPER_TABLE_I])
        if caveat:
            notes += "\n\n" + caveat
    return wg, counts, "\n".join([caption, "", table(header, rows), "", notes])


def partly_nan_caveat(scene, counts):
    """Which rows of the paper's Table I would have timed partly-NaN runs, had the paper made
    them by changing its programs' particle count alone (it does not say how it made them)."""
    rows = [(n, authors_outside(scene, n)) for n in counts]
    rows = [(n, k) for n, k in rows if k]
    if not rows:
        return ""
    where = "above the top wall" if scene == "dam_break" else "below the floor"
    listed = ", ".join(f"{n:,} ({k:,}, {100 * k / n:.0f} %)" for n, k in rows)
    return (f"Caveat: the paper does not say how it made its rows other than 20,000. Had it changed only "
            f"its programs' particle count, their fixed lattice (spacing 0.01, filled row by row) would "
            f"have put particles {where} at N = {listed}; their programs turn those into NaN within two "
            f"steps, which makes the remaining pair tests cheaper: those rows of its Table I would have "
            f"timed partly-NaN runs. `--variant layout=authors` times that start here (\"as run\").")


def figure_one(group, scene, neighbour, pts):
    parts = []
    backends = group.backends()
    paper = preset_of(group) == "paper"
    for n in workgroup_sweep_counts(pts):
        wgs = sorted({w for m, w in pts if m == n})
        columns = []  # (backend, mode) measured at two sizes or more at this count
        for b in backends:
            for mode in modes_measured(group, b):
                valid = [w for w in wgs if group.value(b, scene, neighbour, n, w, mode)[0]]
                if len(valid) >= 2:
                    columns.append((b, mode))
        header = ["work-group size"]
        show_paper = paper and n == PAPER_FIG_1_PARTICLES
        if show_paper:
            header.append("paper OpenGL fps")
        header += [f"{title(b)} {'steps/s' if m == 'compute' else 'fps'}" for b, m in columns]
        compute_pair = ("vulkan", "compute") in columns and ("opengl", "compute") in columns
        if compute_pair:
            header.append("Vulkan/OpenGL (compute)")
        # The best size per column is set in bold: the optimum on this device.
        best = {}
        for b, m in columns:
            vals = [(group.value(b, scene, neighbour, n, w, m)[0] or {}).get("steps_per_s") for w in wgs]
            vals = [(v, w) for v, w in zip(vals, wgs) if v]
            if vals:
                best[(b, m)] = max(vals)[1]
        rows = []
        marked = False
        for w in wgs:
            row = [str(w)]
            if show_paper:
                pv = PAPER_FIG_1.get(w)
                row.append(f"**{pv:.2f}**" if pv and w == max(PAPER_FIG_1, key=PAPER_FIG_1.get)
                           else (f"{pv:.2f}" if pv else "—"))
            values = {}
            for b, m in columns:
                text, v = cell(group, b, scene, neighbour, n, w, m, "steps_per_s")
                values[(b, m)] = v
                row.append(f"**{text}**" if best.get((b, m)) == w else text)
            if compute_pair:
                va, vb = values.get(("vulkan", "compute")), values.get(("opengl", "compute"))
                mixed = group.mixed_clocks("vulkan", "opengl", scene, neighbour, n, w, "compute")
                marked = marked or (mixed and va and vb)
                row.append(ratio(va, vb, mixed))
            rows.append(row)
        parts.append("\n".join([
            f"#### Fig. 1: steps per second against work-group size ({scene}, {preset_of(group)} preset, "
            f"{neighbour} neighbour search, N = {n:,})", "", table(header, rows), "",
            "Bold: the fastest size in each column." + (" " + MIXED_CLOCKS_NOTE if marked else "")]))
    return "\n\n".join(parts)


def time_per_step(group, scene, neighbour, wg, counts):
    parts = []
    for mode in ("compute", "frame"):
        bs = [b for b in group.backends() if mode in modes_measured(group, b)]
        if not bs:
            continue
        header = ["particles"]
        device = "device" if group.software else "GPU"
        for b in bs:
            header += [f"{title(b)} {device} ms", f"{title(b)} CPU µs", f"{title(b)} wall ms"]
        pair = "vulkan" in bs and "opengl" in bs
        if pair:
            header.append("GPU time Vulkan/OpenGL")
        rows = []
        marked = False
        for n in counts:
            if not any(group.value(b, scene, neighbour, n, wg, mode)[0] for b in bs):
                continue  # not measured in this mode (errors are listed below)
            row = [f"{n:,}"]
            gpu = {}
            for b in bs:
                text, gpu[b] = cell(group, b, scene, neighbour, n, wg, mode, "gpu_ms_per_step")
                row += [text, cell(group, b, scene, neighbour, n, wg, mode, "cpu_us_per_step")[0],
                        cell(group, b, scene, neighbour, n, wg, mode, "wall_ms_per_step")[0]]
            if pair:
                mixed = group.mixed_clocks("vulkan", "opengl", scene, neighbour, n, wg, mode)
                marked = marked or (mixed and gpu.get("vulkan") and gpu.get("opengl"))
                row.append(ratio(gpu.get("vulkan"), gpu.get("opengl"), mixed))
            rows.append(row)
        sources = ", ".join(f"{title(b)} {'/'.join(group.labels(b, mode)) or '?'}" for b in bs)
        parts.append("\n".join([
            f"#### Time per step, {mode} mode: {device} time against CPU overhead (work-group size {wg})", "",
            table(header, rows), "",
            f"{device} ms: device time per step (the benchmark's time); CPU µs: host time spent recording "
            "and submitting per step (the CPU overhead); wall ms: host wall time per step, waiting "
            f"included. Timing source: {sources}." + (" " + MIXED_CLOCKS_NOTE if marked else "")]))
    return "\n\n".join(parts)


def as_run_table(group, scene, neighbour, wg):
    """Table I "as run" beside "as meant": the paper programs' own layout (variant layout=authors)
    beside the default scaled lattice, with the particles that started outside the box and the
    non-finite count at the end of each as-run entry."""
    pts = points(group, scene, neighbour, AS_RUN)
    counts = sorted({n for n, w in pts if w == wg})
    columns = [(b, m) for b in group.backends() for m in modes_measured(group, b, AS_RUN)]
    if not counts or not columns:
        return ""
    paper = preset_of(group) == "paper"
    unit = lambda m: "steps/s" if m == "compute" else "fps"
    header = ["particles"]
    if paper:
        header += ["paper Vulkan fps", "paper OpenGL fps"]
    header.append("started outside the box")
    for b, m in columns:
        header += [f"{title(b)} {unit(m)} as meant", f"{title(b)} {unit(m)} as run", f"{title(b)} run/meant ({m})"]
    header.append("non-finite at the end (as run)")
    rows = []
    for n in counts:
        row = [f"{n:,}"]
        if paper:
            pv = PAPER_TABLE_I.get(n)
            row += [f"{pv[0]:.2f}", f"{pv[1]:.2f}"] if pv else ["—", "—"]
        outside, non_finite = set(), set()
        cells = []
        for b, m in columns:
            meant_text, meant = cell(group, b, scene, neighbour, n, wg, m, "steps_per_s")
            run_text, run = cell(group, b, scene, neighbour, n, wg, m, "steps_per_s", variant=AS_RUN)
            cells += [meant_text, run_text, ratio(run, meant)]
            v, _ = group.value(b, scene, neighbour, n, wg, m, AS_RUN)
            if v and "started_outside" in v:
                outside.add(int(v["started_outside"]))
            if v and "non_finite" in v:
                non_finite.add(int(v["non_finite"]))
        if not outside and authors_outside(scene, n) is not None:
            outside.add(authors_outside(scene, n))  # no valid as-run entry: the layout's rule
        row.append(" / ".join(f"{k:,} ({100 * k / n:.0f} %)" if k else "0" for k in sorted(outside)) or "—")
        row += cells
        row.append(" / ".join(f"{k:,}" for k in sorted(non_finite)) or "—")
        rows.append(row)
    partly = [n for n in counts if n in PAPER_TABLE_I and authors_outside(scene, n)]
    notes = ("As meant: the default layout (the scene's blocks hold N at the largest spacing that fits). "
             "As run: `layout=authors`, the paper programs' own start at every N (their fixed lattice, "
             "bitwise), whose rows beyond the box (from N = 20,101 in the dam break, 25,126 in the cube drop) "
             "start outside it; the blow-up detector judges "
             "those particles apart, so such an entry is a timing of that run, not an error. Non-finite: "
             "particles with a NaN or infinite position or velocity after the timed batches (our kernels "
             "give coincident particles a zero pair pressure force; the paper's programs turn the "
             "particles outside the box into NaN within two steps).")
    if partly:
        notes += (" Rows of the paper's Table I that would have timed partly-NaN runs under that layout: "
                  + ", ".join(f"{n:,}" for n in partly) + ".")
    caption = (f"#### Table I as run: the paper programs' layout beside the default ({scene}, "
               f"{preset_of(group)} preset, {neighbour} neighbour search, work-group size {wg})")
    return "\n".join([caption, "", table(header, rows), "", notes])


def errors_section(group):
    by_message = OrderedDict()
    for name, cases in group.cases.items():
        for c in cases:
            if c.errors:
                f = c.fields
                key = (f["backend"], f["mode"], c.errors[0])
                by_message.setdefault(key, []).append(f"n:{f['n']}/wg:{f['wg']}"
                                                      + (f"/{f['variant']}" if f["variant"] else ""))
                break
    if not by_message:
        return ""
    lines = ["#### Entries without a timing", ""]
    for (backend, mode, message), where in by_message.items():
        shown = ", ".join(where[:4]) + (f" and {len(where) - 4} more" if len(where) > 4 else "")
        lines.append(f"- {title(backend)}, {mode} mode ({shown}): {message}")
    return "\n".join(lines)


def noise_section(group, threshold):
    """Cases whose repetitions spread more than `threshold` (fraction of the lowest) in steps/s,
    and cases that more than one input file holds: both make a table's cell less than it seems."""
    lines = []
    for name, cases in group.cases.items():
        for c in cases:
            sp = c.spread()
            if sp and sp[0] > 0 and sp[1] > (1 + threshold) * sp[0]:
                lines.append(f"- `{name}`: {len(c.iterations)} repetitions from {sig(sp[0])} to {sig(sp[1])} "
                             f"steps/s ({(sp[1] / sp[0] - 1) * 100:.0f} % apart; the table shows the median)")
    dup = [f"- `{name}` is in {len(paths)} files ({', '.join('`' + os.path.basename(p) + '`' for p in paths)}): "
           "the table shows the median of their values" for name, paths in group.duplicates.items()]
    if not lines and not dup:
        return ""
    out = []
    if lines:
        out += [f"#### Noisy entries (repetitions more than {threshold * 100:.0f} % apart)", ""] + lines + [""]
    if dup:
        out += ["#### Entries in more than one file", ""] + dup + [""]
    return "\n".join(out).rstrip("\n")


def devices_section(group):
    lines = []
    for b in group.backends():
        d = group.devices[b]
        kind = SOFTWARE if d["software"] else "hardware"
        lines.append(f"- {title(b)}: {d['device']}; driver {d['driver']}; API {d['api_version']}; {kind}")
    for r in group.files:
        ctx = r["context"]
        reps = sorted({c.value()["repetitions"] for c in r["cases"].values() if c.value()})
        rep_text = (f"median of {reps[-1]} repetitions" if reps and reps[-1] > 1 else "one repetition")
        lines.append(f"- from `{os.path.basename(r['path'])}`: commit {ctx.get('git_commit', '?')}, "
                     f"{ctx.get('build_type', '?')} build, {ctx.get('date', '?')[:10]}, study "
                     f"{ctx.get('study', '?')}, {rep_text}")
    return "\n".join(lines)


def write_report(groups, link_prefix, plots, noise_threshold=0.2):
    out = ["<!-- Generated by scripts/report.py from "
           + ", ".join(os.path.basename(r["path"]) for g in groups for r in g.files)
           + "; regenerate rather than edit. -->", ""]
    for g in groups:
        out += [f"### {g.title()}", "", devices_section(g), ""]
        s = summary_section(g)
        if s:
            out += [s, ""]
        for scene, neighbour in studies(g):
            pts = points(g, scene, neighbour)
            wg, counts, t1 = table_one(g, scene, neighbour, pts)
            out += [t1, ""]
            as_run = as_run_table(g, scene, neighbour, wg)
            if as_run:
                out += [as_run, ""]
            f1 = figure_one(g, scene, neighbour, pts)
            if f1:
                out += [f1, ""]
            out += [time_per_step(g, scene, neighbour, wg, counts), ""]
        e = errors_section(g)
        if e:
            out += [e, ""]
        n = noise_section(g, noise_threshold)
        if n:
            out += [n, ""]
    out += ["### Plots", ""]
    for file, alt in plots:
        out += [f"![{alt}]({link_prefix}{file})", ""]
    out += ["Paper figures: " + PAPER_SOURCE + ". Table I and the Fig. 1 values (read from the figure; "
            "OpenGL, 20,000 particles) are copied into scripts/report.py.", ""]
    return "\n".join(out)


# ---------------------------------------------------------------------------------------------
# Plots

def plot_series(groups):
    """(group index, group, backend, mode) for every measured series."""
    for gi, g in enumerate(groups):
        for b in g.backends():
            for mode in modes_measured(g, b):
                yield gi, g, b, mode


def series_style(gi, backend, mode):
    return dict(color=BACKEND_COLOR.get(backend, "tab:purple"), marker=GROUP_MARKERS[gi % len(GROUP_MARKERS)],
                linestyle="-" if mode == "compute" else "--", markersize=5, linewidth=1.4)


def series_label(g, backend, mode, extra="", several=True):
    """The legend entry; the device is named here only when the plot shows several groups (with
    one, the title names it once, in full)."""
    return f"{title(backend)} {mode}{extra}" + (f" — {g.title()}" if several else "")


def device_caption(groups):
    """The device(s) for a plot's title: the one group's full name, or nothing (the legend names them)."""
    return f"\n{groups[0].title()}" if len(groups) == 1 else ""


def finish_axes(ax, title_text, log_x=False, log_y=False):
    """Title, grid, legend outside the data (right of the axes), log axes labelled at 1, 2 and 5
    of each decade so that a sweep over one or two decades still has readable ticks."""
    import matplotlib.ticker as ticker
    ax.set_title(title_text, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    for axis, on in ((ax.xaxis, log_x), (ax.yaxis, log_y)):
        if on:
            axis.set_major_locator(ticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
            axis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:,.6g}"))
            axis.set_minor_formatter(ticker.NullFormatter())
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def save(fig, path):
    outputs.save_figure(fig, path, dpi=110, bbox_inches="tight", metadata={"Software": None})


def plot_particles(plt, groups, path):
    fig, ax = plt.subplots(figsize=(8, 5.5))
    measured = []
    for gi, g, b, mode in plot_series(groups):
        for scene, neighbour in studies(g):
            pts = points(g, scene, neighbour)
            wg = particle_sweep_workgroup(pts)
            xs, ys = [], []
            for n in sorted({n for n, w in pts if w == wg}):
                v, _ = g.value(b, scene, neighbour, n, wg, mode)
                if v and v.get("steps_per_s"):
                    xs.append(n)
                    ys.append(v["steps_per_s"])
            if xs:
                measured += xs
                extra = "" if len(studies(g)) == 1 else f", {neighbour}"
                ax.plot(xs, ys, label=series_label(g, b, mode, extra + f", wg {wg}", len(groups) > 1),
                        **series_style(gi, b, mode))
    # The paper's points only over the range measured here.
    paper = [n for n in PAPER_TABLE_I if measured and min(measured) <= n <= max(measured)]
    for i, api in enumerate(("Vulkan", "OpenGL")):
        if paper:
            ax.plot(paper, [PAPER_TABLE_I[n][i] for n in paper], color="black",
                    marker="o" if i == 0 else "s", markerfacecolor="none", linestyle=":", linewidth=1,
                    label=f"paper, GTX 1070, {api} (frames/s)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("particles")
    ax.set_ylabel("steps per second (frame mode: a step and its draw)")
    finish_axes(ax, "Steps per second against particle count" + ("" if measured else " (no sweep measured)")
                + device_caption(groups), log_x=True, log_y=True)
    save(fig, path)
    plt.close(fig)


def plot_workgroups(plt, groups, path):
    fig, ax = plt.subplots(figsize=(8, 5.5))
    ys_all = list(PAPER_FIG_1.values())
    ticks = set(PAPER_FIG_1)
    for gi, g, b, mode in plot_series(groups):
        for scene, neighbour in studies(g):
            pts = points(g, scene, neighbour)
            for n in workgroup_sweep_counts(pts):
                xs, ys = [], []
                for w in sorted({w for m, w in pts if m == n}):
                    v, _ = g.value(b, scene, neighbour, n, w, mode)
                    if v and v.get("steps_per_s"):
                        xs.append(w)
                        ys.append(v["steps_per_s"])
                if len(xs) >= 2:  # a single size is no sweep (frame mode at wg 128 only, say)
                    ys_all += ys
                    ticks.update(xs)
                    ax.plot(xs, ys, label=series_label(g, b, mode, f", N {n:,}", len(groups) > 1),
                            **series_style(gi, b, mode))
    ax.plot(list(PAPER_FIG_1), list(PAPER_FIG_1.values()), color="black", marker="s", markerfacecolor="none",
            linestyle=":", linewidth=1, label=f"paper, GTX 1070, OpenGL, N {PAPER_FIG_1_PARTICLES:,} (frames/s)")
    ax.set_xscale("log", base=2)
    ax.set_xticks(sorted(ticks))
    ax.set_xticklabels([str(t) for t in sorted(ticks)])
    ax.minorticks_off()
    log_y = max(ys_all) / max(min(ys_all), 1e-12) > 30  # devices orders of magnitude apart
    if log_y:
        ax.set_yscale("log")
    ax.set_xlabel("work-group size")
    ax.set_ylabel("steps per second (frame mode: a step and its draw)")
    finish_axes(ax, "Steps per second against work-group size (Fig. 1)" + device_caption(groups), log_y=log_y)
    save(fig, path)
    plt.close(fig)


def plot_cpu_overhead(plt, groups, path):
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for gi, g, b, mode in plot_series(groups):
        for scene, neighbour in studies(g):
            pts = points(g, scene, neighbour)
            wg = particle_sweep_workgroup(pts)
            xs, ys = [], []
            for n in sorted({n for n, w in pts if w == wg}):
                v, _ = g.value(b, scene, neighbour, n, wg, mode)
                if v and v.get("cpu_us_per_step") is not None:
                    xs.append(n)
                    ys.append(max(v["cpu_us_per_step"], 1e-3))
            if xs:
                ax.plot(xs, ys, label=series_label(g, b, mode, "", len(groups) > 1), **series_style(gi, b, mode))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("particles")
    ax.set_ylabel("host CPU µs per step (recording and submission)")
    finish_axes(ax, "CPU overhead per step by backend" + device_caption(groups), log_x=True, log_y=True)
    save(fig, path)
    plt.close(fig)


def write_text(path, text):
    outputs.write_text(path, text)


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", nargs="+", help="sph-bench result files (Google Benchmark JSON)")
    parser.add_argument("--out", required=True, help="output folder (created if missing)")
    parser.add_argument("--link-prefix", default="",
                        help="prefix of the image links in report.md, e.g. results/ when README includes it")
    parser.add_argument("--noise-threshold", type=float, default=0.2,
                        help="flag entries whose repetitions' steps/s spread more than this fraction (default 0.2)")
    args = parser.parse_args(argv)
    if not args.noise_threshold >= 0:
        print("report.py: error: --noise-threshold must be a number >= 0", file=sys.stderr)
        return 1
    try:
        results = [load_results(p) for p in args.results]
    except ReportError as e:
        print(f"report.py: error: {e}", file=sys.stderr)
        return 1
    plt = needs.pyplot(__file__)  # before anything is written
    try:
        outputs.prepare_folder(args.out)
    except outputs.OutputError as e:
        print(f"report.py: error: {e}", file=sys.stderr)
        return 1
    groups = group_results(results)
    plots = [("particles.png", "steps per second against particle count"),
             ("workgroup.png", "steps per second against work-group size"),
             ("cpu_overhead.png", "CPU overhead per step by backend")]
    plot_particles(plt, groups, os.path.join(args.out, plots[0][0]))
    plot_workgroups(plt, groups, os.path.join(args.out, plots[1][0]))
    plot_cpu_overhead(plt, groups, os.path.join(args.out, plots[2][0]))
    write_text(os.path.join(args.out, "report.md"), write_report(groups, args.link_prefix, plots, args.noise_threshold))
    print(f"report.py: wrote report.md and {len(plots)} plots to {args.out}", file=sys.stderr)
    # Results measured with --profile passes also get the per-pass tables and stacked bars.
    if any(k.startswith("pass_ms/") for r in results for c in r["cases"].values() for b in c.iterations for k in b):
        import pass_report
        return pass_report.main(list(args.results) + ["--out", args.out, "--link-prefix", args.link_prefix])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
