#!/usr/bin/env bash
# Shows that a kernel feature folded away by a specialization constant costs nothing when off:
# every kernel of revision REV and of the working tree is compiled (glslang, as the build does),
# specialised with the same constant values (a feature added since REV at its off value: 0),
# frozen and optimised by spirv-opt, stripped of debug names, and the two disassemblies compared.
# Equal: the off path is the same specialised program as before the feature existed. Where the
# binaries differ, the disassemblies are also compared in a form independent of the order of
# declarations (scripts/spirv_canonical.py): the same code whose types and constants are declared
# in another order counts as the same (and says so).
#
#   scripts/check_spec_off.sh REV            # e.g. the commit before the feature
#   SPH_CHECK_ON=16 scripts/check_spec_off.sh REV   # the same with constant 16 on: must differ
#
# Configurations: the paper preset (brute) and the physical preset (2D grid, mirror no-slip walls;
# 3D brute_tiled), i.e. the constants common.glsl declares at the values kernels::Program gives.
set -euo pipefail
rev=${1:?usage: check_spec_off.sh REV}
root=$(git rev-parse --show-toplevel)
cd "$root"
for t in glslangValidator spirv-opt spirv-dis; do command -v $t >/dev/null || { echo "check_spec_off.sh: $t missing" >&2; exit 1; }; done
python=python3; [ -x /usr/bin/python3 ] && python=/usr/bin/python3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/old" "$work/new"
# The kernels' folder was named shaders/ before the planner and its folder took one name.
old_dir=kernels; git cat-file -e "$rev:kernels" 2>/dev/null || old_dir=shaders
for f in $(git ls-tree --name-only "$rev" "$old_dir/" | grep -E '\.(comp|glsl)$'); do git show "$rev:$f" > "$work/old/$(basename "$f")"; done
cp kernels/*.comp kernels/*.glsl "$work/new/"
# id:value for: 0 wg, 1 DIM, 2 HAS_GRAVITY, 3 HAS_VISCOSITY, 4 CLAMP_PRESSURE, 5 WALL_MODEL,
# 6 NEIGHBOR_MODE, 7 DETERMINISTIC, 12 PRESSURE_FORM, 13 PRESSURE_KERNEL, 14 TILE_SPLIT, 15 HAS_GATE,
# 8-11 the scan's levels; constants added later (16 ...) are 0 = off.
configs=(
  "paper:0:128 1:2 2:true 3:true 4:true 5:0 6:0 7:false 8:0 9:1 10:0 11:256 12:0 13:0 14:1 15:false"
  "physical_grid_2d:0:128 1:2 2:true 3:true 4:true 5:3 6:2 7:false 8:0 9:1 10:0 11:256 12:1 13:1 14:1 15:false"
  "physical_tiled_3d:0:128 1:3 2:true 3:true 4:true 5:3 6:1 7:false 8:0 9:1 10:0 11:256 12:1 13:1 14:1 15:false"
)
status=0
for src in "$work"/old/*.comp; do
  k=$(basename "$src" .comp)
  [ -f "$work/new/$k.comp" ] || continue
  for side in old new; do
    glslangValidator -V --target-env vulkan1.0 -I"$work/$side" -o "$work/$side/$k.spv" "$work/$side/$k.comp" >/dev/null
  done
  for c in "${configs[@]}"; do
    name=${c%%:*}; values=${c#*:}
    for side in old new; do
      # Only the ids the module declares, and every id it declares that is not listed: 0.
      ids=$(spirv-dis "$work/$side/$k.spv" | sed -n 's/.*OpDecorate .* SpecId \([0-9]*\).*/\1/p' | sort -n)
      spec=""
      for id in $ids; do
        v=$(printf '%s\n' $values | sed -n "s/^$id://p")
        if [ -z "$v" ]; then
          # A constant REV does not have: its off value (false for booleans, 0 otherwise).
          var=$(spirv-dis "$work/$side/$k.spv" | sed -n "s/.*OpDecorate %\([A-Za-z0-9_]*\) SpecId $id\$/\1/p")
          if spirv-dis "$work/$side/$k.spv" | grep -qE "%$var = OpSpecConstant(True|False)"; then v=false; else v=0; fi
          [ "${SPH_CHECK_ON:-}" = "$id" ] && v=true
        fi
        spec+="$id:$v "
      done
      spirv-opt --set-spec-const-default-value "${spec% }" --freeze-spec-const --fold-spec-const-op-composite -O \
        --strip-debug --compact-ids \
        "$work/$side/$k.spv" -o "$work/$side/$k.$name.opt.spv"
      spirv-dis --raw-id "$work/$side/$k.$name.opt.spv" > "$work/$side/$k.$name.txt"
    done
    if cmp -s "$work/old/$k.$name.opt.spv" "$work/new/$k.$name.opt.spv"; then
      echo "same   $k ($name)"
    elif "$python" "$root/scripts/spirv_canonical.py" "$work/old/$k.$name.txt" "$work/new/$k.$name.txt"; then
      # The same instructions on the same types, constants and variables, declared in another
      # order (the order in which the source first uses them; see spirv_canonical.py).
      echo "same   $k ($name): the same code, its declarations in another order"
    else
      # The diff into a file first: under pipefail, head closing the pipe would end the script.
      diff "$work/old/$k.$name.txt" "$work/new/$k.$name.txt" > "$work/diff.txt" || true
      echo "DIFFER $k ($name)"; head -20 "$work/diff.txt"; status=1
    fi
  done
done
exit $status
