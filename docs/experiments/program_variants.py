"""Re-solve dumped conic programs under program-level variants (docs/replan-speed.md).

    mkdir -p /tmp/p && CLDNAV_DUMP_PROGRAMS=/tmp/p cargo run --release -- bench profile
    python -m venv v && v/bin/pip install clarabel scipy numpy
    v/bin/python docs/experiments/program_variants.py /tmp/p/*.json

Each program is solved as dumped and under each variant (best of 2, the planner's settings:
no equilibration, no refinement, tolerances 1e-5); the totals are printed per variant:
interior-point iterations, solver ms, programs not Solved, the largest objective change.

Variants:
- genpow: each rate chain `SOC (r* u, x - a, y - b)`, `Pow_a (rho, 1, u)` folded into one
  generalized power cone `(rho, 1, (x - a) / r*, (y - b) / r*)` with exponents `(a, 1 - a)`,
  `u` dropped;
- bounds: a redundant row `g <= ln(k)` for each exponential cone `(g, 1, k - rho)`;
- scaled: every column whose cost coefficient is at least 5 in magnitude scaled by its inverse;
- symmetric: a timing estimate of a rate surrogate without nonsymmetric cones. Each rate chain
  (SOC, power, exponential cone) is replaced by one row `g <= g0 + dg u . (p - p0)`, the tangent
  of `g = ln(k - (r / r*)^alpha)` at the as-dumped solution `p0`, and a curvature charge
  `|g''| + |g'| / r` per coordinate on the cost's diagonal. The charge is a heuristic, not a
  proven bound, so the variant is not a valid MM surrogate: it only says what the cones cost.
"""

import json
import math
import sys
import time

import clarabel
import numpy as np
import scipy.sparse as sp


def load(path):
    d = json.load(open(path))

    def csc(m):
        return sp.csc_matrix((m["nzval"], m["rowval"], m["colptr"]), shape=(m["m"], m["n"]))

    return csc(d["P"]), np.array(d["q"]), csc(d["A"]), np.array(d["b"]), d["cones"]


def kind(cone):
    ((k, v),) = cone.items()
    return k, v


def rows_of(cone):
    k, v = kind(cone)
    if k in ("ExponentialConeT", "PowerConeT"):
        return 3
    if k == "GenPowerConeT":
        return len(v[0]) + v[1]
    return v


def clarabel_cones(cones):
    make = {
        "ZeroConeT": lambda v: clarabel.ZeroConeT(v),
        "NonnegativeConeT": lambda v: clarabel.NonnegativeConeT(v),
        "SecondOrderConeT": lambda v: clarabel.SecondOrderConeT(v),
        "ExponentialConeT": lambda v: clarabel.ExponentialConeT(),
        "PowerConeT": lambda v: clarabel.PowerConeT(v),
        "GenPowerConeT": lambda v: clarabel.GenPowerConeT(v[0], v[1]),
    }
    return [make[kind(c)[0]](kind(c)[1]) for c in cones]


def settings():
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.equilibrate_enable = False
    s.iterative_refinement_enable = False
    s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = 1e-5
    s.max_iter = 100
    return s


def starts(cones):
    out, r = [], 0
    for c in cones:
        out.append(r)
        r += rows_of(c)
    return out


def copy_cone(ar, b, cone, start, rows, rhs, out):
    """Appends one cone's rows of `ar` (CSR) and `b`, from row `start`, unchanged."""
    for r in range(start, start + rows_of(cone)):
        rows.append(ar.getrow(r))
        rhs.append(b[r])
    out.append(cone)


def genpow(P, q, A, b, cones):
    ar, at = A.tocsr(), starts(cones)
    rows, rhs, out, drop = [], [], [], set()
    i = 0
    while i < len(cones):
        k, v = kind(cones[i])
        s = at[i]
        chain = k == "SecondOrderConeT" and v == 3 and i + 2 < len(cones)
        if chain and kind(cones[i + 1])[0] == "PowerConeT" and kind(cones[i + 2])[0] == "ExponentialConeT":
            p = at[i + 1]
            r0, p2 = ar.getrow(s), ar.getrow(p + 2)
            if r0.nnz == 1 and p2.nnz == 1 and r0.indices[0] == p2.indices[0] and b[s] == 0 and b[p + 2] == 0:
                u, r_star, c_u = r0.indices[0], -r0.data[0], -p2.data[0]
                a = kind(cones[i + 1])[1]
                for r in (p, p + 1):
                    rows.append(ar.getrow(r))
                    rhs.append(b[r])
                for r in (s + 1, s + 2):
                    rows.append(ar.getrow(r) * (c_u / r_star))
                    rhs.append(b[r] * (c_u / r_star))
                out.append({"GenPowerConeT": [[a, 1 - a], 2]})
                drop.add(u)
                i += 2
                continue
        copy_cone(ar, b, cones[i], s, rows, rhs, out)
        i += 1
    keep = [j for j in range(A.shape[1]) if j not in drop]
    a2 = sp.vstack(rows).tocsc()
    return P[keep][:, keep], q[keep], a2[:, keep], np.array(rhs), out


