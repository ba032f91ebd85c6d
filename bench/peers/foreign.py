#!/usr/bin/env python3
"""Write MILPs and MIQPs of common textbook classes as other tools write them, to check `hysc
solve` on files it did not produce (names, sections, scaling, continuous variables). Not run in CI.

Classes, a few seeds each:
- written by SCIP (pyscipopt): multi-dimensional knapsack, set cover, capacitated facility location
  (300 continuous variables, costs in the hundreds; also with its costs times 1e-3 and 1e3), lot
  sizing over 12 and 30 periods (production and stock in [0, inf), big-M set-ups), capacitated
  multi-item lot sizing, fixed-charge network flow, generalized assignment;
- written by Gurobi (gurobipy, its `x[0]` names): hybrid MPC as a YALMIP user poses it (states as
  variables with equality dynamics: a two-mode PWA system with big-M mode logic, a double
  integrator around box obstacles), portfolio with a cardinality limit (factor-model risk),
  best-subset regression (big-M), unit commitment (quadratic fuel costs, start-ups);
- the Gurobi files again as CPLEX writes them (`cplex/`, from Gurobi's MPS) and as HiGHS writes
  them (`highs/`), when those packages are present.

Setup: the venv of run_peers.py. Usage:
    bench/peers/.venv/bin/python bench/peers/foreign.py OUT_DIR
    bench/peers/.venv/bin/python bench/peers/run_peers.py OUT_DIR/scip OUT_DIR/gurobi ...
"""

import math
import os
import random
import sys


