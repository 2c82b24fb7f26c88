#!/usr/bin/env bash
# progress.sh SPH [STEPS]: `sph run`'s progress on stderr, for a brute-force CPU run of N = 2000 and
# at least STEPS steps (default 150; fewer under the sanitizers, which are slower), more where the
# machine runs them in under three seconds.
#   1. stderr not a terminal, no --progress: no progress line, the summary as always;
#   2. --progress, stderr a file: lines "sph run: step K of N (P %), R steps/s, ETA M:SS", K rising,
#      at most one a second (lines <= elapsed seconds + 1), at least one in a run of 2 s or more;
#   3. stderr a terminal (script(1) gives the run a pseudo-terminal): the line is rewritten in place
#      ("\r") and cleared at the end, without --progress.
# Exits 77 (skipped) where the machine runs the case in under 2 s and the "at least one" is moot.
set -u
sph=$1
steps=${2:-150}
out=$(mktemp); err=$(mktemp)
trap 'rm -f "$out" "$err"' EXIT
# At least three seconds' worth of steps on this machine (measured by a 20-step run), so that a
# fast machine still shows progress lines and the test does not skip.
"$sph" run --backend cpu --scene dam_break -n 2000 --steps 20 >"$out" 2>/dev/null
rate=$(grep -oE '[0-9.]+ steps/s' "$out" | head -1 | grep -oE '^[0-9.]+')
if [ -n "$rate" ]; then
  want=$(awk -v r="$rate" 'BEGIN { printf "%d", r * 3 + 1 }')
  [ "$want" -gt "$steps" ] && steps=$want
  [ "$steps" -gt 20000 ] && steps=20000
fi
run=("$sph" run --backend cpu --scene dam_break -n 2000 --steps "$steps")
status=0
fail() { echo "FAIL: $*"; status=1; }
line_re='^sph run: step [0-9]+ of '"$steps"' \([0-9.]+ %\), [0-9.e+]+ steps/s, ETA [0-9]+:[0-9][0-9]$'

"${run[@]}" >"$out" 2>"$err" || fail "plain run exited $?"
grep -q "sph run: step" "$err" && fail "progress printed although stderr is not a terminal: $(head -2 "$err")"
grep -qE "^steps +$steps in" "$out" || fail "no summary on stdout"

start=$(date +%s.%N)
"${run[@]}" --progress >"$out" 2>"$err" || fail "--progress run exited $?"
elapsed=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
lines=$(grep -c "sph run: step" "$err")
bad=$(grep "sph run: step" "$err" | grep -vcE "$line_re")
[ "$bad" -eq 0 ] || fail "$bad malformed progress lines: $(grep "sph run" "$err" | head -3)"
seen=$(grep -oE "step [0-9]+ of" "$err" | grep -oE "[0-9]+" | tr '\n' ' ')
prev=0; for k in $seen; do [ "$k" -gt "$prev" ] || fail "steps not rising: $seen"; prev=$k; done
awk -v l="$lines" -v e="$elapsed" 'BEGIN { exit !(l <= e + 1) }' || fail "$lines lines in $elapsed s: more than one a second"
grep -qE "^steps +$steps in" "$out" || fail "no summary on stdout with --progress"
short=$(awk -v e="$elapsed" 'BEGIN { print (e < 2) ? 1 : 0 }')
if [ "$short" -eq 0 ] && [ "$lines" -lt 1 ]; then fail "no progress line in a run of $elapsed s"; fi

script -qec "${run[*]}" /dev/null >"$out" 2>&1 </dev/null || fail "run under a terminal exited $?"
if [ "$short" -eq 0 ]; then
  grep -q $'\rsph run: step' "$out" || fail "no progress line rewritten in place on a terminal"
  grep -q $'\r\033\[K' "$out" || fail "the progress line is not cleared at the end"
fi
grep -qE "steps +$steps in" "$out" || fail "no summary under a terminal"

[ $status -ne 0 ] && { echo "--- stderr of the --progress run"; cat "$err"; exit 1; }
[ "$short" -eq 1 ] && { echo "the run took $elapsed s (< 2 s): progress lines not required, skipped"; exit 77; }
echo "OK: $lines progress lines in $elapsed s"
