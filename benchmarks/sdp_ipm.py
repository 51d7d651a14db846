"""Benchmark of the structured certificate SDP solver against the Clarabel path: prints one JSON object.

Cases (ASAPP wing, EA 0.33c, spring GJ 1.0, 116 m/s, spans 6.096-7.62 m, gamma = 1000, no
decay, no acceleration): the default 12-state LPV model and a 20-state one (4 modes x 5),
rate boxes (0, 5) and (-5, 0) m/s. For each box:

* ``clarabel``: ``build_problem`` + ``solve_clarabel`` (cvxpy + Clarabel; the same SDP as
  ``aerostate.lmi.certificate.solve_grid``), median of ``--clarabel-repeat`` runs;
* ``structured``: ``build_problem`` + ``solve_structured``, median of ``--repeat`` runs;
* ``structured_early``: the same with early termination, ``accept`` = the library's dense
  re-check (``aerostate.lmi.check_certificate``: 8 spans per interval x 11 rates, margin < 0,
  and ``I <= P <= gamma I``) and ``stop_above = -margin``.

Every time is also given as a ratio to a baseline measured in the same run (median of one
dense ``numpy.linalg.eigvals`` of a random 12 x 12 and a 20 x 20 matrix): these machines are
shared and noisy, ratios are what to compare between runs.

Usage::

    python benchmarks/sdp_ipm.py                    # full (the 20-state Clarabel runs take minutes)
    python benchmarks/sdp_ipm.py --quick            # 12 states only, one Clarabel run per box
    python benchmarks/sdp_ipm.py --cvxopt           # also CVXOPT conelp + structured kktsolver (pip install cvxopt)
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from functools import partial

import numpy as np

import aerostate
from aerostate.lmi import Certificate, check_certificate
from aerostate.sdp import solve_structured
from aerostate.lmi.formulation import build_problem
from aerostate.sdp import solve_clarabel
from aerostate.threads import blas_threads

SPEED = 116.0
SPANS = (6.096, 7.62)
GAMMA = 1000.0
MARGIN = 1e-6
BOXES = ((0.0, 5.0), (-5.0, 0.0))


def median_time(fn, repeat: int):
    """Median wall time of ``repeat`` calls and the last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(statistics.median(times)), out


def baseline(size: int, repeat: int = 200) -> float:
    rng = np.random.default_rng(size)
    A = rng.standard_normal((size, size))
    with blas_threads(1):
        return median_time(lambda: np.linalg.eigvals(A), repeat)[0]


def dense_accept(model, grid, rates):
    """The caller's check: aerostate.lmi.check_certificate on the iterate, and I <= P <= gamma I."""
    def accept(P) -> bool:
        ev = np.linalg.eigvalsh(P)
        if ev[:, 0].min() < 1.0 - 1e-9 or ev[:, -1].max() > GAMMA * (1 + 1e-9):
            return False
        cert = Certificate("feasible", "", rates, (float(grid[0]), float(grid[-1])), 0.0, 0.0, GAMMA, grid,
                           np.nan, {}, P)
        return check_certificate(model, cert) < 0
    return accept


def solve_cvxopt_kkt(problem):
    """CVXOPT ``conelp`` (homogeneous embedding, its own NT scaling and stopping rules) with a custom
    ``kktsolver`` that forms and factors the same structured Schur complement as ``solve_structured``
    (the alternative design measured against it; needs ``cvxopt``, not a dependency of aerostate).
    Returns ``(status, objective, iterations)``."""
    from cvxopt import matrix, solvers

    from aerostate.sdp.kernel import Factor, Kernel

    K = Kernel(problem)
    f, nb = K.f, K.nb

    def to_blocks(v):  # CVXOPT 's' vectors: column-major f x f blocks, lower triangle significant
        Z = np.array(v).reshape(nb, f, f).transpose(0, 2, 1)
        return np.tril(Z) + np.swapaxes(np.tril(Z, -1), 1, 2)

    def from_blocks(Z):
        return matrix(np.ascontiguousarray(np.swapaxes(Z, 1, 2)).reshape(-1))

    def G(x, y, alpha=1.0, beta=0.0, trans="N"):
        if trans == "N":
            out = alpha * np.swapaxes(K.G(np.array(x).ravel()), 1, 2).reshape(-1)
        else:
            out = alpha * K.Gt(to_blocks(x))[0]
        y[:] = matrix(out + beta * np.array(y).ravel())

    def kktsolver(W):
        rti = np.array([np.array(r) for r in W["rti"]])  # R^-T
        V = rti @ np.swapaxes(rti, 1, 2)
        try:
            F = Factor(K.schur(V), K.g, K.m, K.tridiagonal)
        except np.linalg.LinAlgError as exc:
            raise ArithmeticError(str(exc)) from exc  # CVXOPT's signal for a singular KKT system

        def solve(x, y, z):  # on exit x = ux, z = W uz
            bx, bz = np.array(x).ravel(), to_blocks(z)
            ux = F.solve(bx + K.Gt(V @ bz @ V)[0])
            x[:] = matrix(ux)
            z[:] = from_blocks(np.swapaxes(rti, 1, 2) @ (K.G(ux) - bz) @ rti)
        return solve

    with blas_threads(1):
        sol = solvers.conelp(matrix(K.c), G, from_blocks(K.C), {"l": 0, "q": [], "s": [f] * nb},
                             kktsolver=kktsolver, options={"show_progress": False})
    return sol["status"], sol["primal objective"], sol["iterations"]


