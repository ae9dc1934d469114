#!/usr/bin/env python3
"""Side-by-side benchmark: Sinew (`sinew bench --json`) against crocoddyl 3.2.1, in one run.

Credits: the problem definitions, the crocoddyl set-up (models, solvers, cold start, nthreads = 1,
th_stop values, iteration counting), the timing convention (perf_counter around one solve,
warm-up, min and median of cold-start repeats) and the Python ActionModel of the flexible-joint
actuator are copied from the project's crocoddyl anchors, shared/anchors/{common.py,
bench_unicycle.py, bench_lqr.py, bench_actuator_croc.py, actuator.py} and shared/anchors/results.md.
They are copied (not imported) so that this folder does not depend on anything outside the
repository.

What one run does, for each case:
  * builds the crocoddyl problem and solver once, runs the anchors' warm-up solves;
  * then, for R rounds, alternates one block of timed crocoddyl solves (perf_counter around
    `solver.solve(xs0, us0, maxiter, False)`, every solve from the same cold start) with one
    `sinew bench PROBLEM --horizon T --repeat k --json [--mode M]` subprocess (which times
    k cold-start solves inside the Rust process after one warm-up solve). The order inside a
    round alternates (crocoddyl first in even rounds, Sinew first in odd rounds), so slow
    phases of a shared machine hit both sides alike.
  * crocoddyl: min and median over all timed solves. Sinew: min of the block minima, median of
    the block medians (the blocks have equal size; `sinew bench` reports no per-solve times).

Usage: compare.py [--quick] [--with-c] [--sinew-bin PATH] [--rounds R] [--cases a,b,...]
Writes results.md and results.json next to this script (or to --out-dir) and prints the
markdown to stdout; progress goes to stderr.
"""
import argparse
import datetime
import hashlib
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np

import crocoddyl

import constrained

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)


# ============================================================================ timing (anchors)
# From shared/anchors/common.py, split into blocks so that it can be interleaved with Sinew.
def time_block(fn, repeats, warmup):
    """Run fn() warmup times untimed, then repeats times timed. Returns (times_ms, last result)."""
    res = None
    for _ in range(warmup):
        res = fn()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = fn()
        ts.append(1e3 * (time.perf_counter() - t0))
    return ts, res


# ============================================================================ actuator (anchors)
# Copied from shared/anchors/actuator.py (crocoddyl part only) and bench_actuator_croc.py.
PARAMS = dict(J_M=1.38e-5, J_L=8.5e-4, k=588.0, R=96.1, d_M=0.003, d_L=0.278, C_f=0.1,
              K_T=60.3e-3, mu=0.78)
_ACT_BASE = dict(dt=1e-4, T=1000, c_f=1.0, u_min=-10.0, u_max=10.0, x0=[0.0, 0.0, 0.0, 0.0])
ACTUATOR = {
    "B": dict(_ACT_BASE, name="B (dt=1e-4, T=1000, tanh(w), q_ref=0.05)", q_ref=0.05,
              w_q=1e4, w_u=1e-3, w_qT=1e4, w_v=1e2),
    "C": dict(_ACT_BASE, name="C (dt=1e-4, T=1000, tanh(w), q_ref=1)", q_ref=1.0,
              w_q=1e3, w_u=1e-2, w_qT=1e3, w_v=1e1),
}


