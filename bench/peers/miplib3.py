#!/usr/bin/env python3
"""MIPLIB 3 instances through `hysc solve`: each MPS file is written as an LP file by SCIP
(pyscipopt), as a user converting it would, and solved with a time limit; the table gives our
status, objective, nodes and time beside the best known objective of the file's header
(`*BEST SOLN:`). Files with general integers are skipped (the LP format's `Generals` are refused
unless binary, ../shared/spec/cli.md). Not run in CI.

The instances: coin-or-tools/Data-miplib3 on GitHub (one gzipped MPS file per instance), e.g.
    git clone https://github.com/coin-or-tools/Data-miplib3 && gunzip Data-miplib3/*.gz
Usage (the venv of run_peers.py):
    bench/peers/.venv/bin/python bench/peers/miplib3.py MPS_DIR OUT_DIR \
        [--hysc target/release/hysc] [--time-limit 30] [--max-cols 3000]
"""

import argparse
import glob
import json
import os
import re
import subprocess


def header_best(path):
    with open(path, errors="replace") as f:
        for line in f:
            if not line.startswith("*"):
                break
            m = re.match(r"\*BEST SOLN:\s*(\S+)", line)
            if m:
                try:
                    return float(m.group(1))
                except ValueError:
                    return None
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mps_dir")
    ap.add_argument("out_dir")
    ap.add_argument("--hysc", default="target/release/hysc")
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--max-cols", type=int, default=3000)
    a = ap.parse_args()
    import pyscipopt as ps

    os.makedirs(a.out_dir, exist_ok=True)
    print(
        f"{'instance':12s} {'cols':>5s} {'bins':>5s} {'status':14s} {'objective':>14s} "
        f"{'best known':>14s} {'nodes':>8s} {'time':>8s}"
    )
    for path in sorted(glob.glob(os.path.join(a.mps_dir, "*.mps"))):
        name = os.path.basename(path)[:-4]
        m = ps.Model()
        m.hideOutput()
        m.readProblem(path)
        vs = m.getVars()
        if len(vs) > a.max_cols:
            continue
        bins = sum(v.vtype() == "BINARY" for v in vs)
        if any(v.vtype() == "INTEGER" for v in vs):
            continue
        lp = os.path.join(a.out_dir, name + ".lp")
        m.writeProblem(lp)
        best = header_best(path)
        out = subprocess.run(
            [a.hysc, "solve", lp, "--json", "--time-limit", str(a.time_limit)],
            capture_output=True,
            text=True,
            timeout=a.time_limit + 120,
        )
        if out.returncode != 0:
            msg = (out.stderr.strip().splitlines() or ["?"])[0]
            print(f"{name:12s} {len(vs):5d} {bins:5d} refused: {msg[:70]}")
            continue
        r = json.loads(out.stdout)
        obj = r["objective"]
        wrong = ""
        if obj is not None and best is not None and obj < best - 1e-6 * max(1.0, abs(best)):
            wrong = "  BELOW BEST KNOWN"
        if (
            r["status"] == "optimal"
            and best is not None
            and obj is not None
            and abs(obj - best) > 1e-4 * max(1.0, abs(best))
        ):
            wrong += "  OPTIMUM DIFFERS"
        objs = f"{obj:.6g}" if obj is not None else "-"
        bests = f"{best:.6g}" if best is not None else "-"
        print(
            f"{name:12s} {len(vs):5d} {bins:5d} {r['status']:14s} {objs:>14s} {bests:>14s} "
            f"{r['nodes']:8d} {r['solve_time_s']:7.2f}s{wrong}"
        )


if __name__ == "__main__":
    main()
