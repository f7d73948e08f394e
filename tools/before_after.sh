#!/usr/bin/env bash
# Before and after, interleaved (docs/performance.md, "Before and after"): the same two commands in
# two checkouts, each with its own .venv (make venv), alternating, ROUNDS times.
#   tools/before_after.sh /path/to/old/checkout /path/to/new/checkout [ROUNDS]
set -euo pipefail
old=$1 new=$2 rounds=${3:-3}
out=$(mktemp -d)
for i in $(seq "$rounds"); do
  for side in "$old" "$new"; do
    cd "$side"
    run=$(.venv/bin/tether run paper --ticks 1000 --out "$out/r$i.mcap" -q --run "ab$i$RANDOM" 2>/dev/null \
      | awk '$1 == "ticks_per_second" || $1 == "recorded_ticks_per_second" {printf "%s ", $2}')
    sim=$(.venv/bin/tether sim paper --ticks 1500 2>/dev/null | awk '$1 == "ticks_per_second" {print $2}')
    echo "round $i $side: run (world, recorded) ticks/s = $run; sim ticks/s = $sim"
  done
done
