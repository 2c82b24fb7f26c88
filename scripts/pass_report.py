#!/usr/bin/env python3
"""Per-pass tables and stacked bars from sph-bench results measured with --profile passes.

usage: scripts/pass_report.py RESULTS.json [RESULTS.json ...] --out DIR [--link-prefix P]

Writes into DIR:
  passes.md   per configuration (scene, neighbour mode, N, work-group size, mode): the device time
              per step of every pass on every backend and variant (ms, from the pass_ms/<pass>
              counters), the gap (barriers, idle, timestamps), the profiled and the unprofiled
              step, and each column's ratio to the Vulkan baseline; then one summary row per
              configuration: OpenGL/Vulkan and every variant against its own API's baseline.
              Where the results carry them, a row gives each entry's fastest and slowest timed
              batch (ms a step): a device that changed speed during the entry shows there.
  passes.png  the same as stacked bars, one panel per configuration, one bar per backend and
              variant (needs matplotlib; without it the tables are still written).

A variant is the /key:value suffix of an entry's name (sph-bench --variant). Values are medians
over repetitions; entries with an error are listed, never timed. Devices whose timer cannot time
passes (llvmpipe's GL timer) have no pass counters: their column shows the unprofiled step only.
"""

import argparse
import json
import os
import statistics
import sys
import tempfile
from collections import OrderedDict

BASE_FIELDS = ("n", "wg", "mode")


class ReportError(Exception):
    """A results file that cannot be used: one line for the user."""


def parse_name(name):
    """backend/scene/neighbour/n:N/wg:W/mode:M[/key:value...] -> dict, or None for a name of
    another form. The /key:value parts name a --variant ("variant": "key:value/...", "" for the
    baseline)."""
    parts = name.split("/")
    if parts and parts[-1] == "manual_time":  # Google Benchmark's suffix, if another tool kept it
        parts = parts[:-1]
    if len(parts) < 6 or any(not k or not v for k, _, v in (p.partition(":") for p in parts[6:])):
        return None
    fields = {"backend": parts[0], "scene": parts[1], "neighbour": parts[2], "variant": "/".join(parts[6:])}
    for part, key in zip(parts[3:], BASE_FIELDS):
        k, sep, v = part.partition(":")
        if k != key or not sep or not v:
            return None
        fields[key] = v
    try:
        fields["n"] = int(fields["n"])
        fields["wg"] = int(fields["wg"])
    except ValueError:
        return None
    return fields


def load(path):
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except OSError as e:
        raise ReportError(f"cannot read '{path}': {e.strerror}")
    except json.JSONDecodeError as e:
        raise ReportError(f"'{path}' is not JSON ({e.msg} at line {e.lineno})")
    if not isinstance(doc, dict) or not isinstance(doc.get("benchmarks"), list):
        raise ReportError(f"'{path}' is not a Google Benchmark JSON file (no \"benchmarks\" list)")
    return doc


class Entry:
    """One backend/variant of one configuration: its repetitions' counters."""

    def __init__(self, fields):
        self.fields = fields
        self.runs = []
        self.errors = []
        self.label = ""

    def median(self, counter):
        values = [r[counter] for r in self.runs if isinstance(r.get(counter), (int, float))]
        return statistics.median(values) if values else None

    def batch_extremes(self):
        """The fastest and the slowest timed batch over the entry's runs (ms a step), or None for
        results written before sph-bench reported them."""
        lo = [r["batch_ms_per_step_min"] for r in self.runs if isinstance(r.get("batch_ms_per_step_min"), (int, float))]
        hi = [r["batch_ms_per_step_max"] for r in self.runs if isinstance(r.get("batch_ms_per_step_max"), (int, float))]
        return (min(lo), max(hi)) if lo and hi else None

    def host_sum(self, *parts):
        """The sum of the medians of sph-bench's host_s/<part> counters (seconds), or None for
        results written before sph-bench reported them."""
        values = [self.median(f"host_s/{p}") for p in parts]
        return sum(values) if all(v is not None for v in values) else None

    def passes(self):
        names = []
        for r in self.runs:
            for k in r:
                if k.startswith("pass_ms/") and k[len("pass_ms/"):] not in names:
                    names.append(k[len("pass_ms/"):])
        return names


def collect(docs):
    """configuration key -> OrderedDict((backend, variant) -> Entry), devices by backend."""
    configs = OrderedDict()
    devices = OrderedDict()
    for doc in docs:
        context = doc.get("context", {})
        for b in doc["benchmarks"]:
            name = b.get("run_name", b.get("name", ""))
            f = parse_name(name)
            if f is None or b.get("run_type") == "aggregate":
                continue
            key = (f["scene"], f["neighbour"], f["n"], f["wg"], f["mode"])
            column = (f["backend"], f["variant"])
            entry = configs.setdefault(key, OrderedDict()).setdefault(column, Entry(f))
            if b.get("label"):
                entry.label = b["label"]
            if b.get("error_occurred"):
                entry.errors.append(b.get("error_message", "error"))
            else:
                entry.runs.append(b)
            backend = f["backend"]
            if backend not in devices:
                devices[backend] = (context.get(f"{backend}.device", "?"), context.get(f"{backend}.driver", "?"),
                                    context.get(f"{backend}.software", "false") == "true")
    return configs, devices


