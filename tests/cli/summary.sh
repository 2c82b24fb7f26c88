#!/usr/bin/env bash
# summary.sh SPH_BENCH: the closing summary of a sweep against the sweep's own JSON, recomputed
# here: per backend pair, the geometric mean of the steps/s ratio (medians over repetitions) over
# the entries both measured, printed to 3 significant digits; the best entry per backend by
# particle updates/s; every entry's label names its clock (gpu_timestamp or wall, consistent with
# its timing: source); and the mixed-clock warning exactly when a pair's clocks differ.
set -u
bench=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
"$bench" --backends vulkan,opengl,cpu --sweep particles -n 300,600 --mode compute --batch-ms 2 \
  --benchmark_min_time=0.01 --benchmark_repetitions=2 --benchmark_out="$tmp/out.json" >"$tmp/table" 2>"$tmp/err" ||
  { echo "sph-bench exited $?"; cat "$tmp/err"; exit 1; }
grep "summary" "$tmp/err"
python3 - "$tmp/out.json" "$tmp/err" <<'PY'
import json, math, re, statistics, sys
doc = json.load(open(sys.argv[1]))
printed = [l.strip() for l in open(sys.argv[2]) if "summary: " in l]
runs = {}
for b in doc["benchmarks"]:
    if b.get("run_type") != "iteration" or b.get("error_occurred"):
        continue
    runs.setdefault(b["name"], []).append(b)
entries, clocks = {}, {}
fail = []
for name, rs in runs.items():
    backend, config = name.split("/", 1)
    tokens = dict(t.partition(":")[::2] for t in rs[0]["label"].split())
    want = "gpu_timestamp" if tokens.get("timing") == "gpu_timestamps" else "wall"
    if tokens.get("clock") != want:
        fail.append(f"{name}: label '{rs[0]['label']}' has no clock:{want}")
    entries.setdefault(backend, {})[config] = (statistics.median(r["steps_per_s"] for r in rs),
                                               statistics.median(r["particle_updates_per_s"] for r in rs))
    clocks.setdefault(backend, {})[config] = tokens.get("clock")
order = doc["context"]["backends"].split(",")  # the summary's pair order
for i, a in enumerate(order):
    for b in order[i + 1:]:
        common = sorted(set(entries.get(a, {})) & set(entries.get(b, {})))
        if not common:
            continue
        g = math.exp(sum(math.log(entries[a][c][0] / entries[b][c][0]) for c in common) / len(common))
        head = f"summary: {a}/{b} steps/s ratio, geometric mean over {len(common)} matching entries: "
        line = [l for l in printed if head in l]
        if not line:
            fail.append(f"no line '{head}'")
            continue
        value = float(re.search(re.escape(head) + r"([0-9.e+-]+)x", line[0]).group(1))
        if abs(value - g) > 0.006 * g:
            fail.append(f"{a}/{b}: printed {value}, the JSON gives {g:.4g}")
        mixed = sum(clocks[a][c] != clocks[b][c] for c in common)
        warned = any(f"warning: {mixed} of these {len(common)} ratios compare different clocks ({a} " in l for l in printed)
        if mixed and not warned:
            fail.append(f"{a}/{b}: {mixed} mixed-clock ratios, no warning")
        if not mixed and any(f"different clocks ({a} timed" in l and f", {b} by" in l for l in printed):
            fail.append(f"{a}/{b}: warned although the clocks agree")
for backend, es in entries.items():
    best = max(es, key=lambda c: es[c][1])
    if not any(l.startswith(f"sph-bench: summary: best {backend} (most particle updates/s): {best}, ") for l in printed):
        fail.append(f"best {backend} should be {best}")
if len(entries) < 2:
    fail.append(f"fewer than two backends measured: {sorted(entries)}")
for f in fail:
    print("FAIL:", f)
sys.exit(1 if fail else 0)
PY