def jac_cont(w, c_f, P=PARAMS):
    JM, JL, k, R = P["J_M"], P["J_L"], P["k"], P["R"]
    sech2 = 1.0 - math.tanh(c_f * w) ** 2
    return np.array([
        [0.0, 1.0, 0.0, 0.0],
        [-(k / R) / (R * JM), -(P["d_M"] + P["C_f"] * c_f * sech2) / JM, (k / R) / JM, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [k / (R * JL), 0.0, -k / JL, -P["d_L"] / JL],
    ])


def f_cont_np(x, u, P=PARAMS, c_f=100.0):
    th, w, q, v = x
    s = th / P["R"] - q
    wd = (P["mu"] * P["K_T"] * u - (P["k"] / P["R"]) * s - P["d_M"] * w
          - P["C_f"] * math.tanh(c_f * w)) / P["J_M"]
    vd = (P["k"] * s - P["d_L"] * v) / P["J_L"]
    return np.array([w, wd, v, vd])


def rollout_cost(us, pb, P=PARAMS):
    """Objective of a control sequence by explicit rollout (solver-independent check)."""
    x = np.array(pb["x0"], dtype=float)
    J = 0.0
    for u in us:
        u = float(np.asarray(u).reshape(-1)[0])
        J += pb["w_q"] * (x[2] - pb["q_ref"]) ** 2 + pb["w_u"] * u * u
        x = np.asarray(x) + pb["dt"] * f_cont_np(x, u, P, pb["c_f"])
    J += pb["w_qT"] * (x[2] - pb["q_ref"]) ** 2 + pb["w_v"] * (x[3] ** 2 + (x[1] / P["R"]) ** 2)
    return J


def crocoddyl_actuator_models(pb, P=PARAMS):
    class ActuatorModel(crocoddyl.ActionModelAbstract):
        """Custom Python action model with analytic derivatives (copied from the anchors)."""

        def __init__(self, terminal):
            crocoddyl.ActionModelAbstract.__init__(self, crocoddyl.StateVector(4), 1, 0)
            self.terminal = terminal
            self.u_lb = np.array([pb["u_min"]])
            self.u_ub = np.array([pb["u_max"]])
            dt = pb["dt"]
            JM, JL, k, R = P["J_M"], P["J_L"], P["k"], P["R"]
            self.c = (dt, JM, JL, k, R, P["d_M"], P["d_L"], P["C_f"], P["mu"] * P["K_T"],
                      pb["c_f"])
            self.Fx0 = np.eye(4) + dt * jac_cont(1e6, pb["c_f"], P)  # sech^2 term added later
            self.Fu0 = np.array([[0.0], [dt * P["mu"] * P["K_T"] / JM], [0.0], [0.0]])
            wq, wu, wqT, wv = pb["w_q"], pb["w_u"], pb["w_qT"], pb["w_v"]
            self.qref = pb["q_ref"]
            self.wq, self.wu, self.wqT, self.wv = wq, wu, wqT, wv
            self.Lxx_run = np.diag([0.0, 0.0, 2 * wq, 0.0])
            self.Lxx_term = np.diag([0.0, 2 * wv / R ** 2, 2 * wqT, 2 * wv])
            self.Luu_run = np.array([[2 * wu]])

        def calc(self, data, x, u=None):
            dt, JM, JL, k, R, dM, dL, Cf, gain, cf = self.c
            th, w, q, v = x[0], x[1], x[2], x[3]
            if u is None or self.terminal:
                data.xnext[:] = x
                if self.terminal:
                    data.cost = self.wqT * (q - self.qref) ** 2 + self.wv * (v * v + (w / R) ** 2)
                else:
                    data.cost = self.wq * (q - self.qref) ** 2
                return
            i = u[0]
            s = th / R - q
            wd = (gain * i - (k / R) * s - dM * w - Cf * math.tanh(cf * w)) / JM
            vd = (k * s - dL * v) / JL
            data.xnext[:] = (th + dt * w, w + dt * wd, q + dt * v, v + dt * vd)
            data.cost = self.wq * (q - self.qref) ** 2 + self.wu * i * i

        def calcDiff(self, data, x, u=None):
            dt, JM, JL, k, R, dM, dL, Cf, gain, cf = self.c
            w, q, v = x[1], x[2], x[3]
            if u is None or self.terminal:
                if self.terminal:
                    data.Lx[:] = (0.0, 2 * self.wv * w / R ** 2, 2 * self.wqT * (q - self.qref),
                                  2 * self.wv * v)
                    data.Lxx[:, :] = self.Lxx_term
                else:
                    data.Lx[:] = (0.0, 0.0, 2 * self.wq * (q - self.qref), 0.0)
                    data.Lxx[:, :] = self.Lxx_run
                return
            Fx = self.Fx0.copy()
            t = math.tanh(cf * w)
            Fx[1, 1] -= dt * Cf * cf * (1.0 - t * t) / JM
            data.Fx[:, :] = Fx
            data.Fu[:] = self.Fu0[:, 0]  # eigenpy exposes the 4x1 Fu as shape (4,)
            data.Lx[:] = (0.0, 0.0, 2 * self.wq * (q - self.qref), 0.0)
            data.Lu[:] = (2 * self.wu * u[0],)
            data.Lxx[:, :] = self.Lxx_run
            data.Luu[:, :] = self.Luu_run

    return ActuatorModel(False), ActuatorModel(True)


# ============================================================================ crocoddyl problems
# As in shared/anchors/bench_unicycle.py, bench_lqr.py and bench_actuator_croc.py.
UNICYCLE_X0 = np.array([-1.0, -1.0, 1.0])
NTHREADS = 1  # the PyPI wheel defaults to 2; single-thread is the fair comparison (anchors)


def croc_unicycle(T, bounded):
    run = crocoddyl.ActionModelUnicycle()
    term = crocoddyl.ActionModelUnicycle()
    if bounded:
        run.u_lb = np.array([-1.0, -1.0])
        run.u_ub = np.array([1.0, 1.0])
    problem = crocoddyl.ShootingProblem(UNICYCLE_X0, [run] * T, term)
    problem.nthreads = NTHREADS
    return problem, UNICYCLE_X0, 2, (run, term)


def croc_lqr(T):
    model = crocoddyl.ActionModelLQR(4, 1)
    x0 = np.zeros(4)
    problem = crocoddyl.ShootingProblem(x0, [model] * T, model)
    problem.nthreads = NTHREADS
    return problem, x0, 1, (model,)


def croc_actuator(key):
    pb = ACTUATOR[key]
    run, term = crocoddyl_actuator_models(pb)
    x0 = np.array(pb["x0"], dtype=float)
    problem = crocoddyl.ShootingProblem(x0, [run] * pb["T"], term)
    # nthreads is left alone: crocoddyl runs Python-derived models single-threaded by itself
    # (setting it only prints a warning).
    return problem, x0, 1, (run, term)


class CrocSpec:
    def __init__(self, label, build, solver, th_stop, maxiter, reps, warmup0, warmup_block,
                 rollout=None):
        self.label, self.build, self.solver_name = label, build, solver
        self.th_stop, self.maxiter, self.reps = th_stop, maxiter, reps
        self.warmup0, self.warmup_block, self.rollout = warmup0, warmup_block, rollout
        self.times = []

    def setup(self):
        self.problem, x0, nu, self._keep = self.build()
        self.s = getattr(crocoddyl, "Solver" + self.solver_name)(self.problem)
        if self.th_stop is not None:
            self.s.th_stop = self.th_stop
        T = self.problem.T
        self.xs0 = [x0.copy() for _ in range(T + 1)]
        self.us0 = [np.zeros(nu) for _ in range(T)]
        self.first = True

    def solve(self):
        return self.s.solve(self.xs0, self.us0, self.maxiter, False)

    def block(self, k):
        w = self.warmup0 if self.first else self.warmup_block
        self.first = False
        ts, ok = time_block(self.solve, k, w)
        self.times.extend(ts)
        self.ok = bool(ok)

    def result(self):
        s = self.s
        iters = s.iter + (1 if self.ok else 0)  # anchors: iter + 1 if converged, else maxiter
        us = [np.asarray(u) for u in s.us]
        r = dict(solver=self.solver_name, th_stop=s.th_stop, maxiter=self.maxiter,
                 converged=self.ok, iters=iters, croc_iter=s.iter, cost=s.cost, stop=s.stop,
                 max_abs_u=float(max(np.abs(u).max() for u in us)),
                 min_ms=min(self.times), median_ms=statistics.median(self.times),
                 repeats=len(self.times), times_ms=self.times, nthreads=self.problem.nthreads)
        if self.rollout is not None:
            r["rollout_cost"] = rollout_cost([float(u[0]) for u in us], self.rollout)
        return r


class SinewSpec:
    def __init__(self, problem, horizon, mode, reps):
        self.problem, self.horizon, self.mode, self.reps = problem, horizon, mode, reps
        self.blocks = []

    def argv(self, binary, k):
        a = [binary, "bench", self.problem, "--horizon", str(self.horizon), "--repeat", str(k),
             "--json"]
        if self.mode:
            a += ["--mode", self.mode]
        return a

    def block(self, binary, k):
        argv = self.argv(binary, k)
        p = subprocess.run(argv, capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(argv)} failed ({p.returncode}): {p.stderr.strip()}")
        self.blocks.append(json.loads(p.stdout.strip().splitlines()[-1]))

    def result(self):
        b = self.blocks
        last = b[-1]
        same = all(x["iterations"] == last["iterations"] and x["cost"] == last["cost"] for x in b)
        return dict(problem=self.problem, horizon=last["horizon"], mode=last["mode"],
                    iterations=last["iterations"], cost=last["cost"],
                    converged=last["converged"], status=last["status"],
                    max_abs_u=last["max_abs_u"],
                    min_ms=min(x["min_us"] for x in b) / 1e3,
                    median_ms=statistics.median(x["median_us"] for x in b) / 1e3,
                    repeats=sum(x["repeat"] for x in b), blocks=len(b),
                    deterministic_across_blocks=same, raw_blocks=b)


# Final costs published in shared/anchors/results.md (crocoddyl, same solver and th_stop),
# used only to check that this run's crocoddyl reproduces the anchors.
ANCHOR_COSTS = {
    ("unicycle-20", "DDP", 1e-9): 249.5608979, ("unicycle-100", "DDP", 1e-9): 250.03932,
    ("unicycle-boxed-20", "BoxFDDP", 1e-9): 827.2740498,
    ("unicycle-boxed-100", "BoxFDDP", 1e-9): 892.4861782,
    ("lqr-100", "DDP", 1e-9): -51.0,
    ("actuator-b", "BoxFDDP", 5e-5): 4483.771256, ("actuator-b", "BoxFDDP", 1e-9): 4483.771256,
    ("actuator-c", "BoxFDDP", 5e-5): 891540.9466, ("actuator-c", "BoxFDDP", 1e-9): 891539.8127,
}


def make_cases(quick, with_c):
    q = (lambda full, fast: fast if quick else full)
    cases = []

    def uni(T, boxed, reps, sreps):
        key = f"unicycle{'-boxed' if boxed else ''}-{T}"
        croc = [CrocSpec("BoxFDDP" if boxed else "DDP", lambda: croc_unicycle(T, boxed),
                         "BoxFDDP" if boxed else "DDP", 1e-9, 500, reps, 2, 1)]
        if boxed:
            sinew = [SinewSpec("unicycle-boxed", T, None, sreps),
                     SinewSpec("unicycle-boxed", T, "ilqr", sreps)]
        else:
            sinew = [SinewSpec("unicycle", T, None, sreps)]
        cases.append(dict(key=key, label="unicycle" + (" [-1,1]^2" if boxed else ""), T=T,
                          croc=croc, sinew=sinew))

    uni(20, False, q(300, 30), q(300, 30))
    uni(20, True, q(300, 30), q(300, 30))
    uni(100, False, q(100, 20), q(100, 20))
    uni(100, True, q(100, 10), q(100, 20))
    cases.append(dict(key="lqr-100", label="LQR(4,1) default", T=100,
                      croc=[CrocSpec("DDP", lambda: croc_lqr(100), "DDP", None, 100,
                                     q(500, 50), 2, 1)],
                      sinew=[SinewSpec("lqr", 100, None, q(500, 50))]))
    # Python model: warm-up once (anchors: 1), no per-block warm-up (a solve is >= 80 ms).
    cases.append(dict(key="actuator-b", label="actuator B", T=1000,
                      croc=[CrocSpec("BoxFDDP", lambda: croc_actuator("B"), "BoxFDDP", None,
                                     1000, q(10, 2), 1, 0, ACTUATOR["B"]),
                            CrocSpec("BoxFDDP", lambda: croc_actuator("B"), "BoxFDDP", 1e-9,
                                     1000, q(10, 2), 1, 0, ACTUATOR["B"])],
                      sinew=[SinewSpec("actuator-b", 1000, None, q(100, 10))]))
    if with_c:
        cases.append(dict(key="actuator-c", label="actuator C", T=1000,
                          croc=[CrocSpec("BoxFDDP", lambda: croc_actuator("C"), "BoxFDDP", None,
                                         1000, q(3, 1), 1, 0, ACTUATOR["C"]),
                                CrocSpec("BoxFDDP", lambda: croc_actuator("C"), "BoxFDDP", 1e-9,
                                         1000, q(3, 1), 1, 0, ACTUATOR["C"])],
                          sinew=[SinewSpec("actuator-c", 1000, None, q(30, 5))],
                          rounds=q(3, 1)))
    return cases


def run_case(case, binary, rounds):
    R = case.get("rounds", rounds)
    for c in case["croc"]:
        c.setup()
    ck = [max(1, math.ceil(c.reps / R)) for c in case["croc"]]
    sk = [max(1, math.ceil(s.reps / R)) for s in case["sinew"]]
    for r in range(R):
        def croc():
            for c, k in zip(case["croc"], ck):
                c.block(k)

        def sinew():
            for s, k in zip(case["sinew"], sk):
                s.block(binary, k)

        for phase in ((croc, sinew) if r % 2 == 0 else (sinew, croc)):
            phase()
        print(f"  {case['key']}: round {r + 1}/{R} done", file=sys.stderr, flush=True)
    return R


# ============================================================================ reporting
def sh(argv):
    try:
        return subprocess.run(argv, capture_output=True, text=True, cwd=REPO).stdout.strip()
    except OSError:
        return ""


def machine_info(binary):
    cpu = ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem = ""
    try:
        with open("/proc/meminfo") as f:
            kb = int(f.readline().split()[1])
            mem = f"{kb / 2**20:.1f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    try:
        with open(binary, "rb") as f:
            digest = hashlib.sha256(f.read()).hexdigest()
        mtime = datetime.datetime.fromtimestamp(os.path.getmtime(binary)).isoformat(
            timespec="seconds")
    except OSError:
        digest = mtime = ""
    dirty = [l for l in sh(["git", "status", "--porcelain"]).splitlines()
             if "bench-compare/" not in l]
    return dict(
        date=datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        cpu_model=cpu, cpus=os.cpu_count(), memory=mem, kernel=platform.release(),
        python=platform.python_version(), crocoddyl=crocoddyl.__version__,
        numpy=np.__version__, croc_nthreads=NTHREADS, **constrained.versions(),
        sinew_bin=os.path.abspath(binary), sinew_version=sh([binary, "--version"]),
        sinew_bin_sha256=digest, sinew_bin_mtime=mtime,
        git_head=sh(["git", "rev-parse", "--short", "HEAD"]),
        git_dirty_files=len(dirty),
        loadavg_start=" ".join(open("/proc/loadavg").read().split()[:3])
        if os.path.exists("/proc/loadavg") else "",
    )


def g(v, nd=10):
    return f"{v:.{nd}g}"


def ms(v):
    return f"{v:.3f}" if v < 10 else f"{v:.1f}"


def make_rows(cases):
    rows = []
    for case in cases:
        for c in case["croc_results"]:
            for s in case["sinew_results"]:
                rel = (s["cost"] - c["cost"]) / abs(c["cost"])
                rows.append(dict(
                    case=case["key"], label=case["label"], rounds=case["rounds"], T=case["T"],
                    croc_solver=c["solver"] + f" (th_stop {c['th_stop']:g})",
                    croc_converged=c["converged"], croc_iters=c["iters"], croc_cost=c["cost"],
                    croc_median_ms=c["median_ms"], croc_min_ms=c["min_ms"],
                    croc_repeats=c["repeats"],
                    sinew_mode=s["mode"], sinew_converged=s["converged"],
                    sinew_status=s["status"], sinew_iters=s["iterations"],
                    sinew_cost=s["cost"], sinew_median_ms=s["median_ms"],
                    sinew_min_ms=s["min_ms"], sinew_repeats=s["repeats"],
                    speedup_median=c["median_ms"] / s["median_ms"],
                    speedup_min=c["min_ms"] / s["min_ms"], rel_cost_diff=rel))
    return rows


def render(info, rows, notes, argv):
    conv = (lambda it, ok: f"{it}" if ok else f"{it} (NOT conv.)")
    out = [f"# Sinew vs crocoddyl {info['crocoddyl']}, side by side in one run", ""]
    out += [f"* date: {info['date']}",
            f"* machine: {info['cpu_model']}, {info['cpus']} CPUs, {info['memory']} RAM, "
            f"Linux {info['kernel']}; load average at start {info['loadavg_start']}, "
            f"at end {info.get('loadavg_end', '')}",
            f"* crocoddyl {info['crocoddyl']} (PyPI wheel, problem.nthreads = "
            f"{info['croc_nthreads']}), numpy {info['numpy']}, Python {info['python']}",
            f"* sinew: `{info['sinew_bin']}` ({info['sinew_version']}, sha256 "
            f"{info['sinew_bin_sha256'][:12]}, built {info['sinew_bin_mtime']}); repository HEAD "
            f"{info['git_head']}, {info['git_dirty_files']} modified/untracked paths outside "
            f"bench-compare/",
            f"* command: `{' '.join(argv)}`",
            "* interleaved rounds per case: " + ", ".join(
                dict.fromkeys(f"{r['case']} {r['rounds']}" for r in rows)), ""]
    cols = ["problem", "T", "crocoddyl solver", "croc iters", "croc cost", "croc median ms",
            "sinew mode", "sinew iters", "sinew cost", "sinew median ms",
            "speed-up (croc/sinew median)", "rel. cost diff (sinew − croc) / abs(croc)"]
    out += ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        rel = f"{r['rel_cost_diff']:+.2e}"
        if abs(r["rel_cost_diff"]) > 1e-6:
            rel = f"**{rel}**"
        out.append("| " + " | ".join([
            r["label"],
            str(r["T"]), r["croc_solver"], conv(r["croc_iters"], r["croc_converged"]),
            g(r["croc_cost"]), ms(r["croc_median_ms"]), r["sinew_mode"],
            conv(r["sinew_iters"], r["sinew_converged"]), g(r["sinew_cost"]),
            ms(r["sinew_median_ms"]), f"{r['speedup_median']:.1f}×", rel]) + " |")
    out += ["", "Fastest solves (min ms; the best estimate of uncontended speed) and repeats:", ""]
    cols2 = ["problem", "T", "crocoddyl solver", "croc min ms", "croc reps", "sinew mode",
             "sinew status", "sinew min ms", "sinew reps", "speed-up (min)"]
    out += ["| " + " | ".join(cols2) + " |", "|" + "---|" * len(cols2)]
    for r in rows:
        out.append("| " + " | ".join([
            r["label"],
            str(r["T"]), r["croc_solver"], ms(r["croc_min_ms"]), str(r["croc_repeats"]),
            r["sinew_mode"], r["sinew_status"], ms(r["sinew_min_ms"]),
            str(r["sinew_repeats"]), f"{r['speedup_min']:.1f}×"]) + " |")
    out += ["", "Iteration counts: crocoddyl `iter + 1` when converged (backward passes, as in the "
            "anchors), Sinew's `iterations` as reported by `sinew bench`. Costs in **bold** differ "
            "by more than 1e-6 relative.", ""]
    if notes:
        out += ["## Notes", ""] + [f"* {n}" for n in notes] + [""]
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="few repeats, for a fast check")
    ap.add_argument("--with-c", action="store_true",
                    help="also run actuator C (about 1-1.7 s per crocoddyl solve)")
    ap.add_argument("--sinew-bin", default=os.path.join(REPO, "target", "release", "sinew"),
                    help="sinew binary (default: <repo>/target/release/sinew)")
    ap.add_argument("--rounds", type=int, default=None,
                    help="interleaved rounds per case (default 5, --quick 2)")
    ap.add_argument("--cases", default=None,
                    help="comma-separated subset of: unicycle-20, unicycle-boxed-20, unicycle-100, "
                         "unicycle-boxed-100, lqr-100, actuator-b, actuator-c, "
                         "point-mass-constrained, actuator-b-deflection")
    ap.add_argument("--deflection-limit", type=float, default=5e-4,
                    help="D (rad) of actuator-b-deflection (default 5e-4)")
    ap.add_argument("--out-dir", default=HERE, help="where results.md/json go (default: here)")
    args = ap.parse_args()
    binary = args.sinew_bin
    if not (os.path.isfile(binary) and os.access(binary, os.X_OK)):
        sys.exit(f"compare.py: no sinew binary at {binary} (build with `cargo build --release "
                 f"-p sinew-cli` or pass --sinew-bin)")
    rounds = args.rounds or (2 if args.quick else 5)
    cases = make_cases(args.quick, args.with_c or (args.cases and "actuator-c" in args.cases))
    constrained_keys = {c["key"] for c in constrained.make_cases(args.quick, 1.0)}
    want_constrained = constrained_keys
    if args.cases:
        want = set(args.cases.split(","))
        want_constrained = want & constrained_keys
        want -= constrained_keys
        unknown = want - {c["key"] for c in cases}
        if unknown:
            sys.exit(f"compare.py: unknown case(s) {sorted(unknown)}")
        cases = [c for c in cases if c["key"] in want]
    if args.rounds:
        for c in cases:
            c.pop("rounds", None)  # an explicit --rounds applies to every case

    info = machine_info(binary)
    argv = [os.path.relpath(sys.argv[0], REPO)] + sys.argv[1:]
    print(f"sinew {binary}; crocoddyl {crocoddyl.__version__}; {rounds} rounds", file=sys.stderr)
    t_start = time.perf_counter()
    notes = []
    for case in cases:
        t0 = time.perf_counter()
        case["rounds"] = run_case(case, binary, rounds)
        case["croc_results"] = [c.result() for c in case["croc"]]
        case["sinew_results"] = [s.result() for s in case["sinew"]]
        case["wall_s"] = time.perf_counter() - t0
        print(f"  {case['key']}: {case['wall_s']:.1f} s", file=sys.stderr, flush=True)
        for c in case["croc_results"]:
            exp = ANCHOR_COSTS.get((case["key"], c["solver"], c["th_stop"]))
            if exp is not None and abs(c["cost"] - exp) > 1e-6 * max(1.0, abs(exp)):
                notes.append(f"{case['key']}: crocoddyl {c['solver']} (th_stop {c['th_stop']:g}) "
                             f"cost {g(c['cost'])} differs from the anchors' {exp}")
            if not c["converged"]:
                notes.append(f"{case['key']}: crocoddyl {c['solver']} did not converge")
            if "rollout_cost" in c and abs(c["rollout_cost"] - c["cost"]) > 1e-8 * abs(c["cost"]):
                notes.append(f"{case['key']}: crocoddyl rollout cost {g(c['rollout_cost'])} "
                             f"!= solver cost {g(c['cost'])}")
        for s in case["sinew_results"]:
            if not s["converged"]:
                notes.append(f"{case['key']}: sinew {s['mode']} did not converge ({s['status']})")
            if not s["deterministic_across_blocks"]:
                notes.append(f"{case['key']}: sinew {s['mode']} iterations/cost differ between "
                             "blocks")
    constrained_rows, constrained_raw = constrained.run(binary, args.quick, want_constrained,
                                                        args.deflection_limit)
    for r in constrained_rows:
        if r["max_violation"] > 1e-6:
            notes.append(f"{r['case']}: {r['solver']} max violation {r['max_violation']:.1e}")
    info["loadavg_end"] = " ".join(open("/proc/loadavg").read().split()[:3]) \
        if os.path.exists("/proc/loadavg") else ""
    info["total_wall_s"] = time.perf_counter() - t_start
    rows = make_rows(cases)
    for r in rows:
        if abs(r["rel_cost_diff"]) > 1e-6:
            better = "lower" if r["sinew_cost"] < r["croc_cost"] else "HIGHER"
            notes.append(f"{r['case']}: sinew {r['sinew_mode']} cost {g(r['sinew_cost'], 12)} is "
                         f"{better} than crocoddyl {r['croc_solver']} {g(r['croc_cost'], 12)} by "
                         f"{r['rel_cost_diff']:+.2e} relative")
    md = render(info, rows, notes, argv) + "\n" + constrained.render(constrained_rows)
    os.makedirs(args.out_dir, exist_ok=True)
    with open(os.path.join(args.out_dir, "results.md"), "w") as f:
        f.write(md)
    raw = dict(machine=info, argv=argv, quick=args.quick, rows=rows, notes=notes,
               cases=[dict(key=c["key"], T=c["T"], rounds=c["rounds"], wall_s=c["wall_s"],
                           crocoddyl=c["croc_results"], sinew=c["sinew_results"])
                      for c in cases],
               constrained_rows=constrained_rows, constrained_cases=constrained_raw)
    with open(os.path.join(args.out_dir, "results.json"), "w") as f:
        json.dump(raw, f, indent=1)
    print(md)
    print(f"wrote {args.out_dir}/results.md and results.json ({info['total_wall_s']:.0f} s)",
          file=sys.stderr)


if __name__ == "__main__":
    main()