def column_title(column):
    backend, variant = column
    # key:value/key:value in names, key=value,key=value in titles (as --variant is written)
    return backend if not variant else f"{backend} {variant.replace(':', '=').replace('/', ',')}"


def fmt(v, digits=4):
    if v is None:
        return "-"
    if v == 0:
        return "0"
    return f"{v:.{digits}g}"


def ordered_columns(entries):
    """Baselines first (Vulkan, OpenGL, others), then each API's variants in their order."""
    rank = {"vulkan": 0, "opengl": 1, "cpu": 2}
    cols = list(entries)
    return sorted(cols, key=lambda c: (c[1] != "", rank.get(c[0], 3), cols.index(c)))


def config_title(key):
    scene, neighbour, n, wg, mode = key
    return f"{scene}, {neighbour}, N = {n:,}, wg {wg}, {mode}"


def tables(configs, devices):
    lines = ["# Device time per pass", ""]
    lines.append("Milliseconds per step from `sph-bench --profile passes` (a device timestamp before and "
                 "after every pass, measured after the timed batches). *gap*: the span minus the passes "
                 "(barriers, the device waiting for the host, the timestamps). *step*: the unprofiled "
                 "timing (gpu_ms_per_step). Ratios are to the Vulkan baseline of the same configuration.")
    lines.append("")
    for backend, (device, driver, software) in devices.items():
        lines.append(f"- {backend}: {device} ({driver}){' (software driver: CPU numbers)' if software else ''}")
    lines.append("")
    summary = []
    for key, entries in configs.items():
        cols = ordered_columns(entries)
        lines.append(f"## {config_title(key)}")
        lines.append("")
        lines.append("| pass | " + " | ".join(column_title(c) for c in cols) + " |")
        lines.append("| --- |" + " --- |" * len(cols))
        names = []
        for c in cols:
            for p in entries[c].passes():
                if p not in names:
                    names.append(p)
        for p in names:
            lines.append(f"| {p} | " + " | ".join(fmt(entries[c].median(f"pass_ms/{p}")) for c in cols) + " |")
        lines.append("| gap | " + " | ".join(fmt(entries[c].median("gap_ms")) for c in cols) + " |")
        lines.append("| step, profiled | " + " | ".join(fmt(entries[c].median("profiled_ms_per_step")) for c in cols) + " |")
        lines.append("| **step** | " + " | ".join(fmt(entries[c].median("gpu_ms_per_step")) for c in cols) + " |")
        extremes = [entries[c].batch_extremes() for c in cols]
        if any(extremes):
            lines.append("| timed batches, fastest / slowest | " + " | ".join(
                f"{fmt(e[0])} / {fmt(e[1])}" if e else "-" for e in extremes) + " |")
        # Where an entry's wall time went besides the device (sph-bench's host_s/ counters): the
        # scene build with the load, and the blow-up detector's two checks with the read-back.
        host = [(entries[c].host_sum("scene", "load"), entries[c].host_sum("first_check", "read_back", "check"))
                for c in cols]
        if any(h[0] is not None for h in host):
            lines.append("| host s: scene + load / checks | " + " | ".join(
                f"{fmt(a, 3)} / {fmt(b, 3)}" if a is not None else "-" for a, b in host) + " |")
        # The device memory of the entry's buffers (sph-bench's buffer_mib): a streaming pass's rate
        # can follow how much is allocated.
        mib = [entries[c].median("buffer_mib") for c in cols]
        if any(v is not None for v in mib):
            lines.append("| buffers, MiB | " + " | ".join(fmt(v, 4) for v in mib) + " |")
        vk = entries.get(("vulkan", ""))
        vk_ms = vk.median("gpu_ms_per_step") if vk else None
        lines.append("| / Vulkan | " + " | ".join(
            fmt(entries[c].median("gpu_ms_per_step") / vk_ms, 3) if vk_ms and entries[c].median("gpu_ms_per_step") else "-"
            for c in cols) + " |")
        errors = [(c, e.errors[0]) for c, e in entries.items() if e.errors]
        for c, message in errors:
            lines.append("")
            lines.append(f"- {column_title(c)}: no timing ({message})")
        lines.append("")
        # Summary: each API's baseline, and each variant against its own API's baseline.
        row = {"config": config_title(key)}
        gl = entries.get(("opengl", ""))
        gl_ms = gl.median("gpu_ms_per_step") if gl else None
        row["vk"] = vk_ms
        row["gl"] = gl_ms
        row["variants"] = []
        for c in cols:
            if not c[1]:
                continue
            base = entries.get((c[0], ""))
            base_ms = base.median("gpu_ms_per_step") if base else None
            v_ms = entries[c].median("gpu_ms_per_step")
            row["variants"].append((column_title(c), v_ms / base_ms if v_ms and base_ms else None,
                                    v_ms / vk_ms if v_ms and vk_ms else None))
        summary.append(row)
    lines.append("## Summary")
    lines.append("")
    lines.append("| configuration | Vulkan ms | OpenGL ms | OpenGL / Vulkan | variants: time / own baseline (/ Vulkan) |")
    lines.append("| --- | --- | --- | --- | --- |")
    for r in summary:
        ratio = r["gl"] / r["vk"] if r["gl"] and r["vk"] else None
        variants = "; ".join(f"{name} {fmt(own, 3)} ({fmt(vk, 3)})" for name, own, vk in r["variants"])
        lines.append(f"| {r['config']} | {fmt(r['vk'])} | {fmt(r['gl'])} | {fmt(ratio, 3)} | {variants or '-'} |")
    lines.append("")
    return "\n".join(lines)


