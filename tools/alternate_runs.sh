#!/usr/bin/env bash
# Before and after, interleaved, for any `tether run` (docs/performance.md): ARGS in two checkouts,
# each with its own .venv, alternating, ROUNDS times; per run the load average before and after,
# each process's CPU per tick (its summary's profile over its ticks), the rates and the totals.
#   tools/alternate_runs.sh /path/to/old /path/to/new ROUNDS large --robots 10000 --agents 2 --ticks 30
set -euo pipefail
old=$1 new=$2 rounds=$3
shift 3
out=$(mktemp -d)
for i in $(seq "$rounds"); do
  for side in "$old" "$new"; do
    cd "$side"
    before=$(cut -d' ' -f1 /proc/loadavg)
    .venv/bin/tether run "$@" --out "$out/r.mcap" --summary "$out/r.json" -q --run "alt$i$RANDOM" > /dev/null 2>&1
    after=$(cut -d' ' -f1 /proc/loadavg)
    .venv/bin/python - "$out/r.json" "round $i $side (load $before-$after)" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
p, ticks = s["profile"], s["ticks"]
ms = lambda x: round(1000 * x / ticks, 2)  # noqa: E731
agents = [ms(a["cpu_seconds"]) for a in p["agents"].values()]
print(f"{sys.argv[2]}: CPU ms a tick: monitor {ms(p['monitor']['cpu_seconds'])}, world {ms(p['world']['cpu_seconds'])},"
      f" agents {agents}; {s['ticks_per_second']} ticks/s (recorded {s['recorded_ticks_per_second']});"
      f" {s['link_breaks']} breaks, {s['held_steps']} held, {s['audited']} audited, {s['violations']} violations,"
      f" {s['unaudited']} unaudited, {s['rejected_messages']} rejected, leader path {s.get('leader_path')}")
PY
  done
done
