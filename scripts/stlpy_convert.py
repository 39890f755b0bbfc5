#!/usr/bin/env python3
"""stlpy's benchmarks as stackstl problems, and stlpy's own MILP on HiGHS beside them.

Needs the `stlpy` package (and scipy for `highs`), e.g. in a venv:
    python3 -m venv /var/tmp/stlpy-venv && /var/tmp/stlpy-venv/bin/pip install stlpy scipy

    stlpy_convert.py convert BENCH --T N [--pairs K] [--dwell D] -o FILE.toml
        writes a plain-synthesis stackstl problem (no follower) from stlpy's benchmark
        BENCH (reach_avoid, narrow_passage, either_or, multitarget, door_puzzle) with the
        double integrator, the initial state and the state and input bounds of stlpy's
        examples/BENCH.py, horizon N (stlpy's T). Cost: J = -rho (the examples' quadratic
        state/input costs have no stackstl counterpart; robustness is what is compared).
    stlpy_convert.py check FILE.toml CERT.json
        stlpy's robustness function on the certificate's plan, replayed in floating point
        with stlpy's system, against the certificate's exact worst-case robustness
        (a plain certificate's worst case is its one play); exit 1 if they differ by > 1e-6.
    stlpy_convert.py highs BENCH --T N ... [--time-limit S] [--least-violating]
        stlpy's own MICP encoding (GurobiMICPSolver's: a binary per predicate and time,
        big-M = 1000, rho >= 0 (dropped with --least-violating), objective -rho) built for
        scipy.optimize.milp, which is HiGHS; prints JSON {"status", "rho", "solve_s", ...}.

The formula is read from stlpy's STLTree exactly as stlpy evaluates it: each node is a
conjunction or disjunction of sub-formulas at given time offsets; a run of offsets
a..b of one sub-formula is written `G[a,b]` / `F[a,b]`, a single offset k as `F[k,k]`
(at t + k), and a sub-formula used more than once becomes a region. stlpy's `until`
is such a tree already (its left operand is required at t1 .. t'-1, not at the
switching step t'), so it is carried over exactly, never through stackstl's `U`.
Numbers are the shortest decimals of stlpy's floats (`repr`), read exactly by stackstl.
"""

import argparse
import json
import sys
import time
from fractions import Fraction

import numpy as np

# The examples' settings (stlpy/examples/*.py): x0, input box, state box.
BOX = {"u": (-0.5, 0.5), "x": ([0.0, 0.0, -1.0, -1.0], [10.0, 10.0, 1.0, 1.0])}
EXAMPLES = {
    "reach_avoid": dict(x0=[1.0, 2.0, 0, 0], **BOX),
    "narrow_passage": dict(x0=[3.0, 3.6, 0, 0], **BOX),
    "either_or": dict(x0=[2.0, 2.0, 0, 0], **BOX),
    "multitarget": dict(x0=[5.0, 2.0, 0, 0], **BOX),
    "door_puzzle": dict(x0=[6.0, 1.0, 0, 0], u=(-0.5, 0.5),
                        x=([0.0, 0.0, -2.0, -2.0], [15.0, 10.0, 2.0, 2.0])),
}
STATE = ["px", "py", "vx", "vy"]
INPUTS = ["ux", "uy"]


def scenario(args):
    from stlpy import benchmarks as B
    T = args.T
    if args.bench == "reach_avoid":
        return B.ReachAvoid((7, 8, 8, 9), (3, 5, 4, 6), T)
    if args.bench == "narrow_passage":
        return B.NarrowPassage(T)
    if args.bench == "either_or":
        return B.EitherOr((7, 8, 8, 9), (1, 2, 6, 7), (7, 8, 4.5, 5.5), (3, 5, 4, 6), T, args.dwell)
    if args.bench == "multitarget":
        return B.RandomMultitarget(1, 5, 2, T, seed=0)
    if args.bench == "door_puzzle":
        return B.DoorPuzzle(T, args.pairs)
    raise SystemExit(f"unknown benchmark {args.bench}")


def dec(x):
    """The shortest decimal of a float (exact for stackstl), as a TOML string."""
    x = float(x)
    if x == int(x):
        return str(int(x))
    return '"%s"' % repr(x)


