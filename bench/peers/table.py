#!/usr/bin/env python3
"""The peer-solver table (issue 11, item 4): solve every instance class that `table.sh` dumped
with ours (`hysc solve`), CPLEX, Gurobi and SCIP, write the raw results as JSON and print a
Markdown table per class and solver: proven optimal, median and worst time, median nodes, and
how many objectives agree with ours (relative 1e-5).

A peer whose size-limited licence refuses the original problem gets our presolved one when that
fits (marked "presolved" in the table); SCIP (no limit) always gets the original. Run by
`bench/peers/table.sh`, which dumps the files; alone:

    bench/peers/.venv/bin/python bench/peers/table.py --dir DIR [--hysc target/release/hysc]
        [--time-limit 10]
"""
import argparse
import glob
import json
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run_peers as rp  # noqa: E402

# (key, folder under DIR, label, one line on what it is)
CLASSES = [
    ("condensed", "mission/condensed", "per-vehicle, condensed",
     "the decentralized mission's per-vehicle MIQP as the mission poses it (states eliminated)"),
    ("sparse", "mission/sparse", "per-vehicle, sparse",
     "the same steps at the same measured states, posed with `formulation = \"sparse\"`"),
    ("centralized", "centralized", "centralized",
     "the centralized planner's MIQP of the whole formation along its mission"),
    ("obstacles5", "obstacles5", "obstacles N = 5", "`miqp_bench --horizon 5`"),
    ("obstacles10", "obstacles10", "obstacles N = 10", "`miqp_bench --horizon 10`"),
]
SOLVERS = [("ours", "ours (hysc solve)"), ("cplex", "CPLEX 22.2 CE"),
           ("gurobi", "Gurobi 14 (pip licence)"), ("scip", "SCIP 10")]
REL_TOL = 1e-5


def proved(solver, r):
    if r is None or r.get("objective") is None:
        return False
    if solver == "cplex":
        return r.get("status_code") in (101, 102)  # optimal; optimal within the gap
    if solver == "scip":
        return r.get("status") in ("optimal", "gaplimit")  # gaplimit: the 1e-6 gap reached
    return r.get("status") == "optimal"


def licence_limited(solver, orig, pre, tl):
    """Run a size-limited peer on the original; on a licence refusal on our presolved file."""
    f = rp.cplex_ if solver == "cplex" else rp.gurobi
    r = f(orig, tl)
    if r is not None and r.get("status") == "licence" and pre and os.path.exists(pre):
        r = f(pre, tl)
        r["file"] = "presolved"
    elif r is not None:
        r["file"] = "original"
    return r


def agree(a, b):
    return abs(a - b) / max(1.0, abs(a)) <= REL_TOL


def fmt_time(s):
    if s < 1e-3:
        return f"{s * 1e3:.2f} ms"
    if s < 1.0:
        return f"{s * 1e3:.3g} ms"
    return f"{s:.3g} s"


def summarize(rows, key, solver, tl):
    res = [(row["file"], row[solver]) for row in rows]
    given = len(res)
    refused = sum(1 for _, r in res if r and r.get("status") == "licence")
    ran = [(f, r) for f, r in res if r and r.get("status") != "licence" and "time_s" in r]
    errors = [(f, r) for f, r in res if r and r.get("status") != "licence" and "time_s" not in r]
    ok = [(f, r) for f, r in ran if proved(solver, r)]
    out = {"given": given, "refused": refused, "ran": len(ran), "proved": len(ok),
           "errors": [(os.path.basename(f), r["status"]) for f, r in errors]}
    if ran:
        times = [r["time_s"] for _, r in ran]
        out["median_s"] = statistics.median(times)
        worst = max(ran, key=lambda fr: fr[1]["time_s"])
        out["worst_s"] = worst[1]["time_s"]
        out["worst_unsolved"] = not proved(solver, worst[1])
        nodes = [r["nodes"] for _, r in ran if r.get("nodes") is not None]
        out["median_nodes"] = statistics.median(nodes) if nodes else None
        out["presolved"] = sum(1 for _, r in ran if r.get("file") == "presolved")
    if solver != "ours":
        cmp, same, bad = 0, 0, []
        for row in rows:
            o, r = row["ours"], row[solver]
            if proved("ours", o) and proved(solver, r):
                cmp += 1
                if agree(o["objective"], r["objective"]):
                    same += 1
                else:
                    bad.append((os.path.basename(row["file"]), o["objective"], r["objective"]))
        out["compared"], out["agree"], out["disagree"] = cmp, same, bad
    return out


