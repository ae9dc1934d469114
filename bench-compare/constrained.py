#!/usr/bin/env python3
"""Constrained rows of the side-by-side benchmark (see README.md, "Constrained problems").

Two problems, each solved by Sinew (`sinew bench ... --json`) and by independent anchors on the
same transcription, interleaved in one run:

  * point-mass-constrained (`sinew bench point-mass-constrained`): x = [px, py, vx, vy],
    u = [ax, ay], dt = 0.05 s, T = 100, x0 = 0, exact double-integrator step, running cost
    ½(x − x_g)ᵀdiag(1, 1, 0.1, 0.1)(x − x_g) + ½uᵀ(0.01 I)u on knots 0..T−1, terminal
    ½(x − x_g)ᵀdiag(100, 100, 10, 10)(x − x_g), x_g = [1, 0.5, 0, 0]; px ≤ 0.6, py ≤ 0.3,
    |vx| ≤ 0.4 on knots 1..T; |u_i| ≤ 2. Anchors: the same problem as one sparse QP solved by
    clarabel (tolerances 1e-12; the truth), and mim_solvers' SolverCSQP on crocoddyl's C++
    ActionModelLQR with inequality rows (G x + H u + g within [g_lb, g_ub]).
  * actuator-b with |θm/R − q| ≤ D on knots 1..T (`sinew bench actuator-b --deflection-limit D`):
    CasADi + IPOPT (exact Hessian, tol 1e-10) on the multiple-shooting transcription of
    ipopt_reference.py (the truth).

Every solve starts cold (zero controls, states at x0). Wall time: perf_counter around the solve
call only (the QP / NLP is built once, outside the timer); Sinew times its solves inside the
process as for the unconstrained rows. Reported per solver: optimum (the plain cost, constants
included), relative gap to the truth, max violation (evaluated here from the returned
trajectory for the anchors, reported by Sinew for Sinew), iterations, min and median wall time
and the anchor / Sinew ratio of the medians.
"""
import json
import math
import os
import statistics
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))

# ============================================================================ point mass
PM_T, PM_DT = 100, 0.05
PM_GOAL = np.array([1.0, 0.5, 0.0, 0.0])
PM_Q = np.array([1.0, 1.0, 0.1, 0.1])
PM_QT = np.array([100.0, 100.0, 10.0, 10.0])
PM_R = 0.01
PM_UMAX = 2.0
# State rows a·x ≤ b on knots 1..T.
PM_ROWS = [([1.0, 0.0, 0.0, 0.0], 0.6), ([0.0, 1.0, 0.0, 0.0], 0.3),
           ([0.0, 0.0, 1.0, 0.0], 0.4), ([0.0, 0.0, -1.0, 0.0], 0.4)]


def pm_dynamics(dt=PM_DT):
    a = np.eye(4)
    a[0, 2] = a[1, 3] = dt
    b = np.zeros((4, 2))
    b[0, 0] = b[1, 1] = 0.5 * dt * dt
    b[2, 0] = b[3, 1] = dt
    return a, b


def pm_cost(xs, us):
    """The plain quadratic cost (constants included) of x_0..x_T, u_0..u_{T−1}."""
    j = 0.0
    for k in range(PM_T):
        e = xs[k] - PM_GOAL
        j += 0.5 * e @ (PM_Q * e) + 0.5 * PM_R * us[k] @ us[k]
    e = xs[PM_T] - PM_GOAL
    return j + 0.5 * e @ (PM_QT * e)


def pm_violation(xs, us):
    v = 0.0
    for k in range(1, PM_T + 1):
        for a, b in PM_ROWS:
            v = max(v, float(np.dot(a, xs[k]) - b))
    for u in us:
        v = max(v, float(np.max(np.abs(u)) - PM_UMAX))
    return max(v, 0.0)


def pm_rollout(us):
    a, b = pm_dynamics()
    xs = [np.zeros(4)]
    for u in us:
        xs.append(a @ xs[-1] + b @ u)
    return xs