def scip_models():
    import pyscipopt as ps

    def model():
        m = ps.Model()
        m.hideOutput()
        return m

    def knap(seed, n=40, k=5):
        r, m = random.Random(seed), model()
        x = [m.addVar(f"x{i}", vtype="B") for i in range(n)]
        for c in range(k):
            w = [r.randint(5, 60) for _ in range(n)]
            m.addCons(ps.quicksum(w[i] * x[i] for i in range(n)) <= sum(w) // 2, name=f"c{c}")
        p = [r.randint(10, 100) for _ in range(n)]
        m.setObjective(ps.quicksum(p[i] * x[i] for i in range(n)), "maximize")
        return m

    def cover(seed, rows=50, n=100):
        r, m = random.Random(seed), model()
        x = [m.addVar(f"x{j}", vtype="B") for j in range(n)]
        for i in range(rows):
            m.addCons(
                ps.quicksum(x[j] for j in r.sample(range(n), r.randint(3, 8))) >= 1, name=f"r{i}"
            )
        m.setObjective(ps.quicksum(r.randint(1, 20) * x[j] for j in range(n)))
        return m

    def facility(seed, scale=1.0, F=10, C=30):
        r, m = random.Random(seed), model()
        y = [m.addVar(f"y{f}", vtype="B") for f in range(F)]
        x = {(f, c): m.addVar(f"x{f}_{c}", lb=0, ub=1) for f in range(F) for c in range(C)}
        d = [r.randint(5, 35) for _ in range(C)]
        cap = [r.randint(80, 160) for _ in range(F)]
        fixed = [r.randint(200, 600) for _ in range(F)]
        pf = [(r.random(), r.random()) for _ in range(F)]
        pc = [(r.random(), r.random()) for _ in range(C)]

        def cost(f, c):
            return 10 * d[c] * ((pf[f][0] - pc[c][0]) ** 2 + (pf[f][1] - pc[c][1]) ** 2) ** 0.5

        for c in range(C):
            m.addCons(ps.quicksum(x[f, c] for f in range(F)) == 1, name=f"dem{c}")
        for f in range(F):
            m.addCons(
                ps.quicksum(d[c] * x[f, c] for c in range(C)) <= cap[f] * y[f], name=f"cap{f}"
            )
            for c in range(C):
                m.addCons(x[f, c] <= y[f], name=f"vub{f}_{c}")
        m.setObjective(
            scale
            * (
                ps.quicksum(fixed[f] * y[f] for f in range(F))
                + ps.quicksum(cost(f, c) * x[f, c] for f in range(F) for c in range(C))
            )
        )
        return m

    def lotsize(seed, T=12):
        r, m = random.Random(seed), model()
        x = [m.addVar(f"x{t}", lb=0) for t in range(T)]
        s = [m.addVar(f"s{t}", lb=0) for t in range(T)]
        y = [m.addVar(f"y{t}", vtype="B") for t in range(T)]
        d = [r.randint(10, 90) for _ in range(T)]
        for t in range(T):
            m.addCons((s[t - 1] if t > 0 else 0) + x[t] - s[t] == d[t], name=f"bal{t}")
            m.addCons(x[t] <= sum(d) * y[t], name=f"su{t}")
        m.setObjective(
            ps.quicksum(
                r.randint(100, 400) * y[t] + r.randint(1, 5) * x[t] + r.randint(1, 3) * s[t]
                for t in range(T)
            )
        )
        return m

    def lotsize_cap(seed, T=15, items=3):
        # multi-item, a shared capacity per period, set-up big-Ms min(capacity, demand left)
        r, m = random.Random(seed), model()
        cap = [r.randint(80, 140) for _ in range(T)]
        x, s, y = {}, {}, {}
        for i in range(items):
            d = [r.randint(0, 40) for _ in range(T)]
            for t in range(T):
                x[i, t] = m.addVar(f"x{i}_{t}", lb=0)
                s[i, t] = m.addVar(f"s{i}_{t}", lb=0)
                y[i, t] = m.addVar(f"y{i}_{t}", vtype="B")
                prev = s[i, t - 1] if t > 0 else 0
                m.addCons(prev + x[i, t] - s[i, t] == d[t], name=f"bal{i}_{t}")
                m.addCons(x[i, t] <= min(cap[t], sum(d[t:])) * y[i, t], name=f"su{i}_{t}")
        for t in range(T):
            m.addCons(ps.quicksum(x[i, t] for i in range(items)) <= cap[t], name=f"cap{t}")
        m.setObjective(ps.quicksum(r.randint(50, 200) * y[k] + r.randint(1, 3) * s[k] for k in y))
        return m

    def fixed_charge_network(seed, nodes=10, arcs=30):
        # flows x <= u y on arcs with fixed costs, four commodities' worth of supplies
        r, m = random.Random(seed), model()
        a = set()
        while len(a) < arcs:
            i, j = r.randrange(nodes), r.randrange(nodes)
            if i != j:
                a.add((i, j))
        a |= {(i, i + 1) for i in range(nodes - 1)}
        a = sorted(a)
        bal = [0] * nodes
        for _ in range(4):
            src, dst, q = r.randrange(nodes), r.randrange(nodes), r.randint(5, 20)
            bal[src] += q
            bal[dst] -= q
        x, y = {}, {}
        for i, j in a:
            u = r.randint(15, 60)
            x[i, j] = m.addVar(f"x_{i}_{j}", lb=0, ub=u)
            y[i, j] = m.addVar(f"y_{i}_{j}", vtype="B")
            m.addCons(x[i, j] <= u * y[i, j], name=f"vub_{i}_{j}")
        for v in range(nodes):
            out = ps.quicksum(x[e] for e in a if e[0] == v)
            m.addCons(out - ps.quicksum(x[e] for e in a if e[1] == v) == bal[v], name=f"node{v}")
        m.setObjective(ps.quicksum(r.randint(1, 5) * x[e] + r.randint(20, 80) * y[e] for e in a))
        return m

    def assignment(seed, agents=5, tasks=15):
        # generalized assignment: each task to one agent within the agents' capacities
        r, m = random.Random(seed), model()
        x = {(i, j): m.addVar(f"x{i}_{j}", vtype="B") for i in range(agents) for j in range(tasks)}
        w = {k: r.randint(5, 25) for k in x}
        for j in range(tasks):
            m.addCons(ps.quicksum(x[i, j] for i in range(agents)) == 1, name=f"as{j}")
        for i in range(agents):
            load = ps.quicksum(w[i, j] * x[i, j] for j in range(tasks))
            m.addCons(
                load <= int(0.8 * sum(w[i, j] for j in range(tasks)) / agents) + 10, name=f"cap{i}"
            )
        m.setObjective(ps.quicksum(r.randint(10, 50) * x[k] for k in x))
        return m

    for s in range(3):
        yield f"knap{s}", knap(s)
        yield f"cover{s}", cover(s)
        yield f"facility{s}", facility(s)
        yield f"lotsize{s}", lotsize(s)
        yield f"lotsize30_{s}", lotsize(s, T=30)
        yield f"lotsize_cap{s}", lotsize_cap(s)
        yield f"fcnetwork{s}", fixed_charge_network(s)
        yield f"assignment{s}", assignment(s)
    yield "facility0_costs_1e-3", facility(0, 1e-3)
    yield "facility0_costs_1e3", facility(0, 1e3)


def gurobi_models():
    import gurobipy as gp
    from gurobipy import GRB

    env = gp.Env(empty=True)
    env.setParam("OutputFlag", 0)
    env.start()

    def portfolio(seed, n=25, K=5):
        r, m = random.Random(seed), gp.Model(env=env)
        x = m.addVars(n, lb=0, ub=1, name="w")
        z = m.addVars(n, vtype=GRB.BINARY, name="z")
        F = [[r.gauss(0, 1) for _ in range(3)] for _ in range(n)]
        mu = [r.uniform(0.02, 0.15) for _ in range(n)]
        m.addConstr(x.sum() == 1, "budget")
        m.addConstr(z.sum() <= K, "card")
        for i in range(n):
            m.addConstr(x[i] <= z[i], f"l{i}")
            m.addConstr(x[i] >= 0.05 * z[i], f"m{i}")
        m.addConstr(gp.quicksum(mu[i] * x[i] for i in range(n)) >= 0.09, "ret")
        f = m.addVars(3, lb=-GRB.INFINITY, name="f")
        for k in range(3):
            m.addConstr(f[k] == gp.quicksum(F[i][k] * x[i] for i in range(n)), f"fac{k}")
        m.setObjective(
            gp.quicksum(f[k] * f[k] for k in range(3))
            + gp.quicksum(0.1 * x[i] * x[i] for i in range(n))
        )
        return m

    def subset(seed, n=20, p=40, k=4):
        r, m = random.Random(seed), gp.Model(env=env)
        X = [[r.gauss(0, 1) for _ in range(n)] for _ in range(p)]
        beta = [0.0] * n
        for j in r.sample(range(n), k):
            beta[j] = r.uniform(1, 3) * r.choice([-1, 1])
        y = [sum(X[i][j] * beta[j] for j in range(n)) + r.gauss(0, 0.5) for i in range(p)]
        b = m.addVars(n, lb=-10, ub=10, name="b")
        z = m.addVars(n, vtype=GRB.BINARY, name="z")
        res = m.addVars(p, lb=-GRB.INFINITY, name="r")
        for i in range(p):
            m.addConstr(res[i] == y[i] - gp.quicksum(X[i][j] * b[j] for j in range(n)), f"res{i}")
        for j in range(n):
            m.addConstr(b[j] <= 10 * z[j], f"u{j}")
            m.addConstr(b[j] >= -10 * z[j], f"d{j}")
        m.addConstr(z.sum() <= k, "k")
        m.setObjective(gp.quicksum(res[i] * res[i] for i in range(p)))
        return m

    def uc(seed, G=5, T=8):
        r, m = random.Random(seed), gp.Model(env=env)
        D = [r.uniform(150, 350) for _ in range(T)]
        pmax = [r.uniform(60, 150) for _ in range(G)]
        a = [r.uniform(0.002, 0.02) for _ in range(G)]
        b = [r.uniform(10, 30) for _ in range(G)]
        fc = [r.uniform(50, 200) for _ in range(G)]
        su = [r.uniform(50, 300) for _ in range(G)]
        p = m.addVars(G, T, lb=0, name="p")
        u = m.addVars(G, T, vtype=GRB.BINARY, name="u")
        s = m.addVars(G, T, vtype=GRB.BINARY, name="s")
        for t in range(T):
            m.addConstr(p.sum("*", t) == D[t], f"dem{t}")
            for g in range(G):
                m.addConstr(p[g, t] <= pmax[g] * u[g, t], f"mx{g}_{t}")
                m.addConstr(p[g, t] >= 0.3 * pmax[g] * u[g, t], f"mn{g}_{t}")
                m.addConstr(s[g, t] >= u[g, t] - (u[g, t - 1] if t > 0 else 0), f"su{g}_{t}")
        m.setObjective(
            gp.quicksum(
                a[g] * p[g, t] * p[g, t] + b[g] * p[g, t] + fc[g] * u[g, t] + su[g] * s[g, t]
                for g in range(G)
                for t in range(T)
            )
        )
        return m

    def pwa_mpc(seed, N=10):
        r = random.Random(seed)
        m = gp.Model(env=env)
        th = 0.3
        A1 = [[0.8 * math.cos(th), -0.8 * math.sin(th)], [0.8 * math.sin(th), 0.8 * math.cos(th)]]
        A2 = [
            [0.8 * math.cos(-th), -0.8 * math.sin(-th)],
            [0.8 * math.sin(-th), 0.8 * math.cos(-th)],
        ]
        B = [0, 1]
        M = 40
        x = m.addVars(N + 1, 2, lb=-10, ub=10, name="x")
        u = m.addVars(N, lb=-1, ub=1, name="u")
        d = m.addVars(N, vtype=GRB.BINARY, name="d")
        z1 = m.addVars(N, 2, lb=-20, ub=20, name="z1")
        z2 = m.addVars(N, 2, lb=-20, ub=20, name="z2")
        x0 = [r.uniform(-8, 8), r.uniform(-8, 8)]
        for i in range(2):
            m.addConstr(x[0, i] == x0[i], f"init{i}")
        for k in range(N):
            # d=1 <-> x1 >= 0
            m.addConstr(x[k, 0] >= -M * (1 - d[k]), f"da{k}")
            m.addConstr(x[k, 0] <= M * d[k] - 1e-6, f"db{k}")
            for i in range(2):
                f1 = gp.quicksum(A1[i][j] * x[k, j] for j in range(2)) + B[i] * u[k]
                f2 = gp.quicksum(A2[i][j] * x[k, j] for j in range(2)) + B[i] * u[k]
                m.addConstr(z1[k, i] <= M * d[k], f"z1u{k}_{i}")
                m.addConstr(z1[k, i] >= -M * d[k], f"z1l{k}_{i}")
                m.addConstr(z1[k, i] <= f1 + M * (1 - d[k]), f"z1a{k}_{i}")
                m.addConstr(z1[k, i] >= f1 - M * (1 - d[k]), f"z1b{k}_{i}")
                m.addConstr(z2[k, i] <= M * (1 - d[k]), f"z2u{k}_{i}")
                m.addConstr(z2[k, i] >= -M * (1 - d[k]), f"z2l{k}_{i}")
                m.addConstr(z2[k, i] <= f2 + M * d[k], f"z2a{k}_{i}")
                m.addConstr(z2[k, i] >= f2 - M * d[k], f"z2b{k}_{i}")
                m.addConstr(x[k + 1, i] == z1[k, i] + z2[k, i], f"dyn{k}_{i}")
        m.setObjective(
            gp.quicksum(x[k, i] * x[k, i] for k in range(1, N + 1) for i in range(2))
            + gp.quicksum(0.1 * u[k] * u[k] for k in range(N))
        )
        return m

    def obstacle_mpc(seed, N=8, nobs=3):
        r = random.Random(seed)
        m = gp.Model(env=env)
        p = m.addVars(N + 1, 2, lb=-50, ub=50, name="p")
        v = m.addVars(N + 1, 2, lb=-5, ub=5, name="v")
        a = m.addVars(N, 2, lb=-1, ub=1, name="a")
        p0 = [r.uniform(-20, -10), r.uniform(-5, 5)]
        goal = [15, r.uniform(-3, 3)]
        for i in range(2):
            m.addConstr(p[0, i] == p0[i], f"p0{i}")
            m.addConstr(v[0, i] == 0, f"v0{i}")
        for k in range(N):
            for i in range(2):
                m.addConstr(p[k + 1, i] == p[k, i] + v[k, i] + 0.5 * a[k, i], f"pd{k}_{i}")
                m.addConstr(v[k + 1, i] == v[k, i] + a[k, i], f"vd{k}_{i}")
        obs = [(r.uniform(-8, 8), r.uniform(-4, 4), r.uniform(2, 4)) for _ in range(nobs)]
        M = 200
        for o, (cx, cy, h) in enumerate(obs):
            for k in range(1, N + 1):
                b = m.addVars(4, vtype=GRB.BINARY, name=f"b{o}_{k}")
                m.addConstr(p[k, 0] <= cx - h + M * (1 - b[0]), f"o{o}_{k}_0")
                m.addConstr(p[k, 0] >= cx + h - M * (1 - b[1]), f"o{o}_{k}_1")
                m.addConstr(p[k, 1] <= cy - h + M * (1 - b[2]), f"o{o}_{k}_2")
                m.addConstr(p[k, 1] >= cy + h - M * (1 - b[3]), f"o{o}_{k}_3")
                m.addConstr(b.sum() >= 1, f"o{o}_{k}_or")
        m.setObjective(
            gp.quicksum(
                (p[k, i] - goal[i]) * (p[k, i] - goal[i]) for k in range(1, N + 1) for i in range(2)
            )
            + gp.quicksum(a[k, i] * a[k, i] for k in range(N) for i in range(2))
        )
        return m

    for s in range(3):
        yield f"pwa_mpc{s}", pwa_mpc(s)
        yield f"obstacle_mpc{s}", obstacle_mpc(s)
        yield f"portfolio{s}", portfolio(s)
        yield f"subset{s}", subset(s)
        yield f"uc{s}", uc(s)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    for d in ("scip", "gurobi", "cplex", "highs"):
        os.makedirs(os.path.join(out, d), exist_ok=True)
    try:
        for name, m in scip_models():
            m.writeProblem(os.path.join(out, "scip", name + ".lp"), verbose=False)
    except ImportError:
        print("pyscipopt missing: no SCIP files")
    try:
        gurobi = list(gurobi_models())
    except ImportError:
        gurobi = []
        print("gurobipy missing: no Gurobi files")
    for name, m in gurobi:
        m.write(os.path.join(out, "gurobi", name + ".lp"))
        mps = os.path.join(out, "gurobi", name + ".mps")
        m.write(mps)
        try:
            import cplex

            c = cplex.Cplex()
            for stream in (
                c.set_log_stream,
                c.set_results_stream,
                c.set_warning_stream,
                c.set_error_stream,
            ):
                stream(None)
            c.read(mps)
            c.write(os.path.join(out, "cplex", name + ".lp"))
        except ImportError:
            pass
        try:
            import highspy

            h = highspy.Highs()
            h.setOptionValue("output_flag", False)
            h.readModel(mps)
            h.writeModel(os.path.join(out, "highs", name + ".lp"))
        except ImportError:
            pass
        os.remove(mps)
    print(f"written under {out}/")


if __name__ == "__main__":
    main()