def table(results, tl):
    lines = ["| class (sample) | solver | proven optimal | median time | worst time | "
             "median nodes | objective = ours |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    notes = []
    for key, _, label, _ in CLASSES:
        rows = results.get(key)
        if not rows:
            continue
        first = True
        for solver, name in SOLVERS:
            s = summarize(rows, solver, solver, tl)
            cls = f"{label} ({len(rows)})" if first else ""
            first = False
            if s["ran"] == 0:
                what = "licence: refused" if s["refused"] == s["given"] else \
                    "; ".join(f"{f}: {e}" for f, e in s["errors"]) or "not run"
                lines.append(f"| {cls} | {name} | {what} | | | | |")
                continue
            proved_txt = f'{s["proved"]}/{s["given"]}'
            extra = []
            if s["presolved"]:
                extra.append("our presolved problem" if s["presolved"] == s["ran"]
                             else f'{s["presolved"]} on our presolved problem')
            if s["refused"]:
                extra.append(f'{s["refused"]} refused by the licence' +
                             (" even presolved" if s["presolved"] else ""))
            if s["errors"]:
                extra.append(f'{len(s["errors"])} errors')
            if extra:
                proved_txt += " (" + ", ".join(extra) + ")"
            worst = fmt_time(s["worst_s"])
            if s["worst_unsolved"]:
                worst = f"{worst} (limit)"
            nodes = "-" if s["median_nodes"] is None else f'{s["median_nodes"]:g}'
            same = "" if solver == "ours" else \
                f'{s["agree"]}/{s["compared"]}' if s["compared"] else "-"
            lines.append(f'| {cls} | {name} | {proved_txt} | {fmt_time(s["median_s"])} | '
                         f'{worst} | {nodes} | {same} |')
            for f, a, b in s.get("disagree", []):
                notes.append(f"- {label}: {f}: ours {a:.10g}, {name} {b:.10g} "
                             f"(relative {(b - a) / max(1.0, abs(a)):.2e})")
    return "\n".join(lines), notes


def ratios(results):
    """Per class: CPLEX time / ours time on the instances both proved optimal."""
    out = []
    for key, _, label, _ in CLASSES:
        rows = results.get(key) or []
        both = [(row["ours"]["time_s"], row["cplex"]["time_s"]) for row in rows
                if proved("ours", row["ours"]) and proved("cplex", row["cplex"])]
        if not both:
            out.append(f"- {label}: no instance proved by both ours and CPLEX")
            continue
        r = [c / o for o, c in both]
        med_o = statistics.median(o for o, _ in both)
        med_c = statistics.median(c for _, c in both)
        out.append(f"- {label}: {len(both)} instances proved by both; CPLEX / ours per instance "
                   f"median {statistics.median(r):.2f}, smallest {min(r):.2f}; "
                   f"medians {fmt_time(med_c)} / {fmt_time(med_o)} = {med_c / med_o:.2f}")
    return out


def cross_form(results):
    """Per mission step: the optimum of the condensed and of the sparse file, each as proved by
    any solver (ours first), with who proved it."""
    def best(row):
        for solver, _ in SOLVERS:
            if proved(solver, row[solver]):
                return solver, row[solver]["objective"]
        return None
    cond = {os.path.basename(r["file"]): best(r) for r in results.get("condensed", [])}
    out = []
    for r in results.get("sparse", []):
        b = os.path.basename(r["file"])
        c, s = cond.get(b), best(r)
        if c and s:
            out.append((b, c, s))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dir", required=True)
    ap.add_argument("--hysc", default="target/release/hysc")
    ap.add_argument("--time-limit", type=float, default=10.0)
    ap.add_argument("--summarize", action="store_true",
                    help="print the table of DIR/results.json without solving")
    a = ap.parse_args()
    tl = a.time_limit
    results = {}
    raw = os.path.join(a.dir, "results.json")
    t_start = time.time()
    if a.summarize:
        with open(raw) as fh:
            results = json.load(fh)
    for key, sub, label, _ in [] if a.summarize else CLASSES:
        files = sorted(glob.glob(os.path.join(a.dir, sub, "*.lp")))
        if not files:
            continue
        rows = []
        for f in files:
            pre = os.path.join(a.dir, "presolved", sub, os.path.basename(f))
            row = {"class": key, "file": f,
                   "ours": rp.ours(f, a.hysc, tl),
                   "cplex": licence_limited("cplex", f, pre, tl),
                   "gurobi": licence_limited("gurobi", f, pre, tl),
                   "scip": rp.scip(f, tl)}
            rows.append(row)
            results[key] = rows
            with open(raw, "w") as fh:
                json.dump(results, fh, indent=1)
            print(f'{label:24} {os.path.basename(f):24} ours {rp.fmt(row["ours"]):>24} '
                  f'CPLEX {rp.fmt(row["cplex"]):>24} Gurobi {rp.fmt(row["gurobi"]):>24} '
                  f'SCIP {rp.fmt(row["scip"]):>24}', file=sys.stderr, flush=True)
    md, notes = table(results, tl)
    print(md)
    print()
    print(f"Time limit {tl:g} s per solve, one thread, relative gap 1e-6 everywhere; times are "
          "solve times without reading the file.")
    print()
    print("Ours against CPLEX:")
    print("\n".join(ratios(results)))
    if notes:
        print()
        print("Objectives that differ from ours (both proved optimal):")
        print("\n".join(notes))
    diffs = cross_form(results)
    if diffs:
        d = [s[1] - c[1] for _, c, s in diffs]
        print()
        print(f"Sparse minus condensed optimum of the same step ({len(d)} steps proved in both "
              f"forms by some solver): median {statistics.median(d):.3g}, range "
              f"[{min(d):.3g}, {max(d):.3g}] (the sparse objective holds 2e-4 gamma^2 more)")
        for b, c, s in diffs:
            print(f"  {b}: condensed {c[1]:.10g} ({c[0]}), sparse {s[1]:.10g} ({s[0]})",
                  file=sys.stderr)
    print(f"\n(raw results: {raw}; {time.time() - t_start:.0f} s of solving)", file=sys.stderr)


if __name__ == "__main__":
    main()
