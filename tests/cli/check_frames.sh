#!/usr/bin/env bash
# check_frames.sh --dir DIR --count N --size WxH [--expect REGEX]... -- COMMAND...
# Empties DIR, runs COMMAND and passes when it exits 0, its stdout+stderr matches every REGEX
# (extended), and DIR then holds exactly N files named *step_*.png, each a PNG (signature and
# IHDR) of W x H pixels and 8-bit RGB, none smaller than 200 bytes.
set -u
dir=""; count=""; size=""; regexes=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do
  case $1 in
    --dir) dir=$2; shift 2 ;;
    --count) count=$2; shift 2 ;;
    --size) size=$2; shift 2 ;;
    --expect) regexes+=("$2"); shift 2 ;;
    *) echo "check_frames.sh: bad argument $1"; exit 99 ;;
  esac
done
shift
rm -rf "$dir"
out=$(mktemp)
"$@" >"$out" 2>&1
rc=$?
status=0
if [ "$rc" -ne 0 ]; then echo "exit code $rc, expected 0"; status=1; fi
for r in "${regexes[@]}"; do
  if ! grep -qE -- "$r" "$out"; then echo "output does not match: $r"; status=1; fi
done
shopt -s nullglob
files=("$dir"/*step_*.png)
if [ "${#files[@]}" -ne "$count" ]; then echo "${#files[@]} frames in $dir, expected $count"; status=1; fi
for f in "${files[@]}"; do
  read -r -a b <<<"$(od -An -tu1 -w26 -N26 "$f")"
  signature="${b[0]} ${b[1]} ${b[2]} ${b[3]} ${b[12]} ${b[13]} ${b[14]} ${b[15]}"
  if [ "$signature" != "137 80 78 71 73 72 68 82" ]; then echo "$f is not a PNG"; status=1; continue; fi
  w=$(( (b[16] << 24) | (b[17] << 16) | (b[18] << 8) | b[19] ))
  h=$(( (b[20] << 24) | (b[21] << 16) | (b[22] << 8) | b[23] ))
  if [ "${w}x${h}" != "$size" ]; then echo "$f is ${w}x${h}, expected $size"; status=1; fi
  if [ "${b[24]}" -ne 8 ] || [ "${b[25]}" -ne 2 ]; then echo "$f is not 8-bit RGB"; status=1; fi
  if [ "$(wc -c <"$f")" -lt 200 ]; then echo "$f is suspiciously small"; status=1; fi
done
if [ $status -ne 0 ]; then echo "--- output"; cat "$out"; fi
rm -f "$out"
exit $status
