#!/usr/bin/env bash
# Same-minute A/B of two builds' branch-and-bound on the reference mission's hardest per-vehicle
# MIQPs: dumps the decentralized run's MIQPs (`hysc simulate --dump-miqp`), takes the K with the
# largest trees, and solves them with each build's `miqp_variants --mission --only default`
# (the condensed hybrid MPC's settings), ROUNDS interleaved times. Prints per build the median
# and fastest sum of solve times, and, where valgrind is installed, the instructions each build
# executes on the K files (machine-independent; includes reading the LP files).
# Usage: bash bench/worst_steps.sh OLD_MIQP_VARIANTS NEW_MIQP_VARIANTS [ROUNDS] [K]
#   e.g. git worktree add /tmp/old COMMIT && (cd /tmp/old && cargo build --release -p runtime
#        --example miqp_variants) && bash bench/worst_steps.sh
#        /tmp/old/target/release/examples/miqp_variants target/release/examples/miqp_variants 9
set -euo pipefail
cd "$(dirname "$0")/.."
a=$1
b=$2
rounds=${3:-9}
k=${4:-5}
cargo build --release -q -p hysc
out=$(mktemp -d)
./target/release/hysc simulate models/formation.toml --planner decentralized --out "$out/run" \
  --dump-miqp "$out/miqp" > /dev/null
files=$(python3 - "$out" "$k" <<'PY'
import csv, sys
out, k = sys.argv[1], int(sys.argv[2])
rows = list(csv.DictReader(open(f"{out}/run/trajectories.csv")))
# the dump numbers the hybrid steps (rows with a hybrid solve of any vehicle) from 0
found = []
step = 0
for r in rows:
    solved = [(v, r.get(f"v{v}_hyb_nodes", "")) for v in (1, 2, 3)]
    solved = [(v, n) for v, n in solved if n not in ("", "nan")]
    for v, n in solved:
        found.append((float(n), f"{out}/miqp/step{step:04d}_vehicle{v}.lp"))
    step += bool(solved)
found.sort(reverse=True)
print(" ".join(f for _, f in found[:k]))
PY
)
echo "the $k largest trees: $(for f in $files; do basename "$f"; done | tr '\n' ' ')"
for r in $(seq 1 "$rounds"); do
  for w in A B; do
    bin=$a
    [ "$w" = B ] && bin=$b
    # shellcheck disable=SC2086
    t=$("$bin" --mission --only default $files | awk '/default/ {s += $(NF-1)} END {print s}')
    echo "$w $t"
  done
done | python3 -c "
import sys, statistics, collections
d = collections.defaultdict(list)
for l in sys.stdin:
    w, t = l.split()
    d[w].append(float(t))
for w, v in sorted(d.items()):
    print(f'{w}: sum of solve times median {statistics.median(v):.1f} ms, fastest {min(v):.1f} ms')
"
if command -v valgrind > /dev/null; then
  for w in A B; do
    bin=$a
    [ "$w" = B ] && bin=$b
    # shellcheck disable=SC2086
    ir=$(valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null "$bin" \
      --mission --only default $files 2>&1 | awk '/I *refs/ {print $NF}')
    echo "$w: $ir instructions"
  done
fi
rm -rf "$out"