class ClarabelPointMass:
    """The point mass as one sparse QP, z = [u_0 … u_{T−1}, x_1 … x_T], clarabel to 1e-12."""

    name = "clarabel sparse QP (1e-12)"

    def __init__(self):
        import clarabel
        import scipy.sparse as sp
        self.clarabel = clarabel
        T, nx, nu = PM_T, 4, 2
        a, b = pm_dynamics()
        n = T * nu + T * nx
        ui = lambda k, i: k * nu + i
        xi = lambda k, i: T * nu + (k - 1) * nx + i
        p = np.zeros(n)
        q = np.zeros(n)
        p[:T * nu] = PM_R
        for k in range(1, T + 1):
            w = PM_QT if k == T else PM_Q
            for i in range(nx):
                p[xi(k, i)] = w[i]
                q[xi(k, i)] = -w[i] * PM_GOAL[i]
        rows, cols, vals, rhs = [], [], [], []
        r = 0
        for k in range(T):  # x_{k+1} − A x_k − B u_k = 0 (x_0 = 0)
            for i in range(nx):
                rows.append(r); cols.append(xi(k + 1, i)); vals.append(1.0)
                for j in range(nx):
                    if k > 0 and a[i, j] != 0.0:
                        rows.append(r); cols.append(xi(k, j)); vals.append(-a[i, j])
                for j in range(nu):
                    if b[i, j] != 0.0:
                        rows.append(r); cols.append(ui(k, j)); vals.append(-b[i, j])
                rhs.append(0.0)
                r += 1
        n_eq = r
        for k in range(1, T + 1):
            for coeffs, limit in PM_ROWS:
                for j, c in enumerate(coeffs):
                    if c != 0.0:
                        rows.append(r); cols.append(xi(k, j)); vals.append(c)
                rhs.append(limit)
                r += 1
        for k in range(T):
            for i in range(nu):
                for s in (1.0, -1.0):
                    rows.append(r); cols.append(ui(k, i)); vals.append(s)
                    rhs.append(PM_UMAX)
                    r += 1
        self.P = sp.diags(p).tocsc()
        self.q = q
        self.A = sp.csc_matrix((vals, (rows, cols)), shape=(r, n))
        self.b = np.array(rhs)
        self.cones = [clarabel.ZeroConeT(n_eq), clarabel.NonnegativeConeT(r - n_eq)]
        s = clarabel.DefaultSettings()
        s.verbose = False
        s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = 1e-12
        s.tol_ktratio = 1e-10
        s.max_iter = 200
        self.settings = s
        self.ui, self.xi = ui, xi

    def solve(self):
        # A new solver per solve: clarabel's set-up (the KKT factorisation structure) is part
        # of solving one QP from scratch.
        solver = self.clarabel.DefaultSolver(self.P, self.q, self.A, self.b, self.cones,
                                             self.settings)
        return solver.solve()

    def result(self, sol):
        z = np.array(sol.x)
        us = [z[self.ui(k, 0):self.ui(k, 0) + 2] for k in range(PM_T)]
        xs = [np.zeros(4)] + [z[self.xi(k, 0):self.xi(k, 0) + 4] for k in range(1, PM_T + 1)]
        return dict(cost=pm_cost(xs, us), max_violation=pm_violation(xs, us),
                    iterations=int(sol.iterations), status=str(sol.status),
                    converged=str(sol.status) == "Solved")


