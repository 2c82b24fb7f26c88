#!/usr/bin/env bash
# output_rule.sh CASE SPH SPH_BENCH [PYTHON]
# The output-file rule (README "Robustness") through real OS conditions, one CASE per ctest, each in
# a fresh scratch folder that is removed afterwards. Special files are stand-ins made there (a FIFO,
# a character device node, a symlink to the process's stdout): a regression that replaced them
# would replace only the stand-in, never a real device. Exit 0: passed, 1: failed, 77: skipped
# (the machine cannot make the stand-in).
set -u
case_name=$1; sph=$2; bench=$3; python=${4:-/usr/bin/python3}
dir=$(mktemp -d "${TMPDIR:-/tmp}/sph-output-rule-XXXXXX")
reader=""
cleanup() {
  [ -n "$reader" ] && kill "$reader" 2>/dev/null
  rm -rf "$dir"
}
trap cleanup EXIT
cd "$dir" || exit 1
fail() { echo "FAIL: $*"; for f in "$dir"/*.log; do [ -f "$f" ] && { echo "--- $f"; cat "$f"; }; done; exit 1; }
tiny_run=(run --backend cpu --particles 100 --steps 2)
tiny_bench=(--backends cpu --sweep particles --counts 100 --mode compute --batch-ms 1 --benchmark_min_time=0.01)
is_json() { "$python" -c 'import json,sys; json.load(open(sys.argv[1]))' "$1" 2>/dev/null; }
# A character device node standing in for /dev/full (1, 7) or /dev/null (1, 3): needs root or CAP_MKNOD.
char_device() { mknod "$1" c 1 "$2" 2>/dev/null || { echo "cannot make a device node here: skipped"; exit 77; }; }
# Reads a FIFO into a file in the background (a FIFO's writer waits for a reader).
# (Bounded in time: if a regression replaced the FIFO, the reader would wait for a writer forever.)
read_fifo() { timeout 60 cat "$1" >"$2" & reader=$!; }
# limited LOG KIB COMMAND...: COMMAND under a file size limit (in KiB), beyond which writing is an
# error (EFBIG; the signal ignored); its output goes through a pipe to LOG (a pipe has no size
# limit). Sets rc.
limited() {
  local log=$1 kib=$2; shift 2
  (ulimit -f "$kib"; trap '' XFSZ; exec "$@") 2>&1 | cat >"$log"
  rc=${PIPESTATUS[0]}
}

case $case_name in
  # --- sph run
  run_creates_folders)
    "$sph" "${tiny_run[@]}" --json out/a/b/run.json --dump out/c/run.csv >run.log 2>&1 || fail "exit $?"
    is_json out/a/b/run.json || fail "out/a/b/run.json is not JSON"
    [ "$(head -1 out/c/run.csv)" = "x,y,vx,vy,density,pressure" ] || fail "no CSV"
    ;;
  run_json_to_stdout)
    "$sph" "${tiny_run[@]}" --json - >stdout.json 2>run.log || fail "exit $?"
    is_json stdout.json || fail "stdout is not the JSON alone"
    grep -q "^steps     2 in" run.log || fail "the summary is not on stderr"
    "$sph" "${tiny_run[@]}" --json - --dump - >/dev/null 2>two.log && fail "two outputs on stdout accepted"
    grep -q "only one of --json, --dump and --vtk can be stdout" two.log || fail "no reason given"
    ;;
  run_descriptor_link)
    # A link to the process's own stdout, as /dev/stdout is: written straight through.
    ln -s /proc/self/fd/1 out.link
    "$sph" "${tiny_run[@]}" --json out.link >stdout.json 2>run.log || fail "exit $?"
    [ -L out.link ] || fail "the link was replaced"
    is_json stdout.json || fail "stdout did not get the JSON"
    ;;
  run_symlink_followed)
    echo old >target.json
    ln -s target.json link.json
    "$sph" "${tiny_run[@]}" --json link.json >run.log 2>&1 || fail "exit $?"
    [ -L link.json ] || fail "the symlink was replaced by a file"
    is_json target.json || fail "the link's target was not written"
    ;;
  run_fifo)
    mkfifo out.fifo
    read_fifo out.fifo got.json
    timeout 60 "$sph" "${tiny_run[@]}" --json out.fifo >run.log 2>&1 || fail "exit $?"
    [ -p out.fifo ] || fail "the FIFO was replaced"
    wait "$reader"; reader=""
    is_json got.json || fail "the reader did not get the JSON"
    ;;
  run_char_device)
    char_device null.dev 3
    "$sph" "${tiny_run[@]}" --dump null.dev >run.log 2>&1 || fail "exit $?"
    [ -c null.dev ] || fail "the device node was replaced"
    char_device full.dev 7
    "$sph" "${tiny_run[@]}" --json full.dev >full.log 2>&1
    rc=$?
    [ $rc -eq 1 ] || fail "writing to a full device: exit $rc, expected 1"
    grep -q "writing 'full.dev' failed: No space left on device" full.log || fail "no reason given"
    [ -c full.dev ] || fail "the device node was replaced"
    ;;
  run_disk_full_keeps_old)
    echo "previous results" >out.csv
    limited run.log 8 "$sph" run --backend cpu --particles 2000 --steps 1 --dump out.csv
    [ $rc -eq 1 ] || fail "exit $rc, expected 1"
    grep -q "writing 'out.csv' failed (the earlier file, if any, is kept): File too large" run.log || fail "no reason given"
    [ "$(cat out.csv)" = "previous results" ] || fail "the previous file was not kept"
    [ "$(ls -A | grep -c sph-tmp)" -eq 0 ] || fail "a temporary file was left"
    ;;
  run_long_name)
    # 245 characters: legal; the temporary name must stay within the 255-character limit.
    name=$(printf 'r%.0s' $(seq 240)).json
    "$sph" "${tiny_run[@]}" --json "$name" >run.log 2>&1 || fail "exit $?"
    is_json "$name" || fail "not written"
    # 256 characters: refused before anything runs.
    long=$(printf 'r%.0s' $(seq 251)).json
    "$sph" "${tiny_run[@]}" --json "$long" >long.log 2>&1
    rc=$?
    [ $rc -eq 2 ] || fail "a 256-character name: exit $rc, expected 2"
    grep -q "File name too long\|over this file system's limit" long.log || fail "no reason given"
    grep -q "^steps" long.log && fail "it ran before refusing"
    ;;
  # --- sph-bench
  bench_creates_folders)
    "$bench" "${tiny_bench[@]}" --benchmark_out=out/x/r.json >bench.log 2>&1 || fail "exit $?"
    is_json out/x/r.json || fail "not written"
    "$bench" "${tiny_bench[@]}" --benchmark_out=out/y/r.csv --benchmark_out_format=csv >csv.log 2>&1 || fail "csv: exit $?"
    grep -q "^name,iterations" out/y/r.csv || fail "no CSV"
    [ "$(ls -A out/x out/y | grep -c 'sph-tmp\|lock\|partial')" -eq 0 ] || fail "a temporary, lock or partial file was left"
    ;;
  bench_stdout)
    "$bench" "${tiny_bench[@]}" --benchmark_out=- >stdout.json 2>bench.log || fail "exit $?"
    is_json stdout.json || fail "stdout is not the JSON alone"
    grep -q "cpu/dam_break/brute/n:100" bench.log || fail "the table is not on stderr"
    ;;
  bench_fifo)
    mkfifo r.fifo
    read_fifo r.fifo got.json
    timeout 60 "$bench" "${tiny_bench[@]}" --benchmark_out=r.fifo >bench.log 2>&1 || fail "exit $?"
    [ -p r.fifo ] || fail "the FIFO was replaced"
    wait "$reader"; reader=""
    is_json got.json || fail "the reader did not get the JSON"
    [ ! -e r.fifo.partial ] || fail "a partial file beside a FIFO"
    ;;
  bench_char_device_full)
    char_device full.dev 7
    "$bench" "${tiny_bench[@]}" --benchmark_out=full.dev >bench.log 2>&1
    rc=$?
    [ $rc -eq 1 ] || fail "exit $rc, expected 1"
    grep -q "writing 'full.dev' failed: No space left on device" bench.log || fail "no reason given"
    [ -c full.dev ] || fail "the device node was replaced"
    ;;
  bench_disk_full_keeps_old)
    for format in json csv; do
      echo "previous results" >r.$format
      limited $format.log 1 "$bench" "${tiny_bench[@]}" --benchmark_out=r.$format --benchmark_out_format=$format
      [ $rc -eq 1 ] || fail "$format: exit $rc, expected 1"
      grep -q "writing 'r.$format' failed (the earlier file, if any, is kept): File too large" $format.log ||
        fail "$format: no reason given"
      [ "$(cat r.$format)" = "previous results" ] || fail "$format: the previous file was not kept"
      [ "$(ls -A | grep -c 'sph-tmp\|lock')" -eq 0 ] || fail "$format: a temporary or lock file was left"
    done
    ;;
  bench_long_name)
    name=$(printf 'b%.0s' $(seq 240)).json
    "$bench" "${tiny_bench[@]}" --benchmark_out="$name" >bench.log 2>&1 || fail "exit $?"
    is_json "$name" || fail "not written"
    [ "$(ls -A | grep -vc '\.log$')" -eq 1 ] || fail "files left beside it: $(ls -A)"
    # 250 characters fit, but its partial file (NAME.partial) would not: refused before running.
    long=$(printf 'b%.0s' $(seq 245)).json
    "$bench" "${tiny_bench[@]}" --benchmark_out="$long" >long.log 2>&1
    rc=$?
    [ $rc -eq 2 ] || fail "a name whose partial file would be too long: exit $rc, expected 2"
    grep -q "\.partial': File name too long\|\.partial.*over this file system's limit" long.log || fail "no reason given"
    ;;
  # --- stdout itself
  stdout_errors)
    "$sph" scenes >/dev/full 2>scenes.log
    rc=$?
    [ $rc -eq 1 ] || fail "sph scenes > /dev/full: exit $rc, expected 1"
    grep -q "writing to stdout failed: No space left on device" scenes.log || fail "no reason given"
    "$bench" --backends cpu --benchmark_list_tests >/dev/full 2>list.log
    rc=$?
    [ $rc -eq 1 ] || fail "sph-bench --benchmark_list_tests > /dev/full: exit $rc, expected 1"
    grep -q "writing to stdout failed" list.log || fail "no reason given"
    ;;
  # --- the report scripts
  scripts_create_folders)
    "$bench" "${tiny_bench[@]}" --benchmark_out=r.json >bench.log 2>&1 || fail "sph-bench: exit $?"
    "$python" "$(dirname "$0")/../../scripts/scaling_report.py" r.json --out new/scaling >scaling.log 2>&1 ||
      fail "scaling_report.py: exit $?"
    [ -f new/scaling/scaling.md ] || fail "scaling_report.py wrote nothing"
    "$python" "$(dirname "$0")/../../scripts/report.py" r.json --out new/report >report.log 2>&1 ||
      fail "report.py: exit $?"
    [ -f new/report/report.md ] || fail "report.py wrote nothing"
    [ "$(stat -c %a new/report/report.md)" = "$(printf '%o' $((0666 & ~$(umask))))" ] ||
      fail "report.md has mode $(stat -c %a new/report/report.md)"
    [ "$(ls -A new/scaling new/report | grep -c sph-tmp)" -eq 0 ] || fail "a temporary file was left"
    ;;
  *) echo "output_rule.sh: unknown case $case_name"; exit 99 ;;
esac
echo "passed: $case_name"
exit 0
