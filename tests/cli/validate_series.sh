#!/usr/bin/env bash
# validate_series.sh SPH PYTHON: `sph validate dam-break --series DIR` keeps every sampled state of
# each run in DIR/<variant>_n<N>/ as ParaView reads it (CSV, .vtp, particles.pvd), and those are
# the states the study measured: the collection's times are the study's sample times (T = t
# sqrt(2 g / a)), and the 99.5th-percentile front recomputed from each CSV is the front the study
# wrote. `sph validate wall-pressure --series DIR --series-every 0.1` keeps states at least 0.1 T
# apart, the first at T = 0.
set -u
sph=$1 python=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$sph" validate dam-break --backend cpu -n 300 --t-end 0.4 --t-sample 0.1 --no-energy-budget \
  --variant "a:viscosity=0.02" --variant "b" --series "$dir/db" --out "$dir/out" >"$dir/log" 2>&1 \
  || { cat "$dir/log"; echo "FAIL: sph validate dam-break exited $?"; exit 1; }
"$sph" validate wall-pressure --backend cpu --resolutions 8 --t-end 0.35 --variant s --series "$dir/wp" \
  --series-every 0.1 --out "$dir/out" >"$dir/log" 2>&1 || { cat "$dir/log"; echo "FAIL: sph validate wall-pressure exited $?"; exit 1; }
exec "$python" - "$dir" <<'PY'
import csv, json, math, os, sys
import xml.etree.ElementTree as ET
d = sys.argv[1]
def collection(folder):
    sets = ET.parse(os.path.join(folder, "particles.pvd")).getroot().find("Collection").findall("DataSet")
    return [(float(s.get("timestep")), s.get("file")) for s in sets]
def rows(path):
    with open(path) as f:
        r = list(csv.reader(f))
    return r[0], [[float(x) for x in row] for row in r[1:]]
study = json.load(open(os.path.join(d, "out", "dam_break.json")))
assert sorted(os.listdir(os.path.join(d, "db"))) == ["a_n300", "b_n300"], os.listdir(os.path.join(d, "db"))
for run in study["runs"]:
    folder = os.path.join(d, "db", f"{run['variant']}_n{run['particles']}")
    cfg = run["config"]
    t_scale = math.sqrt(2 * math.hypot(*cfg["gravity"]) / run["a"])
    kept = collection(folder)
    assert len(kept) == len(run["curve"]) == 5, (len(kept), len(run["curve"]))
    xmin = cfg["box"]["min"][0]
    for (t, vtp), sample in zip(kept, run["curve"]):
        assert abs(t * t_scale - sample[0]) <= 1e-9 + 1e-6 * sample[0], (t * t_scale, sample[0])
        header, data = rows(os.path.join(folder, vtp[:-4] + ".csv"))
        assert len(data) == run["particles"], len(data)
        x = sorted(r[header.index("x")] - xmin for r in data)
        front = x[math.floor(0.995 * (len(x) - 1))] / run["a"]
        assert abs(front - sample[2]) <= 1e-6 * max(1.0, abs(sample[2])), (front, sample[2])
wp = json.load(open(os.path.join(d, "out", "wall_pressure.json")))
run = wp["runs"][0]
t_scale = math.sqrt(math.hypot(*run["config"]["gravity"]) / run["H"])
times = [t * t_scale for t, _ in collection(os.path.join(d, "wp", "s_r8"))]
assert times[0] == 0.0 and len(times) >= 3, times
assert all(b - a >= 0.1 - 1e-9 for a, b in zip(times, times[1:])), times
print("validate series: OK")
PY