class CsqpPointMass:
    """mim_solvers SolverCSQP on crocoddyl's C++ ActionModelLQR with inequality rows.

    Running model (knots 0..T−1): ½xᵀQx + qᵀx + ½uᵀRu with q = −Q x_g (the constant
    ½x_gᵀQx_g is added back by `pm_cost`, which recomputes J from the trajectory), rows
    G [x; u] = [px, py, vx, ax, ay] within [−∞, −∞, −0.4, −2, −2] .. [0.6, 0.3, 0.4, 2, 2]
    (knot 0 holds x_0 = 0, inside the limits). Terminal model: Q_T, rows [px, py, vx].
    """

    def __init__(self, termination_tolerance, eps_abs, max_qp_iters=10000, maxiter=1000):
        import crocoddyl
        import mim_solvers
        self.name = (f"mim_solvers CSQP (termination {termination_tolerance:g}, "
                     f"QP eps_abs {eps_abs:g})")
        a, b = pm_dynamics()
        nx, nu = 4, 2
        big = 1e20  # "no bound" for the ADMM projections

        def model(weights, rows, lower, upper):
            q_mat = np.diag(weights)
            g_mat = np.zeros((len(rows), nx + nu))
            for i, col in enumerate(rows):
                g_mat[i, col] = 1.0
            m = crocoddyl.ActionModelLQR(
                a, b, q_mat, PM_R * np.eye(nu), np.zeros((nx, nu)), g_mat,
                np.zeros((0, nx + nu)), np.zeros(nx), -q_mat @ PM_GOAL, np.zeros(nu),
                np.zeros(len(rows)), np.zeros(0))
            m.g_lb = np.array(lower)
            m.g_ub = np.array(upper)
            return m

        self.run = model(PM_Q, [0, 1, 2, 4, 5], [-big, -big, -0.4, -PM_UMAX, -PM_UMAX],
                         [0.6, 0.3, 0.4, PM_UMAX, PM_UMAX])
        self.term = model(PM_QT, [0, 1, 2], [-big, -big, -0.4], [0.6, 0.3, 0.4])
        self.problem = crocoddyl.ShootingProblem(np.zeros(nx), [self.run] * PM_T, self.term)
        self.problem.nthreads = 1
        s = mim_solvers.SolverCSQP(self.problem)
        s.termination_tolerance = termination_tolerance
        s.eps_abs = eps_abs
        s.eps_rel = 0.0
        s.max_qp_iters = max_qp_iters
        s.with_callbacks = False
        self.s, self.maxiter = s, maxiter
        self.xs0 = [np.zeros(nx) for _ in range(PM_T + 1)]
        self.us0 = [np.zeros(nu) for _ in range(PM_T)]

    def solve(self):
        return self.s.solve(self.xs0, self.us0, self.maxiter, False)

    def result(self, converged):
        s = self.s
        us = [np.array(u) for u in s.us]
        xs = pm_rollout(us)  # the dynamics are linear: CSQP's xs equal this rollout at its end
        gap = max(float(np.max(np.abs(np.array(x) - y))) for x, y in zip(s.xs, xs))
        return dict(cost=pm_cost(xs, us), max_violation=pm_violation(xs, us),
                    iterations=int(s.iter), qp_iterations=int(s.qp_iters),
                    converged=bool(converged), status="converged" if converged else "maxiter",
                    defect=gap)


# ============================================================================ Sinew
class SinewConstrained:
    def __init__(self, binary, argv_tail):
        self.binary, self.argv_tail = binary, argv_tail
        self.blocks = []

    def block(self, k):
        argv = [self.binary, "bench"] + self.argv_tail + ["--repeat", str(k), "--json"]
        p = subprocess.run(argv, capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(argv)} failed ({p.returncode}): {p.stderr.strip()}")
        self.blocks.append(json.loads(p.stdout.strip().splitlines()[-1]))

    def result(self):
        b = self.blocks
        last = b[-1]
        return dict(solver="Sinew AL-DDP", cost=last["cost"],
                    max_violation=last["max_violation"], iterations=last["iterations"],
                    status=last["status"], converged=last["converged"],
                    min_ms=min(x["min_us"] for x in b) / 1e3,
                    median_ms=statistics.median(x["median_us"] for x in b) / 1e3,
                    repeats=sum(x["repeat"] for x in b), raw_blocks=b)


# ============================================================================ actuator B + IPOPT
class IpoptActuatorB:
    """CasADi + IPOPT on ipopt_reference.py's transcription (exact Hessian, tol 1e-10)."""

    name = "CasADi + IPOPT (exact Hessian, tol 1e-10)"

    def __init__(self, limit):
        sys.path.insert(0, HERE)
        import ipopt_reference
        self.ref, self.limit = ipopt_reference, limit

    def solve(self):
        # actuator_b builds the NLP (untimed) and times opti.solve() with perf_counter.
        return self.ref.actuator_b(deflection_limit=self.limit)

    def result(self, r):
        return dict(cost=r["cost"], max_violation=max(0.0, r["max_abs_deflection_rad"] - self.limit),
                    iterations=r["ipopt_iterations"], converged=True, status="Solve_Succeeded")


def versions():
    out = {}
    for name in ("mim_solvers", "casadi", "clarabel", "scipy"):
        try:
            module = __import__(name)
            out[name] = getattr(module, "__version__", "?")
        except ImportError:
            out[name] = "missing"
    return out


# ============================================================================ one run
class AnchorTimer:
    """Times `reps_per_round` solves per round, in the first `max_rounds` rounds only."""

    def __init__(self, solver, reps_per_round, max_rounds=None):
        self.solver, self.k, self.max_rounds = solver, reps_per_round, max_rounds
        self.times, self.last, self.rounds = [], None, 0

    def block(self):
        if self.max_rounds is not None and self.rounds >= self.max_rounds:
            return
        self.rounds += 1
        for _ in range(self.k):
            t0 = time.perf_counter()
            out = self.solver.solve()
            wall = time.perf_counter() - t0
            if isinstance(out, dict) and "solve_s" in out:
                wall = out["solve_s"]
            self.times.append(1e3 * wall)
            self.last = out

    def result(self):
        r = self.solver.result(self.last)
        r.update(solver=self.solver.name, min_ms=min(self.times),
                 median_ms=statistics.median(self.times), repeats=len(self.times))
        return r