def num(x):
    x = float(x)
    return str(int(x)) if x == int(x) else repr(x)


class Writer:
    """STLTree -> stackstl formula text, shared sub-trees as regions."""

    def __init__(self, spec):
        from stlpy.STL import LinearPredicate
        self.Pred = LinearPredicate
        self.uses = {}
        self.count(spec)
        self.regions = {}  # id -> (name, text)
        self.order = []

    def count(self, f):
        self.uses[id(f)] = self.uses.get(id(f), 0) + 1
        if self.uses[id(f)] == 1 and not isinstance(f, self.Pred):
            for g in f.subformula_list:
                self.count(g)

    def atom(self, p):
        a = p.a.reshape(-1)
        if np.any(a[4:] != 0):
            raise SystemExit("a predicate reads inputs: not supported by stackstl's atoms")
        terms = []
        for i, c in enumerate(a[:4]):
            if c == 0:
                continue
            terms.append(("- " if c < 0 else "+ ") + (STATE[i] if abs(c) == 1 else f"{num(abs(c))}*{STATE[i]}"))
        lhs = " ".join(terms).lstrip("+ ")
        if lhs.startswith("- "):
            lhs = "-" + lhs[2:]
        return f"{lhs} >= {num(p.b[0])}"

    def text(self, f, top=False):
        if not top and self.uses.get(id(f), 0) > 1:
            if id(f) not in self.regions:
                body = self.body(f)
                name = f"S{len(self.regions) + 1}"
                self.regions[id(f)] = (name, body)
                self.order.append(id(f))
            return self.regions[id(f)][0]
        return self.body(f)

    def body(self, f):
        if isinstance(f, self.Pred):
            return self.atom(f)
        conj = f.combination_type == "and"
        op, temporal = (" & ", "G") if conj else (" | ", "F")
        parts = []
        subs, steps = f.subformula_list, f.timesteps
        i = 0
        while i < len(subs):
            j = i
            while j + 1 < len(subs) and subs[j + 1] is subs[i] and steps[j + 1] == steps[j] + 1:
                j += 1
            inner = self.text(subs[i])
            if j > i:
                parts.append(f"{temporal}[{steps[i]},{steps[j]}] ({inner})")
            elif steps[i] == 0:
                parts.append(f"({inner})")
            else:
                parts.append(f"F[{steps[i]},{steps[i]}] ({inner})")
            i = j + 1
        if len(parts) == 1:
            return parts[0]
        return op.join(parts)


def convert(args):
    sc = scenario(args)
    spec = sc.GetSpecification()
    sysm = sc.GetSystem()
    ex = EXAMPLES[args.bench]
    w = Writer(spec)
    top = w.text(spec, top=True)
    A = sysm.A
    B = sysm.B
    label = f"{args.bench}, T = {args.T}" + (f", {args.pairs} pairs" if args.bench == "door_puzzle" else "") \
        + (f", dwell {args.dwell}" if args.bench == "either_or" else "")
    out = []
    out.append(f'name = "stlpy-{args.bench.replace("_", "-")}-t{args.T}"')
    out.append('description = """stlpy benchmark ' + label + ' (written by scripts/stlpy_convert.py from stlpy\'s')
    out.append("STLTree: each node a conjunction or disjunction of sub-formulas at time offsets; stlpy's until is")
    out.append("such a tree, so it is carried over exactly (its left operand is not required at the switching step).")
    out.append("Double integrator, x0, input and state bounds of stlpy's examples; plain synthesis (no follower);")
    out.append('cost -rho. Expected: EXPECTED"""')
    out.append(f"horizon = {args.T}")
    out.append("")
    out.append("[system]")
    out.append("state = [" + ", ".join(f'"{s}"' for s in STATE) + "]")
    out.append("leader_inputs = [" + ", ".join(f'"{s}"' for s in INPUTS) + "]")
    out.append("A = [" + ", ".join("[" + ", ".join(dec(v) for v in row) + "]" for row in A) + "]")
    out.append("B_leader = [" + ", ".join("[" + ", ".join(dec(v) for v in row) + "]" for row in B) + "]")
    out.append("initial = [" + ", ".join(dec(v) for v in ex["x0"]) + "]")
    out.append("")
    out.append("[bounds]")
    lo, hi = ex["x"]
    out.append("state = { " + ", ".join(f"{s} = [{dec(l)}, {dec(h)}]" for s, l, h in zip(STATE, lo, hi)) + " }")
    ul, uh = ex["u"]
    out.append("leader = { " + ", ".join(f"{s} = [{dec(ul)}, {dec(uh)}]" for s in INPUTS) + " }")
    out.append("")
    out.append("[regions]")
    for k in w.order:
        name, body = w.regions[k]
        out.append(f'{name} = "{body}"')
    out.append("")
    out.append("[leader]")
    out.append(f'spec = "{top}"')
    text = "\n".join(out) + "\n"
    if args.expected:
        text = text.replace("EXPECTED", args.expected)
    with open(args.output, "w") as fh:
        fh.write(text)


