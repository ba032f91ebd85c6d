#!/usr/bin/env bash
# Benchmark of the formation over Zenoh (release build, processes on 127.0.0.1): the reference
# mission's 300 s in lockstep and in real time with three vehicle processes, and the ten-vehicle
# formation of bench/formation10.toml in real time. Prints per run the wall time, the one-way
# latency of the vehicles' commands and the world's round trip (median, p99), deadline misses,
# collisions and J_tt, from each run's summary.json.
# Usage: bash bench/bus.sh [DURATION_OF_THE_TEN_VEHICLE_RUN_S]
set -euo pipefail
cd "$(dirname "$0")/.."
d10=${1:-300}
cargo build --release -q -p hysc --features bus
out=$(mktemp -d)
run() {
  local name=$1; shift
  ./target/release/hysc formation "$@" --bus zenoh --out "$out/$name" > "$out/$name.log"
  python3 - "$out/$name/summary.json" "$name" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
b = s["bus"]
ms = lambda k: f'{b[k]["median"]:.3f} / {b[k]["p99"]:.3f}'
print(f'{sys.argv[2]:22s} {s["vehicles"]:2d} vehicles, {s["duration_s"]:.0f} s: wall {s["wall_time_s"]:.1f} s; '
      f'command latency ms median / p99 {ms("command_latency_ms")}; round trip ms {ms("round_trip_ms")}; '
      f'deadline misses {b["deadline_misses"]}; collisions {s["collisions"]}; J_tt {s["J_tt"]:.1f}; '
      f'hybrid solve ms median {s["hybrid_solve_ms"]["median"]:.2f}, max {s["hybrid_solve_ms"]["max"]:.1f}')
PY
}
run lockstep models/formation.toml --clock lockstep
run realtime models/formation.toml --clock realtime
run realtime-10-vehicles bench/formation10.toml --clock realtime --duration "$d10"
rm -rf "$out"
