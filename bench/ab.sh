#!/usr/bin/env bash
# Same-minute A/B of two hysc builds on the reference mission: ROUNDS interleaved 300 s runs per
# scheme and build, then per build the medians over the runs of summary.json's figures. The
# machine's speed drifts by up to 2x between phases, so compare builds only within one call.
# Usage: bash bench/ab.sh BIN_A BIN_B [ROUNDS] [SCENARIO]
#   e.g. git worktree add /tmp/old COMMIT && (cd /tmp/old && cargo build --release -p hysc)
#        bash bench/ab.sh /tmp/old/target/release/hysc target/release/hysc 3
set -euo pipefail
cd "$(dirname "$0")/.."
a=$1
b=$2
rounds=${3:-3}
scenario=${4:-models/formation.toml}
out=$(mktemp -d)
for p in decentralized centralized; do
  for r in $(seq 1 "$rounds"); do
    "$a" simulate "$scenario" --planner "$p" --out "$out/A-$p-$r" > /dev/null
    "$b" simulate "$scenario" --planner "$p" --out "$out/B-$p-$r" > /dev/null
  done
  for w in A B; do
    python3 - "$out" "$w" "$p" "$rounds" <<'PY'
import json, statistics, sys
out, w, p, rounds = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
s = [json.load(open(f"{out}/{w}-{p}-{r}/summary.json")) for r in range(1, rounds + 1)]
med = lambda k: statistics.median(x[k] for x in s)
h = lambda k: statistics.median(x["hybrid_solve_ms"][k] for x in s)
runs = [x["hybrid_solve_ms"]["median"] for x in s]
print(f"{w} {p:14s} wall {med('wall_time_s'):.2f} s; hybrid solve ms median {h('median'):.2f} "
      f"(runs {min(runs):.2f}-{max(runs):.2f}), p95 {h('p95'):.2f}, max {h('max'):.1f}; "
      f"J_tt {med('J_tt'):.1f}")
PY
  done
done
rm -rf "$out"