def frac(s):
    return float(Fraction(s))


def check(args):
    import tomllib
    with open(args.problem, "rb") as fh:
        prob = tomllib.load(fh)
    with open(args.cert) as fh:
        cert = json.load(fh)
    name = prob["name"]  # stlpy-BENCH-tN
    bench = name[len("stlpy-"):name.rindex("-t")].replace("-", "_")
    ns = argparse.Namespace(bench=bench, T=prob["horizon"], pairs=2, dwell=5)
    desc = prob.get("description", "")
    if "pairs" in desc:
        ns.pairs = int(desc.split(" pairs")[0].split(", ")[-1])
    if "dwell" in desc:
        ns.dwell = int(desc.split("dwell ")[1].split(" ")[0].rstrip(")"))
    sc = scenario(ns)
    spec = sc.GetSpecification()
    sysm = sc.GetSystem()
    lv = cert.get("least_violating")
    src = cert if cert.get("leader_plan") else (lv or {})
    plan = src.get("leader_plan")
    if plan is None:
        print(json.dumps({"checked": False, "why": "no plan"}))
        return 0
    exact = frac(src["worst_case"]["leader_robustness"])
    x = np.array([float(v) for v in EXAMPLES[bench]["x0"]])
    T = prob["horizon"]
    y = np.zeros((6, T + 1))
    for t in range(T + 1):
        u = np.array([frac(v) for v in plan[t]]) if t < T else np.zeros(2)
        y[:, t] = sysm.C @ x + sysm.D @ u
        x = sysm.A @ x + sysm.B @ u
    rho = float(spec.robustness(y, 0)[0])
    ok = abs(rho - exact) <= 1e-6
    print(json.dumps({"checked": True, "stlpy_rho": rho, "exact_rho": exact, "agree": ok}))
    return 0 if ok else 1


