#!/usr/bin/env python3
"""Summarise an `nvidia-smi dmon -o T` log per part of a device call.

Usage: dmon_summary.py DMON_LOG PROGRESS_LOG

PROGRESS_LOG holds the call's "== HH:MM:SS part" lines (gpu15.sh writes them); each part's
window runs from its line to the next one (the last to the log's end). For every part and
column (power, clocks, utilisation, memory used, PCIe traffic, violation counters) the script
prints min / mean / max over the part's samples, so a change of clock, power or of another
user's memory between parts or inside one shows. Then the part's busy seconds (SM utilisation of
at least BUSY_SM %): how many, their SM clock (min / mean / max) and how many of them ran below
LOW_CLOCK_MHZ, the mark of the low-clock state (results/h100/slow_state/README.md). Standard
library only.
"""

BUSY_SM = 30.0
LOW_CLOCK_MHZ = 1000.0
import re
import sys


def seconds(hms):
    h, m, s = (int(x) for x in hms.split(":"))
    return 3600 * h + 60 * m + s


def read_dmon(path):
    header, rows = None, []
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                names = line[1:].split()
                if names and names[0] == "Time":
                    header = names
                continue
            fields = line.split()
            if not header or len(fields) != len(header):
                continue
            row = {}
            for name, value in zip(header, fields):
                if name == "Time":
                    row[name] = seconds(value)
                else:
                    try:
                        row[name] = float(value)
                    except ValueError:
                        pass  # "-": not reported
            rows.append(row)
    return header or [], rows


def read_parts(path):
    parts = []
    with open(path) as f:
        for line in f:
            m = re.match(r"== (\d\d:\d\d:\d\d) (.*)", line.strip())
            if m and (not parts or parts[-1][1] != m.group(2)):
                parts.append((seconds(m.group(1)), m.group(2)))
    return parts


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__.strip().splitlines()[2])
    header, rows = read_dmon(sys.argv[1])
    parts = read_parts(sys.argv[2])
    if not rows or not parts:
        sys.exit("dmon_summary.py: no samples or no parts in the logs")
    columns = [c for c in header if c not in ("Time", "gpu")]
    for k, (start, name) in enumerate(parts):
        end = parts[k + 1][0] if k + 1 < len(parts) else rows[-1]["Time"] + 1
        window = [r for r in rows if start <= r["Time"] < end]
        print(f"## {name}: {len(window)} samples")
        for c in columns:
            values = [r[c] for r in window if c in r]
            if values:
                print(f"  {c:>6}: min {min(values):g}  mean {sum(values) / len(values):.4g}  max {max(values):g}")
        busy = [r["pclk"] for r in window if r.get("sm", 0.0) >= BUSY_SM and "pclk" in r]
        if busy:
            low = sum(1 for c in busy if c < LOW_CLOCK_MHZ)
            print(f"  busy seconds (sm >= {BUSY_SM:g} %): {len(busy)}; SM clock min {min(busy):g}  "
                  f"mean {sum(busy) / len(busy):.4g}  max {max(busy):g} MHz; {low} below {LOW_CLOCK_MHZ:g} MHz")
        else:
            print(f"  busy seconds (sm >= {BUSY_SM:g} %): none")


if __name__ == "__main__":
    main()
