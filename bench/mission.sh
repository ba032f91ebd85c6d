#!/usr/bin/env bash
# Benchmark of the reference mission: each planner's 300 s run, R times, with the release build.
# Prints per planner the median wall time of the runs and the hybrid solve time per MIQP
# (median of the runs' median, p95 and max), from each run's summary.json.
# Usage: bash bench/mission.sh [RUNS] [SCENARIO]
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
scenario=${2:-models/formation.toml}
cargo build --release -q -p hysc
out=$(mktemp -d)
for p in decentralized centralized potential; do
  for r in $(seq 1 "$runs"); do
    ./target/release/hysc simulate "$scenario" --planner "$p" --out "$out/$p-$r" > /dev/null
  done
  python3 - "$out" "$p" "$runs" <<'PY'
import json, statistics, sys
out, p, runs = sys.argv[1], sys.argv[2], int(sys.argv[3])
s = [json.load(open(f"{out}/{p}-{r}/summary.json")) for r in range(1, runs + 1)]
med = lambda k: statistics.median(x[k] for x in s)
hyb = lambda k: statistics.median(x["hybrid_solve_ms"][k] for x in s)
print(f"{p:14s} runs {runs}: wall {med('wall_time_s'):.2f} s (runs {min(x['wall_time_s'] for x in s):.2f}-{max(x['wall_time_s'] for x in s):.2f}); "
      f"hybrid solve ms median {hyb('median'):.2f}, p95 {hyb('p95'):.2f}, max {hyb('max'):.2f}; "
      f"collisions {max(x['collisions'] for x in s)}, fallbacks {max(x['hybrid_fallbacks'] for x in s)}")
PY
done
rm -rf "$out"