def highs(args):
    from scipy.optimize import milp, LinearConstraint, Bounds
    from scipy.sparse import lil_matrix
    from stlpy.STL import LinearPredicate
    sc = scenario(args)
    spec = sc.GetSpecification()
    sysm = sc.GetSystem()
    ex = EXAMPLES[args.bench]
    T = args.T + 1
    n, m, p = sysm.n, sysm.m, sysm.p
    M = 1000.0
    cols = []  # (lo, hi, integer)
    rows = []  # (coefs dict, lo, hi)

    def col(lo, hi, integer=False):
        cols.append((lo, hi, integer))
        return len(cols) - 1
    x = [[col(-np.inf, np.inf) for _ in range(T)] for _ in range(n)]
    u = [[col(-np.inf, np.inf) for _ in range(T)] for _ in range(m)]
    y = [[col(-np.inf, np.inf) for _ in range(T)] for _ in range(p)]
    # AddRobustnessConstraint(rho_min=0); without it (--least-violating) rho is free
    rho = col(-np.inf if args.least_violating else 0.0, np.inf)
    for i in range(n):
        rows.append(({x[i][0]: 1.0}, ex["x0"][i], ex["x0"][i]))
    for t in range(T):
        if t < T - 1:
            for i in range(n):
                c = {x[i][t + 1]: 1.0}
                for j in range(n):
                    if sysm.A[i, j]:
                        c[x[j][t]] = c.get(x[j][t], 0) - sysm.A[i, j]
                for j in range(m):
                    if sysm.B[i, j]:
                        c[u[j][t]] = c.get(u[j][t], 0) - sysm.B[i, j]
                rows.append((c, 0.0, 0.0))
        for i in range(p):
            c = {y[i][t]: 1.0}
            for j in range(n):
                if sysm.C[i, j]:
                    c[x[j][t]] = c.get(x[j][t], 0) - sysm.C[i, j]
            for j in range(m):
                if sysm.D[i, j]:
                    c[u[j][t]] = c.get(u[j][t], 0) - sysm.D[i, j]
            rows.append((c, 0.0, 0.0))
        # AddControlBounds / AddStateBounds: every t in range(T)
        for j in range(m):
            rows.append(({u[j][t]: 1.0}, ex["u"][0], ex["u"][1]))
        for i in range(n):
            rows.append(({x[i][t]: 1.0}, ex["x"][0][i], ex["x"][1][i]))

    def sub(f, z, t):
        if isinstance(f, LinearPredicate):
            # a.y - b + (1 - z) M >= rho, z binary
            c = {y[k][t]: float(f.a[k, 0]) for k in range(p) if f.a[k, 0]}
            c[z] = c.get(z, 0) - M
            c[rho] = c.get(rho, 0) - 1.0
            rows.append((c, float(f.b[0]) - M, np.inf))
            cols[z] = (0.0, 1.0, True)
            return
        zs = []
        for g, k in zip(f.subformula_list, f.timesteps):
            zk = col(0.0, 1.0)
            sub(g, zk, t + k)
            zs.append(zk)
        if f.combination_type == "and":
            for zk in zs:
                rows.append(({zk: 1.0, z: -1.0}, 0.0, np.inf))
        else:
            c = {zk: 1.0 for zk in zs}
            c[z] = c.get(z, 0) - 1.0
            rows.append((c, 0.0, np.inf))
    z0 = col(1.0, 1.0)
    t0 = time.perf_counter()
    sub(spec, z0, 0)
    A = lil_matrix((len(rows), len(cols)))
    lo = np.empty(len(rows))
    hi = np.empty(len(rows))
    for r, (c, l, h) in enumerate(rows):
        for k, v in c.items():
            A[r, k] = v
        lo[r], hi[r] = l, h
    cost = np.zeros(len(cols))
    cost[rho] = -1.0
    integrality = np.array([1 if c[2] else 0 for c in cols])
    bounds = Bounds([c[0] for c in cols], [c[1] for c in cols])
    built = time.perf_counter() - t0
    t1 = time.perf_counter()
    res = milp(cost, constraints=LinearConstraint(A.tocsr(), lo, hi), integrality=integrality,
               bounds=bounds, options={"time_limit": args.time_limit, "disp": False})
    solve = time.perf_counter() - t1
    print(json.dumps({"status": res.status, "message": res.message,
                      "rho": (None if res.x is None else float(res.x[rho])),
                      "binaries": int(integrality.sum()), "build_s": round(built, 3),
                      "solve_s": round(solve, 3)}))
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sp = ap.add_subparsers(dest="cmd", required=True)
    for name in ("convert", "highs"):
        s = sp.add_parser(name)
        s.add_argument("bench", choices=sorted(EXAMPLES))
        s.add_argument("--T", type=int, required=True)
        s.add_argument("--pairs", type=int, default=2)
        s.add_argument("--dwell", type=int, default=5)
        if name == "convert":
            s.add_argument("-o", "--output", required=True)
            s.add_argument("--expected", default=None)
        else:
            s.add_argument("--time-limit", type=float, default=300.0)
            s.add_argument("--least-violating", action="store_true",
                           help="drop stlpy's rho >= 0 constraint (maximize rho, negative or not)")
    s = sp.add_parser("check")
    s.add_argument("problem")
    s.add_argument("cert")
    args = ap.parse_args()
    return {"convert": convert, "check": check, "highs": highs}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