def make_cases(quick, deflection_limit):
    q = (lambda full, fast: fast if quick else full)
    return [
        dict(key="point-mass-constrained", label="point mass, state limits (T = 100)",
             truth=0,
             anchors=[lambda: AnchorTimer(ClarabelPointMass(), q(20, 3)),
                      # CSQP takes tens of seconds here: one solve, in the first round.
                      lambda: AnchorTimer(CsqpPointMass(1e-4, 1e-4), 1, max_rounds=1)],
             sinew=["point-mass-constrained"], sinew_reps=q(20, 3), rounds=q(3, 1)),
        dict(key="actuator-b-deflection",
             label=f"actuator B, |θm/R − q| ≤ {deflection_limit:g} rad (T = 1000)", truth=0,
             anchors=[lambda: AnchorTimer(IpoptActuatorB(deflection_limit), 1)],
             sinew=["actuator-b", "--deflection-limit", f"{deflection_limit:g}"],
             sinew_reps=q(5, 1), rounds=q(2, 1)),
    ]


def run(binary, quick, keys=None, deflection_limit=5e-4):
    """Runs the constrained cases; returns (rows, raw cases)."""
    out_rows, raw = [], []
    for case in make_cases(quick, deflection_limit):
        if keys is not None and case["key"] not in keys:
            continue
        t0 = time.perf_counter()
        anchors = [make() for make in case["anchors"]]
        sinew = SinewConstrained(binary, case["sinew"])
        for r in range(case["rounds"]):
            phases = [lambda: [a.block() for a in anchors], lambda: sinew.block(case["sinew_reps"])]
            for phase in (phases if r % 2 == 0 else phases[::-1]):
                phase()
            print(f"  {case['key']}: round {r + 1}/{case['rounds']} done", file=sys.stderr,
                  flush=True)
        results = [a.result() for a in anchors]
        s = sinew.result()
        truth = results[case["truth"]]["cost"]
        for r in results + [s]:
            r["rel_gap_to_truth"] = (r["cost"] - truth) / abs(truth)
        for r in results:
            r["time_ratio_vs_sinew"] = r["median_ms"] / s["median_ms"]
            r["time_ratio_min_vs_sinew"] = r["min_ms"] / s["min_ms"]
        rows_case = [s] + results
        for r in rows_case:
            out_rows.append(dict(case=case["key"], label=case["label"], **{
                k: v for k, v in r.items() if k not in ("raw_blocks",)}))
        raw.append(dict(key=case["key"], rounds=case["rounds"],
                        wall_s=time.perf_counter() - t0, anchors=results, sinew=s,
                        truth=results[case["truth"]]["solver"]))
        print(f"  {case['key']}: {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
    return out_rows, raw


def render(rows):
    if not rows:
        return ""
    out = ["## Constrained problems (truth: first anchor of each problem)", ""]
    cols = ["problem", "solver", "optimum", "rel. gap to truth", "max violation", "iterations",
            "median ms", "min ms", "reps", "time ratio anchor/sinew (median, min)"]
    out += ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        its = str(r["iterations"])
        if "qp_iterations" in r:
            its += f" ({r['qp_iterations']} QP)"
        if not r.get("converged", True):
            its += " (NOT conv.)"
        ratio = ("—" if "time_ratio_vs_sinew" not in r else
                 f"{r['time_ratio_vs_sinew']:.1f}×, {r['time_ratio_min_vs_sinew']:.1f}×")
        out.append("| " + " | ".join([
            r["label"], r["solver"], f"{r['cost']:.10g}", f"{r['rel_gap_to_truth']:+.1e}",
            f"{r['max_violation']:.1e}", its, f"{r['median_ms']:.3g}", f"{r['min_ms']:.3g}",
            str(r["repeats"]), ratio]) + " |")
    out += ["", "Max violation: the largest constraint excess (state limits in m or m/s, "
            "deflection in rad, |u| in its unit) along the returned trajectory, 0 when feasible. "
            "IPOPT and CSQP are timed around their solve call, clarabel around new + solve; "
            "Sinew inside its process (cold start each solve).", ""]
    return "\n".join(out)