def bench_model(label: str, model, repeat: int, clarabel_repeat: int, base: float, cvxopt: bool = False) -> dict:
    grid = model.grid
    out = {"free_states": int(model.free_states), "grid_spans": int(grid.size), "boxes": {}}
    for rates in BOXES:
        def structured(early=False):
            p = build_problem(model, rates, grid, 0.0, GAMMA, 0.0, margin=MARGIN)
            if early:
                return solve_structured(p, accept=dense_accept(model, grid, rates), stop_above=-MARGIN)
            return solve_structured(p)

        t_s, r_s = median_time(structured, repeat)
        t_e, r_e = median_time(lambda: structured(True), repeat)
        t_c, r_c = median_time(lambda: solve_clarabel(build_problem(model, rates, grid, 0.0, GAMMA, 0.0,
                                                                    margin=MARGIN)), clarabel_repeat)
        dense = None
        if r_s.P is not None:
            dense = check_certificate(model, Certificate("feasible", "", rates, (float(grid[0]), float(grid[-1])),
                                                         0.0, 0.0, GAMMA, grid, np.nan, {}, r_s.P))
        out["boxes"][f"{rates[0]:g}..{rates[1]:g}"] = {
            "clarabel": {"time_s": t_c, "ratio_to_baseline": t_c / base, "status": r_c.status,
                         "verdict": r_c.verdict, "margin": r_c.value, "dual_bound": r_c.dual_bound,
                         "iterations": r_c.iterations, "message": r_c.message, "repeats": clarabel_repeat},
            "structured": {"time_s": t_s, "ratio_to_baseline": t_s / base, "speedup_vs_clarabel": t_c / t_s,
                           "status": r_s.status, "verdict": r_s.verdict, "margin": r_s.value,
                           "dual_bound": r_s.dual_bound, "iterations": r_s.iterations, "message": r_s.message,
                           "dense_recheck_margin": dense, "repeats": repeat},
            "structured_early": {"time_s": t_e, "ratio_to_baseline": t_e / base, "speedup_vs_clarabel": t_c / t_e,
                                 "status": r_e.status, "verdict": r_e.verdict, "iterations": r_e.iterations,
                                 "message": r_e.message, "repeats": repeat},
            "verdicts_agree": r_s.verdict == r_c.verdict == r_e.verdict,
            "cvxopt_kktsolver": None,
            "margin_difference": (r_s.value - r_c.value) if r_c.status == "optimal" else None,
        }
        if cvxopt:
            t_x, (st, obj, its) = median_time(lambda: solve_cvxopt_kkt(build_problem(model, rates, grid, 0.0, GAMMA,
                                                                                      0.0, margin=MARGIN)), repeat)
            out["boxes"][f"{rates[0]:g}..{rates[1]:g}"]["cvxopt_kktsolver"] = {
                "time_s": t_x, "ratio_to_baseline": t_x / base, "ratio_to_structured": t_x / t_s, "status": st,
                "margin": obj, "iterations": its}
    boxes = out["boxes"].values()
    out["certificate_time_s"] = {k: statistics.median(b[k]["time_s"] for b in boxes)
                                 for k in ("clarabel", "structured", "structured_early")}
    out["speedup_vs_clarabel"] = {k: out["certificate_time_s"]["clarabel"] / out["certificate_time_s"][k]
                                  for k in ("structured", "structured_early")}
    out["verdicts_agree"] = all(b["verdicts_agree"] for b in boxes)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="12 states only, one Clarabel run per box")
    ap.add_argument("--repeat", type=int, default=3, help="runs of the structured solver per box (median)")
    ap.add_argument("--clarabel-repeat", type=int, default=3, help="Clarabel runs per box, 12 states (median)")
    ap.add_argument("--clarabel-repeat-20", type=int, default=1, help="Clarabel runs per box, 20 states")
    ap.add_argument("--cvxopt", action="store_true", help="also CVXOPT conelp with the structured kktsolver")
    args = ap.parse_args()
    fam = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0)
    t0 = time.perf_counter()
    result = {"python": platform.python_version(), "numpy": np.__version__, "machine": platform.machine(),
              "case": {"wing": "asapp", "outboard_ea": 0.33, "spring_gj": 1.0, "speed": SPEED, "spans": SPANS,
                       "gamma": GAMMA, "margin": MARGIN, "decay": 0.0, "acceleration": 0.0,
                       "boxes": [list(b) for b in BOXES]}}
    b12, b20 = baseline(12), baseline(20)
    result["baseline_eigvals_s"] = {"12": b12, "20": b20}
    m12 = aerostate.lpv(fam, SPEED, spans=SPANS)
    result["states_12"] = bench_model("12", m12, args.repeat, 1 if args.quick else args.clarabel_repeat, b12,
                                      args.cvxopt)
    if not args.quick:
        m20 = aerostate.lpv(fam, SPEED, spans=SPANS, modes=4, lags=3)
        if m20.free_states != 20:
            raise SystemExit(f"modes=4, lags=3 gave {m20.free_states} free states, not 20")
        result["states_20"] = bench_model("20", m20, args.repeat, args.clarabel_repeat_20, b20, args.cvxopt)
    goals = {"structured_speedup_12_min": 10.0, "certificate_20_max_s": 2.0}
    goals["met_speedup_12"] = result["states_12"]["speedup_vs_clarabel"]["structured"] >= goals[
        "structured_speedup_12_min"]
    if "states_20" in result:
        goals["met_20_time"] = result["states_20"]["certificate_time_s"]["structured"] <= goals["certificate_20_max_s"]
    result["goals"] = goals
    result["wall_time_s"] = time.perf_counter() - t0
    print(json.dumps(result, indent=1, default=float))


if __name__ == "__main__":
    main()
