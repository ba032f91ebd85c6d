#!/usr/bin/env python3
"""Solve dumped LP files (CPLEX LP format) with our branch-and-bound (`hysc solve --json`),
SCIP (pyscipopt), Gurobi (gurobipy), CPLEX (cplex, Community Edition: at most 1,000 variables and
1,000 rows) and, for MILPs only, HiGHS (highspy); print objectives,
times and nodes side by side. Not run in CI.

Setup (once):
    python3 -m venv bench/peers/.venv
    bench/peers/.venv/bin/pip install pyscipopt gurobipy cplex highspy
Usage:
    bench/peers/.venv/bin/python bench/peers/run_peers.py DIR_OR_FILE... \
        [--hysc target/release/hysc] [--time-limit 60] [--json out.json]

Dump LP files with e.g. `cargo run --release -p runtime --example miqp_bench -- --dump DIR`
or `hysc simulate ... --dump-miqp DIR`. Gurobi's pip licence stops at 200 variables once the
model has a quadratic term; such runs are reported as "licence". A missing package is skipped.
"""
import argparse
import glob
import json
import os
import subprocess
import sys
import time


def ours(path, hysc, tl):
    t0 = time.perf_counter()
    try:
        out = subprocess.run([hysc, "solve", path, "--json", "--time-limit", str(tl)],
                             capture_output=True, text=True, timeout=tl + 60)
    except (OSError, subprocess.TimeoutExpired) as e:
        return {"status": f"error: {e}"}
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        return {"status": "error: " + out.stderr.strip().splitlines()[-1] if out.stderr else "error"}
    r = json.loads(out.stdout)
    return {"status": r["status"], "objective": r["objective"], "time_s": r["solve_time_s"],
            "nodes": r["nodes"], "wall_s": wall}


def scip(path, tl):
    try:
        import pyscipopt
    except ImportError:
        return None
    m = pyscipopt.Model()
    m.hideOutput()
    try:
        m.readProblem(path)
    except OSError as e:
        # e.g. names with brackets as Gurobi writes them
        return {"status": f"read error: {e}"}
    m.setParam("limits/time", tl)
    m.setParam("limits/gap", 1e-6)
    # one thread, as ours: SCIP's search is sequential; its LP solver and concurrent mode too
    m.setParam("lp/threads", 1)
    m.setParam("parallel/maxnthreads", 1)
    t0 = time.perf_counter()
    m.optimize()
    t = time.perf_counter() - t0
    st = m.getStatus()
    obj = m.getObjVal() if m.getNSols() > 0 else None
    return {"status": st, "objective": obj, "time_s": t, "nodes": m.getNNodes()}


def gurobi(path, tl):
    try:
        import gurobipy as gp
    except ImportError:
        return None
    try:
        env = gp.Env(empty=True)
        env.setParam("OutputFlag", 0)
        env.start()
        m = gp.read(path, env=env)
        m.Params.TimeLimit = tl
        m.Params.MIPGap = 1e-6
        m.Params.Threads = 1
        m.optimize()
    except gp.GurobiError as e:
        msg = str(e)
        return {"status": "licence" if "size-limited" in msg or "license" in msg.lower() else "error: " + msg}
    names = {2: "optimal", 3: "infeasible", 9: "time_limit"}
    obj = m.ObjVal if m.SolCount > 0 else None
    return {"status": names.get(m.Status, str(m.Status)), "objective": obj, "time_s": m.Runtime,
            "nodes": int(m.NodeCount)}


def cplex_(path, tl):
    try:
        import cplex
    except ImportError:
        return None
    c = cplex.Cplex()
    for stream in (c.set_log_stream, c.set_results_stream, c.set_warning_stream, c.set_error_stream):
        stream(None)
    c.parameters.threads.set(1)
    c.parameters.timelimit.set(tl)
    c.parameters.mip.tolerances.mipgap.set(1e-6)
    try:
        c.read(path)
        t0 = time.perf_counter()
        c.solve()
        t = time.perf_counter() - t0
    except cplex.exceptions.CplexError as e:
        msg = str(e)
        return {"status": "licence" if "Community Edition" in msg else "error: " + msg[:60]}
    st = c.solution.get_status_string()
    code = c.solution.get_status()
    try:
        obj = c.solution.get_objective_value()
    except cplex.exceptions.CplexError:
        obj = None
    return {"status": st, "status_code": code, "objective": obj, "time_s": t,
            "nodes": c.solution.progress.get_num_nodes_processed()}


def highs(path, tl):
    try:
        import highspy
    except ImportError:
        return None
    text = open(path).read()
    if "[" in text:
        return {"status": "n/a (no MIQP)"}
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("time_limit", float(tl))
    h.setOptionValue("threads", 1)
    h.setOptionValue("mip_rel_gap", 1e-6)
    h.readModel(path)
    t0 = time.perf_counter()
    h.run()
    t = time.perf_counter() - t0
    info = h.getInfo()
    return {"status": h.modelStatusToString(h.getModelStatus()), "objective": info.objective_function_value,
            "time_s": t}


def fmt(r):
    if r is None:
        return "-"
    if r.get("objective") is None:
        return r["status"]
    return f'{r["objective"]:.8g} {r["time_s"]*1e3:.1f}ms'


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("paths", nargs="+")
    ap.add_argument("--hysc", default="target/release/hysc")
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--json", help="write all results to this file")
    a = ap.parse_args()
    files = []
    for p in a.paths:
        files += sorted(glob.glob(os.path.join(p, "*.lp"))) if os.path.isdir(p) else [p]
    if not files:
        sys.exit("no .lp files")
    rows = []
    print(f'{"file":32} {"hysc":>26} {"SCIP":>26} {"Gurobi":>26} {"CPLEX":>26} {"HiGHS":>20}  rel.diff')
    for f in files:
        r = {"file": f, "hysc": ours(f, a.hysc, a.time_limit), "scip": scip(f, a.time_limit),
             "gurobi": gurobi(f, a.time_limit), "cplex": cplex_(f, a.time_limit),
             "highs": highs(f, a.time_limit)}
        refs = [x["objective"] for x in (r["scip"], r["gurobi"], r["cplex"])
                if x and x.get("objective") is not None]
        diff = ""
        if refs and r["hysc"].get("objective") is not None:
            ref = min(refs)
            diff = f'{(r["hysc"]["objective"] - ref) / max(1.0, abs(ref)):.1e}'
        print(f'{os.path.basename(f):32} {fmt(r["hysc"]):>26} {fmt(r["scip"]):>26} '
              f'{fmt(r["gurobi"]):>26} {fmt(r["cplex"]):>26} {fmt(r["highs"]):>20}  {diff}')
        rows.append(r)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
