#!/usr/bin/env bash
# series.sh SPH: `sph run --series DIR --dump-every K` writes the state at step 0, every K steps
# and the last, each as CSV and VTK XML PolyData, and a ParaView collection listing them in step
# order at time step x dt. Checked against the run's own --dump of the final state and its --json
# (dt), with Python's XML parser for the structure ParaView reads.
set -u
sph=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$sph" run --backend cpu --scene dam_break -n 300 --steps 25 --series "$dir/series" --dump-every 10 \
  --dump "$dir/final.csv" --json "$dir/run.json" >/dev/null || { echo "FAIL: sph run exited $?"; exit 1; }
exec python3 - "$dir" <<'PY'
import csv, json, os, sys
import xml.etree.ElementTree as ET
d = sys.argv[1]
series = os.path.join(d, "series")
steps = [0, 10, 20, 25]
names = [f"particles_{s:09d}" for s in steps]
want = sorted([n + ".csv" for n in names] + [n + ".vtp" for n in names] + ["particles.pvd"])
got = sorted(os.listdir(series))
assert got == want, f"files {got}, expected {want}"
dt = json.load(open(os.path.join(d, "run.json")))["config"]["dt"]
sets = ET.parse(os.path.join(series, "particles.pvd")).getroot().find("Collection").findall("DataSet")
assert [s.get("file") for s in sets] == [n + ".vtp" for n in names], [s.get("file") for s in sets]
for s, step in zip(sets, steps):
    assert abs(float(s.get("timestep")) - step * dt) <= 1e-9 * max(1.0, step * dt), (s.get("timestep"), step, dt)
def rows(path):
    with open(path) as f:
        return [[float(x) for x in r] for r in list(csv.reader(f))[1:]]
final = rows(os.path.join(d, "final.csv"))
assert rows(os.path.join(series, names[-1] + ".csv")) == final, "the last series CSV is not the final state"
assert rows(os.path.join(series, names[0] + ".csv")) != final, "step 0 equals the final state"
for n in names:
    piece = ET.parse(os.path.join(series, n + ".vtp")).getroot().find("PolyData").find("Piece")
    count = int(piece.get("NumberOfPoints"))
    assert count == 300 and int(piece.get("NumberOfVerts")) == 300, n
    pts = [float(x) for x in piece.find("Points").find("DataArray").text.split()]
    assert len(pts) == 3 * count, n
    arrays = {a.get("Name"): [float(x) for x in a.text.split()] for a in piece.find("PointData").findall("DataArray")}
    assert sorted(arrays) == ["density", "pressure", "velocity"], sorted(arrays)
    assert len(arrays["velocity"]) == 3 * count and len(arrays["density"]) == count, n
    offsets = [int(x) for x in piece.find("Verts").findall("DataArray")[1].text.split()]
    assert offsets == list(range(1, count + 1)), n
    if n == names[-1]:  # the VTP's positions are the CSV's (x, y; z = 0 in 2D), to 9 digits
        for i, r in enumerate(final):
            assert abs(pts[3 * i] - r[0]) <= 1e-8 * max(1, abs(r[0])) and abs(pts[3 * i + 1] - r[1]) <= 1e-8 * max(1, abs(r[1])), i
print("OK: 4 states, the collection in step order, the last one the final state")
PY
