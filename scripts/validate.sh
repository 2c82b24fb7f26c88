#!/usr/bin/env bash
# The validation studies (`sph validate`) at one of two sizes, then the plots.
#
#   scripts/validate.sh [--profile small|gpu] [--out DIR] [--sph PATH] [STUDY ...]
#
# STUDY: dam-break wall-pressure hydrostatic stability stress long-run agreement cost (default:
# all, in this order). Each study writes its JSON into DIR (long-run into DIR/long_run); a study that fails or
# runs past its time limit is reported and the others still run; the exit code is 1 if any
# failed (DIR/validate_summary.txt lists each study's exit code and seconds).
# small: about an hour on two loaded CPU cores with Mesa's software drivers (CPU numbers).
# gpu:   the full sizes for one GPU (an H100: about 5.5 minutes in all, each study under a
#        time limit, 580 s together; the CPU reference of `agreement` and `cost` runs on the
#        host's cores). The cost study sweeps brute_tiled and grid there; the default (the
#        preset's brute at CFL 0.25, same sums as brute_tiled) is run once more and marked.
# The plots need Debian's python3 with matplotlib; where it is missing (a GPU machine without
# it) the JSON is kept and `/usr/bin/python3 scripts/validate_plots.py DIR` draws it elsewhere.
set -uo pipefail
profile=small
out=out/validate
sph=build-release/cli/sph
studies=()
while [ $# -gt 0 ]; do
  case $1 in
    --profile) profile=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --sph) sph=$2; shift 2 ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    agreement|dam-break|wall-pressure|hydrostatic|cost|stability|stress|long-run) studies+=("$1"); shift ;;
    *) echo "validate.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ ${#studies[@]} -gt 0 ] || studies=(dam-break wall-pressure hydrostatic stability stress long-run agreement cost)
[ -x "$sph" ] || { echo "validate.sh: no sph at '$sph' (build first, or --sph PATH)" >&2; exit 1; }
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp/xdg-$(id -u)}
mkdir -p -m700 "$XDG_RUNTIME_DIR" 2>/dev/null || true

# Sizes. limit_*: seconds a study may run before it is stopped (0: no limit).
case $profile in
  small)
    gpu=vulkan,opengl; one=cpu; cost_backends=cpu,vulkan; long_backends=cpu,vulkan,opengl
    agree_n=500; agree_modes=brute; dam_n=400,1250,5000; dam_budget=(); hydro_n=800,1000
    wall_backend=vulkan; wall_res=20,40
    cost_n=400,800; cost_default=800; cost_cfl=0.05,0.1,0.25,0.5,1,2; cost_modes=grid
    map_n=400; map_checks=50; long_steps=5000; long_n=2000
    limit_dam=0; limit_wall=0; limit_hydro=0; limit_map=0; limit_stress=0; limit_long=0; limit_agree=0; limit_cost=0 ;;
  gpu)
    # Sized from H100 step times (results/h100/neighbour_paper_2d.json, paper preset: grid
    # 0.1-0.15 ms a step at 5000-60000 particles, brute_tiled 0.38 ms at 5000, brute 1.1 ms at
    # 5000; the physical 3D dam break on the grid 0.23 ms at 100000, grid_3d_small.json) and the
    # software run's step counts; the CPU reference ~2.6 us per particle and step
    # on one core (2D), about six times that in 3D. A grid step costs about the same from 5000 to
    # 60000 particles there, so the step counts decide: the hydrostatic settling time grows as
    # 1/h and its steps as 1/h^2 (71000 steps at 2D N = 10000, four e-foldings of 10 s). Expected:
    # dam break ~30 s, hydrostatic ~30 s, stability ~35 s, stress ~20 s, long run ~30 s,
    # agreement ~45 s, cost ~120 s: about 5.5 minutes. The limits add up to 580 s (cost: 200 s,
    # since it ran into 140 s twice on the H100).
    gpu=vulkan,opengl; one=vulkan; cost_backends=vulkan,opengl; long_backends=vulkan,opengl
    # dam-break and wall-pressure (convergence to N = 320000 and H/dx = 320): a grid step of the
    # 2D physical preset takes about 0.15 ms at 20000-80000 particles on the H100 and some
    # 0.3-0.4 ms at 2-3e5 (more with delta-SPH's two density passes); 44000 steps at 320000 for
    # T = 3.5, 72000 at H/dx = 320 for T = 7.3: some 20-30 s a run there. The energy budget's
    # rates (CPU work per sample) are left out at these sizes, the front sampled every 0.1 T.
    agree_n=5000; agree_modes=brute_tiled,grid; dam_n=1250,5000,20000,80000,320000; dam_budget=(--no-energy-budget --t-sample 0.1)
    hydro_n=10000,100000; wall_backend=vulkan; wall_res=40,80,160,320
    cost_n=2500,5000; cost_default=5000; cost_cfl=0.05,0.1,0.25,0.5,1,2; cost_modes=brute_tiled,grid
    map_n=20000; map_checks=50; long_steps=100000; long_n=20000
    limit_dam=240; limit_wall=240; limit_hydro=80; limit_map=60; limit_stress=40; limit_long=50; limit_agree=80; limit_cost=200 ;;
  *) echo "validate.sh: unknown profile '$profile' (small or gpu)" >&2; exit 2 ;;
esac
mkdir -p "$out" || { echo "validate.sh: cannot create '$out'" >&2; exit 1; }
summary="$out/validate_summary.txt"
: > "$summary.tmp"
failed=()