def bounds(P, q, A, b, cones):
    ar, at = A.tocsr(), starts(cones)
    extra, rhs = [], []
    for c, s in zip(cones, at):
        if kind(c)[0] == "ExponentialConeT":
            r0, k = ar.getrow(s), b[s + 2]
            if r0.nnz == 1 and k > 0:
                extra.append((r0.indices[0], -r0.data[0]))
                rhs.append(math.log(k) - b[s])
    n = A.shape[1]
    m = sp.csc_matrix(([a for _, a in extra], (range(len(extra)), [j for j, _ in extra])), shape=(len(extra), n))
    return P, q, sp.vstack([A, m]).tocsc(), np.concatenate([b, rhs]), cones + [{"NonnegativeConeT": len(extra)}]


def scaled(P, q, A, b, cones):
    s = np.ones(len(q))
    big = np.abs(q) >= 5.0
    s[big] = 1.0 / np.abs(q[big])
    d = sp.diags(s)
    return (d @ P @ d).tocsc(), q * s, (A @ d).tocsc(), b, cones


def solve(P, q, A, b, cones):
    best, sol = math.inf, None
    for _ in range(2):
        solver = clarabel.DefaultSolver(sp.triu(P).tocsc(), q, A, b, clarabel_cones(cones), settings())
        t = time.perf_counter()
        sol = solver.solve()
        best = min(best, time.perf_counter() - t)
    return sol, best * 1e3


def symmetric(P, q, A, b, cones, x0):
    ar, at = A.tocsr(), starts(cones)
    rows, rhs, out, curvature = [], [], [], np.zeros(A.shape[1])
    i = 0
    while i < len(cones):
        s = at[i]
        chain = kind(cones[i]) == ("SecondOrderConeT", 3) and i + 2 < len(cones)
        if chain and kind(cones[i + 1])[0] == "PowerConeT" and kind(cones[i + 2])[0] == "ExponentialConeT":
            r0, r1, r2, e = ar.getrow(s), ar.getrow(s + 1), ar.getrow(s + 2), at[i + 2]
            if r0.nnz == 1 and r1.nnz == 1 and r2.nnz == 1:
                r_star, xi, yi = -r0.data[0], r1.indices[0], r2.indices[0]
                ax, ay = -b[s + 1], -b[s + 2]
                alpha, g, k = 1.0 / kind(cones[i + 1])[1], ar.getrow(e).indices[0], b[e + 2]
                r = max(math.hypot(x0[xi] - ax, x0[yi] - ay), 1e-3)
                t = (r / r_star) ** alpha
                arg = max(k - t, 1e-6)
                dg = -(alpha / r) * t / arg
                d2 = abs(-(alpha * (alpha - 1) / r**2) * t / arg - dg**2) + abs(dg) / r
                ux, uy = (x0[xi] - ax) / r, (x0[yi] - ay) / r
                n = A.shape[1]
                rows.append(sp.csr_matrix(([-dg * ux, -dg * uy, 1.0], ([0, 0, 0], [xi, yi, g])), shape=(1, n)))
                rhs.append(math.log(arg) - dg * (ux * x0[xi] + uy * x0[yi]))
                out.append({"NonnegativeConeT": 1})
                curvature[[xi, yi]] += -q[g] * d2
                i += 3
                continue
        copy_cone(ar, b, cones[i], s, rows, rhs, out)
        i += 1
    return (P + sp.diags(curvature)).tocsc(), q, sp.vstack(rows).tocsc(), np.array(rhs), out


def main(paths):
    variants = {"as dumped": None, "genpow": genpow, "bounds": bounds, "scaled": scaled, "symmetric": symmetric}
    totals = {k: [0, 0.0, 0, 0.0] for k in variants}
    for path in paths:
        program = load(path)
        reference, x0 = None, None
        for name, transform in variants.items():
            if transform is None:
                sol, ms = solve(*program)
                x0 = np.array(sol.x)
            elif transform is symmetric:
                sol, ms = solve(*symmetric(*program, x0))
            else:
                sol, ms = solve(*transform(*program))
            t = totals[name]
            t[0] += sol.iterations
            t[1] += ms
            t[2] += str(sol.status) != "Solved"
            reference = sol.obj_val if reference is None else reference
            t[3] = max(t[3], abs(sol.obj_val - reference) / max(1.0, abs(reference)))
    print(f"{len(paths)} programs")
    print(f"{'variant':<12} {'ip iters':>9} {'solver ms':>10} {'unsolved':>9} {'max |dobj|':>11}")
    for name, (its, ms, unsolved, dobj) in totals.items():
        print(f"{name:<12} {its:>9} {ms:>10.1f} {unsolved:>9} {dobj:>11.2e}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
