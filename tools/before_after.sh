#!/usr/bin/env bash
# Before and after, interleaved (docs/performance.md): `tether run paper --agents 2 --ticks 1500`
# in two checkouts, each with its own .venv (make venv), alternating, ROUNDS times, each run's
# rates and CPU per tick by process from its summary; then `tether sim paper` alternating; then the
# lean ceiling of ../shared/bench/ceiling (CEILING=dir), if it is there, in the same sitting.
#   tools/before_after.sh /path/to/old/checkout /path/to/new/checkout [ROUNDS]
set -euo pipefail
old=$1 new=$2 rounds=${3:-3}
ceiling=${CEILING:-$(cd "$(dirname "$0")/.." && pwd)/../shared/bench/ceiling}
out=$(mktemp -d)
for i in $(seq "$rounds"); do
  for side in "$old" "$new"; do
    cd "$side"
    .venv/bin/tether run paper --agents 2 --ticks 1500 --out "$out/r$i.mcap" --summary "$out/r$i.json" -q \
      --run "ab$i$RANDOM" > /dev/null 2>&1
    .venv/bin/python - "$out/r$i.json" "round $i $side" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
p, ticks = s["profile"], 1500
ms = lambda x: round(1000 * x / ticks, 2)  # noqa: E731
agents = [ms(a["cpu_seconds"]) for a in p["agents"].values()]
print(f"{sys.argv[2]}: {s['ticks_per_second']} ticks/s (recorded {s['recorded_ticks_per_second']}); CPU ms a tick:"
      f" world {ms(p['world']['cpu_seconds'])}, agents {agents}, monitor {ms(p['monitor']['cpu_seconds'])};"
      f" {s['link_breaks']} breaks, {s['held_steps']} held")
PY
  done
done
for i in $(seq "$rounds"); do
  for side in "$old" "$new"; do
    cd "$side"
    echo "sim $i $side: $(.venv/bin/tether sim paper 2>/dev/null | awk '$1 == "ticks_per_second" {print $2}') ticks/s"
  done
done
if [ -d "$ceiling" ]; then
  cd "$ceiling" && "$new/.venv/bin/python" zenoh_lockstep.py --n 32 --k 2 --runs "$rounds" --seconds 2 | tail -1
fi
