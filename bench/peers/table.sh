#!/usr/bin/env bash
# The peer-solver table of issue 11, item 4, from one command:
#     bash bench/peers/table.sh [OUT_DIR]        (default: a new folder under /tmp)
# Builds the release binaries, dumps a sample of each instance class, presolves it (for the
# size-limited licences), solves every file with ours, CPLEX, Gurobi and SCIP (table.py) and
# prints the Markdown table; the raw JSON is OUT_DIR/results.json, the table OUT_DIR/table.md.
#
# Sample (environment variables, defaults):
#   UNTIL_STEP=40     the decentralized mission's hybrid steps 0-39 (the first 60 s: take-off,
#                     the obstacles, the leader on the target at 36 s, the followers closing in;
#                     the rest of the 300 s mission is hovering with optima near 0); empty: all
#   EVERY=7           every 7th of those per-vehicle solves in solve order (17 of 114, over all
#                     three vehicles), each dumped condensed (as flown) and sparse at the same
#                     measured state (runtime/examples/mission_forms.rs)
#   CENTRAL_EVERY=20  every 20th of the centralized mission's 200 solves (10)
#   miqp_bench: N = 5 at 8 receding-horizon states, N = 10 at 5 (the README's runs)
#   TIME_LIMIT=10     seconds per solve and solver
# Peers come from bench/peers/.venv (see run_peers.py; PEERS_PY overrides). About 15 minutes
# of solving on the 2-core machine at the solver of 2026-12-20, plus the build.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${1:-$(mktemp -d /tmp/peers-table.XXXXXX)}
EVERY=${EVERY:-7}
UNTIL_STEP=${UNTIL_STEP-40}
CENTRAL_EVERY=${CENTRAL_EVERY:-20}
TIME_LIMIT=${TIME_LIMIT:-10}
PY=${PEERS_PY:-bench/peers/.venv/bin/python}
NICE="nice -n 10"

$NICE cargo build --release -p hysc --bin hysc
$NICE cargo build --release -p runtime --example mission_forms --example miqp_bench \
    --example miqp_presolve_lp
BIN=target/release
rm -rf "$OUT/mission" "$OUT/centralized" "$OUT/obstacles5" "$OUT/obstacles10" "$OUT/presolved"
mkdir -p "$OUT"

echo "== dumping into $OUT" >&2
$NICE $BIN/examples/mission_forms --out "$OUT/mission" --every "$EVERY" \
    ${UNTIL_STEP:+--until-step "$UNTIL_STEP"} --scenario models/formation.toml | tee "$OUT/mission_forms.txt" >&2
tmp=$(mktemp -d)
$NICE $BIN/hysc simulate models/formation.toml --planner centralized --out "$tmp/run" \
    --dump-miqp "$tmp/dump" >/dev/null
mkdir -p "$OUT/centralized"
i=0
for f in $(ls "$tmp/dump"/*.lp | sort); do
    if (( i % CENTRAL_EVERY == 0 )); then cp "$f" "$OUT/centralized/"; fi
    i=$((i + 1))
done
rm -rf "$tmp"
$NICE $BIN/examples/miqp_bench --horizon 5 --steps 8 --dump "$OUT/obstacles5" >/dev/null
$NICE $BIN/examples/miqp_bench --horizon 10 --steps 5 --dump "$OUT/obstacles10" >/dev/null

echo "== presolving (the files a size-limited peer gets when the original is refused)" >&2
for d in mission/condensed mission/sparse centralized obstacles5 obstacles10; do
    $BIN/examples/miqp_presolve_lp "$OUT/$d"/*.lp --repeat 1 \
        --write-dir "$OUT/presolved/$d" >"$OUT/presolved_${d//\//_}.txt"
done

echo "== solving (time limit $TIME_LIMIT s)" >&2
$NICE "$PY" bench/peers/table.py --dir "$OUT" --hysc $BIN/hysc --time-limit "$TIME_LIMIT" \
    | tee "$OUT/table.md"
echo "commit $(git rev-parse --short HEAD)$(git diff --quiet HEAD -- runtime src compiler dsl || echo ' (modified)'), $(date -I)" \
    | tee -a "$OUT/table.md"