def plot(plt, configs, path):
    keys = list(configs)
    fig, axes = plt.subplots(len(keys), 1, figsize=(11, 1.2 + 0.42 * sum(len(configs[k]) for k in keys) + 0.6 * len(keys)),
                             squeeze=False)
    palette = plt.get_cmap("tab20").colors
    colors = {}
    for ax, key in zip(axes[:, 0], keys):
        entries = configs[key]
        cols = [c for c in ordered_columns(entries) if entries[c].runs]
        for y, c in enumerate(cols):
            e = entries[c]
            left = 0.0
            for p in e.passes() + ["gap"]:
                v = e.median("gap_ms" if p == "gap" else f"pass_ms/{p}")
                if v is None:
                    continue
                color = colors.setdefault(p, "0.8" if p == "gap" else palette[len(colors) % len(palette)])
                ax.barh(y, max(v, 0.0), left=left, color=color, edgecolor="white", linewidth=0.4,
                        label=p if p not in ax.get_legend_handles_labels()[1] else None)
                left += max(v, 0.0)
            step = e.median("gpu_ms_per_step")
            if step is not None:
                ax.plot([step], [y], marker="|", color="black", markersize=14)
        ax.set_yticks(range(len(cols)))
        ax.set_yticklabels([column_title(c) for c in cols], fontsize=8)
        ax.invert_yaxis()
        ax.set_title(config_title(key), fontsize=9, loc="left")
        ax.set_xlabel("device time per step (ms); | = unprofiled step", fontsize=8)
        ax.tick_params(axis="x", labelsize=8)
    handles = {}
    for ax in axes[:, 0]:
        for h, l in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(l, h)
    fig.legend(handles.values(), handles.keys(), loc="upper center", ncol=min(6, len(handles)), fontsize=8,
               frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.5 / fig.get_size_inches()[1]))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_text(path, text):
    """Atomic replace, with the permissions a plain open() would give (mkstemp makes 0600)."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".pass_report.")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def pyplot():
    """matplotlib's pyplot on the Agg backend, or None (with a line saying how to get it)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print(f"pass_report.py: no matplotlib for {sys.executable}: passes.png skipped (Debian: apt install "
              "python3-matplotlib, then /usr/bin/python3 scripts/pass_report.py)", file=sys.stderr)
        return None
    return plt


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+", help="sph-bench results files (Google Benchmark JSON)")
    parser.add_argument("--out", required=True, help="output folder (created if missing)")
    parser.add_argument("--link-prefix", default="", help="prefix of the plot's link in passes.md")
    args = parser.parse_args(argv)
    try:
        docs = [load(p) for p in args.results]
    except ReportError as e:
        print(f"pass_report.py: {e}", file=sys.stderr)
        return 2
    configs, devices = collect(docs)
    configs = OrderedDict((k, v) for k, v in configs.items()
                          if any(e.passes() or e.median("gpu_ms_per_step") for e in v.values()))
    if not configs:
        print("pass_report.py: no sph-bench entries in these files", file=sys.stderr)
        return 2
    profiled = any(e.passes() for v in configs.values() for e in v.values())
    if not profiled:
        print("pass_report.py: warning: no entry has per-pass counters (run sph-bench with --profile passes): "
              "passes.md has the steps only, and there is no plot", file=sys.stderr)
    os.makedirs(args.out, exist_ok=True)
    text = tables(configs, devices)
    plt = pyplot() if profiled else None
    if plt is not None:
        plot(plt, configs, os.path.join(args.out, "passes.png"))
        text += f"\n![device time per pass]({args.link_prefix}passes.png)\n"
    write_text(os.path.join(args.out, "passes.md"), text)
    print(f"pass_report.py: wrote {os.path.join(args.out, 'passes.md')}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