# run_study NAME LIMIT COMMAND...: runs it (under `timeout` when LIMIT > 0), records the result.
run_study() {
  local name=$1 limit=$2; shift 2
  echo "validate.sh: $name ($profile) starts" >&2
  local start=$SECONDS rc=0
  if [ "$limit" -gt 0 ]; then
    timeout --kill-after=10 "$limit" "$@" || rc=$?
  else
    "$@" || rc=$?
  fi
  local took=$((SECONDS - start)) note=""
  if [ $rc -eq 124 ] || [ $rc -eq 137 ]; then note=" (stopped at its limit of ${limit} s: no result, except cost.json, dam_break.json and wall_pressure.json, which keep their runs so far with \"complete\": false)"; fi
  echo "$name rc=$rc seconds=$took$note" >> "$summary.tmp"
  echo "validate.sh: $name finished, exit code $rc, ${took} s$note" >&2
  [ $rc -eq 0 ] || failed+=("$name")
}

# Configurations compared (each named explicitly: the first is the physical preset's default):
# the wall models, and the continuity density with delta-SPH (delta 0.1) under both mirror walls;
# in the small profile also the clamped walls with the paper's force, and delta-SPH against the
# summation density without viscosity (the energy bound: delta-SPH keeps the energy within 1 %
# of its start to T = 3.5, the summation density does not).
walls=(--variant "mirror_no_slip:wall_model=mirror_no_slip" --variant "mirror_free_slip:wall_model=mirror_free_slip"
       --variant "delta_no_slip:delta=0.1;wall_model=mirror_no_slip"
       --variant "delta_free_slip:delta=0.1;wall_model=mirror_free_slip")
[ "$profile" = small ] && walls+=(--variant "clamp_paper_form:wall_model=clamp_all;pressure_form=paper_mean;pressure_kernel=spiky"
       --variant "delta_inviscid:delta=0.1;viscosity=0" --variant "summation_inviscid:viscosity=0")
# The wall-pressure study: with and without delta-SPH under both mirror wall models.
wall_variants=(--variant "summation_no_slip:wall_model=mirror_no_slip" --variant "delta_no_slip:delta=0.1;wall_model=mirror_no_slip"
               --variant "summation_free_slip:wall_model=mirror_free_slip"
               --variant "delta_free_slip:delta=0.1;wall_model=mirror_free_slip")
stress_cases=coincident_pair,coincident_pair_paper,coincident_cluster,coincident_cluster_paper,walls_and_corners
stress_cases+=,walls_and_corners_paper,dense_overlap,dense_overlap_paper,zero_gravity,zero_gravity_paper
stress_cases+=,high_viscosity,high_viscosity_fixed_dt,high_viscosity_paper
for s in "${studies[@]}"; do
  case $s in
    dam-break) run_study dam-break $limit_dam "$sph" validate dam-break --backend $one -n $dam_n \
                 --set neighbor=grid "${walls[@]}" ${dam_budget[@]+"${dam_budget[@]}"} --out "$out" ;;
    wall-pressure) run_study wall-pressure $limit_wall "$sph" validate wall-pressure --backend $wall_backend \
                     --resolutions $wall_res --set neighbor=grid "${wall_variants[@]}" --out "$out" ;;
    hydrostatic) run_study hydrostatic $limit_hydro "$sph" validate hydrostatic --backend $one \
                   --scenes hydrostatic,hydrostatic_3d -n $hydro_n --settle-alpha 1 --set neighbor=grid --out "$out" ;;
    stability) run_study stability $limit_map "$sph" validate stability --backend $one -n $map_n \
                 --checks $map_checks --set neighbor=grid --out "$out" ;;
    stress) run_study stress $limit_stress "$sph" validate stress --backend cpu,$gpu --cases $stress_cases --out "$out" ;;
    long-run) mkdir -p "$out/long_run"
              run_study long-run $limit_long "$sph" validate stress --backend $long_backends --cases long_run_paper \
                --long-steps $long_steps --long-particles $long_n --out "$out/long_run" ;;
    agreement) run_study agreement $limit_agree "$sph" validate agreement --backend "$gpu" -n $agree_n \
                 --steps 1,10,100,1000 --neighbour $agree_modes --out "$out" ;;
    cost) run_study cost $limit_cost "$sph" validate cost --backend $cost_backends --neighbour $cost_modes \
            -n $cost_n --cfl $cost_cfl --default-particles $cost_default --out "$out" ;;
  esac
done

if /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
  run_study plots 0 /usr/bin/python3 "$(dirname "$0")/validate_plots.py" "$out"
  if [ -f "$out/long_run/stress.json" ]; then
    run_study plots-long-run 0 /usr/bin/python3 "$(dirname "$0")/validate_plots.py" "$out/long_run"
  fi
else
  echo "plots skipped: no matplotlib for /usr/bin/python3 here" >> "$summary.tmp"
  echo "validate.sh: no matplotlib here; the JSON is in $out; draw the plots elsewhere with" \
       "/usr/bin/python3 scripts/validate_plots.py $out (and $out/long_run)" >&2
fi
mv "$summary.tmp" "$summary"
if [ ${#failed[@]} -gt 0 ]; then
  echo "validate.sh: FAILED: ${failed[*]} (see $summary)" >&2
  exit 1
fi
echo "validate.sh: every study finished (see $summary)" >&2
