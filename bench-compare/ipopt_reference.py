#!/usr/bin/env python3
"""Reference optima of Sinew's constrained problems from CasADi + IPOPT (exact Hessian, tol 1e-10).

Writes, next to this script, reference/actuator_b_deflection_ipopt.json and
reference/unicycle_control_norm_ipopt.json; the Rust test tests/constrained_ipopt.rs compares
Sinew's augmented-Lagrangian DDP with them. Both transcriptions are the ones Sinew solves:
multiple shooting on the same discrete dynamics (explicit Euler for the actuator, the unicycle's
own Euler step), x0 given, the same costs with no dt factor.

  * actuator B (sinew bench actuator-b --deflection-limit D): x = [θm, ωm, q, v], u = i (A),
    |i| ≤ 10 A, |θm/R − q| ≤ D on knots 1..T, D = 5e-4 rad, T = 1000, dt = 1e-4 s;
  * unicycle T = 20 (crocoddyl's: x0 = [−1, −1, 1], l = ½‖10x‖² + ½‖u‖², l_T = ½‖10x‖²,
    dt = 0.1 s) with the nonlinear control constraint v² + ω² ≤ 4 on every knot.

Usage: python3 -m venv .venv && .venv/bin/pip install casadi numpy
       .venv/bin/python bench-compare/ipopt_reference.py
"""
import json
import os
import time

import casadi as ca

HERE = os.path.dirname(os.path.abspath(__file__))
OPTS = {
    "ipopt.tol": 1e-10,
    "ipopt.constr_viol_tol": 1e-10,
    "ipopt.hessian_approximation": "exact",
    "ipopt.print_level": 0,
    "print_time": False,
    "ipopt.max_iter": 3000,
}


def actuator_b(deflection_limit=5e-4, horizon=1000):
    jm, jl, k, r = 1.38e-5, 8.5e-4, 588.0, 96.1
    dm, dl, cf, sharp, kt, mu = 0.003, 0.278, 0.1, 1.0, 60.3e-3, 0.78
    dt = 1e-4
    q_ref, w_q, w_u, w_qt, w_v = 0.05, 1e4, 1e-3, 1e4, 1e2

    def f(x, u):
        deflection = x[0] / r - x[2]
        motor = mu * kt * u - deflection * (k / r) - x[1] * dm - ca.tanh(x[1] * sharp) * cf
        load = deflection * k - x[3] * dl
        return ca.vertcat(x[1], motor / jm, x[3], load / jl)

    opti = ca.Opti()
    X = opti.variable(4, horizon + 1)
    U = opti.variable(1, horizon)
    cost = 0
    opti.subject_to(X[:, 0] == 0)
    for t in range(horizon):
        x, u = X[:, t], U[0, t]
        cost += w_q * (x[2] - q_ref) ** 2 + w_u * u ** 2
        opti.subject_to(X[:, t + 1] == x + dt * f(x, u))
        opti.subject_to(opti.bounded(-10.0, u, 10.0))
        xn = X[:, t + 1]
        opti.subject_to(opti.bounded(-deflection_limit, xn[0] / r - xn[2], deflection_limit))
    xt = X[:, horizon]
    cost += w_qt * (xt[2] - q_ref) ** 2 + w_v * (xt[3] ** 2 + (xt[1] / r) ** 2)
    opti.minimize(cost)
    opti.solver("ipopt", {**OPTS, "expand": True})
    start = time.perf_counter()
    sol = opti.solve()
    wall = time.perf_counter() - start
    xs = sol.value(X).T.tolist()
    us = [float(v) for v in sol.value(U).ravel()]
    deflections = [x[0] / r - x[2] for x in xs]
    return {
        "problem": "actuator-b",
        "deflection_limit_rad": deflection_limit,
        "horizon": horizon,
        "cost": float(sol.value(cost)),
        "max_abs_deflection_rad": max(abs(d) for d in deflections[1:]),
        "ipopt_iterations": int(sol.stats()["iter_count"]),
        "solve_s": wall,
        "u": us,
        "x": xs,
    }


def unicycle_control_norm(horizon=20, limit=2.0):
    dt = 0.1
    opti = ca.Opti()
    X = opti.variable(3, horizon + 1)
    U = opti.variable(2, horizon)
    opti.subject_to(X[:, 0] == ca.DM([-1.0, -1.0, 1.0]))
    cost = 0
    for t in range(horizon):
        x, u = X[:, t], U[:, t]
        cost += 0.5 * 100.0 * ca.sumsqr(x) + 0.5 * ca.sumsqr(u)
        nxt = ca.vertcat(
            x[0] + ca.cos(x[2]) * u[0] * dt, x[1] + ca.sin(x[2]) * u[0] * dt, x[2] + u[1] * dt
        )
        opti.subject_to(X[:, t + 1] == nxt)
        opti.subject_to(u[0] ** 2 + u[1] ** 2 <= limit ** 2)
    cost += 0.5 * 100.0 * ca.sumsqr(X[:, horizon])
    opti.minimize(cost)
    opti.solver("ipopt", {**OPTS, "expand": True})
    sol = opti.solve()
    return {
        "problem": "unicycle-control-norm",
        "horizon": horizon,
        "control_norm_limit": limit,
        "cost": float(sol.value(cost)),
        "ipopt_iterations": int(sol.stats()["iter_count"]),
        "u": sol.value(U).T.tolist(),
        "x": sol.value(X).T.tolist(),
    }


if __name__ == "__main__":
    os.makedirs(os.path.join(HERE, "reference"), exist_ok=True)
    for name, result in [
        ("actuator_b_deflection_ipopt.json", actuator_b()),
        ("unicycle_control_norm_ipopt.json", unicycle_control_norm()),
    ]:
        result["casadi"] = ca.__version__
        with open(os.path.join(HERE, "reference", name), "w") as out:
            json.dump(result, out)
        print(f"{name}: cost {result['cost']:.12g} after {result['ipopt_iterations']} IPOPT iterations")
