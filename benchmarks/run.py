"""aerostate benchmarks: prints one JSON object.

Every time is reported with a baseline measured in the same run, one dense
``numpy.linalg.eigvals`` of a matrix of the relevant size (these machines are noisy,
so ratios are what to compare between runs).

Usage::

    python benchmarks/run.py            # all benchmarks
    python benchmarks/run.py --quick    # fewer repetitions
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from typing import Callable

import numpy as np

import aerostate
from aerostate.model import build_model
from aerostate.stability.pk import pk_flutter


def best_time(fn: Callable[[], object], repeat: int) -> float:
    """Best wall time of ``repeat`` calls (s)."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return float(best)


def first_order_matrix(wing: aerostate.Wing) -> np.ndarray:
    """Full-order first-order system matrix [[0, I], [-M^-1 K, 0]] of a wing (the eigvals baseline)."""
    s = aerostate.structure.structural_matrices(wing)
    n = s.mass.shape[0]
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -np.linalg.solve(s.mass, s.stiffness)
    return A


def bench_foundation(repeat: int) -> dict:
    wing = aerostate.goland()
    A = first_order_matrix(wing)
    t_eig = best_time(lambda: np.linalg.eigvals(A), repeat)
    model = build_model(wing)
    t_model = best_time(lambda: build_model(wing), repeat)
    t_pk = best_time(lambda: pk_flutter(model, wing.density), repeat)
    full = build_model(wing, modes=None)
    t_div = best_time(lambda: aerostate.divergence(full), repeat)
    t_div_total = best_time(lambda: aerostate.divergence(wing), repeat)
    r = pk_flutter(model, wing.density)
    return {
        "baseline_eigvals_s": t_eig,
        "baseline_size": A.shape[0],
        "goland_pk_s": t_pk,
        "goland_pk_ratio": t_pk / t_eig,
        "goland_pk_target_ratio": 5.0,
        "goland_pk_eig_calls": r.stats["eig_calls"],
        "goland_pk_speed_steps": r.stats["speed_steps"],
        "goland_flutter_speed": r.flutter_speed,
        "goland_model_build_s": t_model,
        "goland_model_build_ratio": t_model / t_eig,
        "goland_divergence_s": t_div,
        "goland_divergence_ratio": t_div / t_eig,
        "goland_divergence_with_assembly_s": t_div_total,
        "goland_divergence_with_assembly_ratio": t_div_total / t_eig,
    }


def bench_morphing(repeat: int, study: bool) -> dict:
    """The default ASAPP model: one frozen-time flutter point, and the full default study."""
    import resource
    import tempfile

    from aerostate.studies.frozen import StudyConfig, run_study

    wing = aerostate.asapp(6.111, 0.13, 0.01)
    A = first_order_matrix(wing)
    t_eig = best_time(lambda: np.linalg.eigvals(A), repeat)
    model = build_model(wing)
    j = pk_flutter(model, wing.density).flutter_mode
    m10 = model.at_rate(10.0)
    t_point = best_time(lambda: pk_flutter(m10, wing.density, flutter_mode=j), repeat)
    t_build = best_time(lambda: build_model(wing), repeat)
    out = {
        "asapp_baseline_eigvals_s": t_eig,
        "asapp_baseline_size": A.shape[0],
        "asapp_model_build_s": t_build,
        "asapp_model_build_ratio": t_build / t_eig,
        "asapp_flutter_point_s": t_point,
        "asapp_flutter_point_ratio": t_point / t_eig,
    }
    if study:
        cfg = StudyConfig()
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            res = run_study(d, cfg, workers=2, progress=False)
            wall = time.perf_counter() - t0
        children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
        self_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
        out.update({
            "study_points": len(res.rows),
            "study_workers": 2,
            "study_wall_s": wall,
            "study_target_s": 20.0,
            "study_per_point_ms": 1e3 * wall / len(res.rows),
            "study_per_point_per_worker_ms": 2e3 * wall / len(res.rows),
            "study_per_point_ratio": (2 * wall / len(res.rows)) / t_eig,
            "study_peak_rss_worker_mib": children,
            "study_peak_rss_main_mib": self_rss,
        })
    return out


def bench_statespace(repeat: int) -> dict:
    """RFA fit, one state-space build, and flutter from state-space eigenvalues over speed."""
    from aerostate.aero.rfa import _optimal_lags, fit_theodorsen
    from aerostate.stability.ss import ss_flutter

    wing = aerostate.goland()
    sys = aerostate.statespace(wing, 120.0)
    A = sys.A
    t_eig = best_time(lambda: np.linalg.eigvals(A), 5 * repeat)

    def rfa_uncached():
        _optimal_lags.cache_clear()
        fit_theodorsen(4)

    t_rfa = best_time(rfa_uncached, repeat)
    t_rfa_cached = best_time(lambda: fit_theodorsen(4), repeat)
    t_build = best_time(lambda: aerostate.statespace(wing, 120.0), repeat)
    model = build_model(wing)
    t_ss = best_time(lambda: ss_flutter(model, wing.density), repeat)
    r = ss_flutter(model, wing.density)
    asapp = aerostate.asapp(6.111, 0.13, 0.01)
    sys2 = aerostate.statespace(asapp, 90.0)
    t_eig2 = best_time(lambda: np.linalg.eigvals(sys2.A), 5 * repeat)
    t_build2 = best_time(lambda: aerostate.statespace(asapp, 90.0), repeat)
    return {
        "ss_states": int(A.shape[0]),
        "ss_baseline_eigvals_s": t_eig,
        "rfa_fit_s": t_rfa,
        "rfa_fit_ratio": t_rfa / t_eig,
        "rfa_fit_cached_s": t_rfa_cached,
        "ss_build_goland_s": t_build,
        "ss_build_goland_ratio": t_build / t_eig,
        "ss_build_target_ratio": 20.0,
        "ss_build_asapp_states": int(sys2.A.shape[0]),
        "ss_build_asapp_ratio": t_build2 / t_eig2,
        "ss_flutter_goland_s": t_ss,
        "ss_flutter_goland_ratio": t_ss / t_eig,
        "ss_flutter_goland_speed": r.flutter_speed,
        "ss_flutter_eig_calls": r.stats["eig_calls"],
    }


def bench_time_domain(quick: bool) -> dict:
    """The time-varying layer on the default ASAPP model (EA 0.33, spring 100 %, 16 + 6 elements, 8 modes).

    ``maneuver_2s``: 6.096 -> 7.62 m at 10 m/s, then held to t = 2 s, at 120 m/s, Magnus step
    5e-4 s (the family is built once, outside the timing). Timed with single-threaded BLAS
    (as the time-domain study runs its cases) and, once, with the default BLAS pool.
    ``time_domain_boundary_point``: one whole-maneuver boundary (10 m/s extension) as the
    time-domain study computes it (simulations from the flutter-mode shape, root finding).
    """
    from functools import partial

    from aerostate.aero.rfa import fit_theodorsen
    from aerostate.timedomain import aero_family, simulate
    from aerostate.schedule import ramp
    from aerostate.lti import system_matrices
    from aerostate.threads import blas_threads
    from aerostate.timedomain import flutter_reference, maneuver_boundary
    from aerostate.schedule import maneuver_schedule as whole_maneuver

    family = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0)
    t0 = time.perf_counter()
    fam = aero_family(family, (6.096, 7.62))
    t_family = time.perf_counter() - t0
    A = system_matrices(fam.at(6.096), 120.0, 1.225, theodorsen_fit=fit_theodorsen(4), loads=fam.loads(6.096)).A
    sched = ramp(6.096, 7.62, 10.0)
    runs = []

    def maneuver():
        runs.append(simulate(fam, 120.0, sched, method="magnus4", step=5e-4, t_end=2.0))

    with blas_threads(1):
        t_eig = best_time(lambda: np.linalg.eigvals(A), 20)
    t_man = best_time(maneuver, 1 if quick else 3)  # simulate limits BLAS to one thread itself
    sim = runs[-1]
    out = {
        "td_baseline_eigvals_s": t_eig,
        "td_baseline_size": int(A.shape[0]),
        "td_family_build_s": t_family,
        "maneuver_2s_s": t_man,
        "maneuver_2s_ratio": t_man / t_eig,
        "maneuver_2s_target_s": 10.0,
        "maneuver_2s_rhs_calls": int(sim.stats["rhs_calls"]),
        "maneuver_2s_steps": int(sim.t.size - 1),
        "maneuver_2s_success": bool(sim.success),
    }
    v0 = pk_flutter(build_model(family(6.111)), 1.225).flutter_speed
    ref = flutter_reference(fam, 6.111, 1.01 * v0)
    with blas_threads(1):
        t0 = time.perf_counter()
        b = maneuver_boundary(fam, whole_maneuver(10.0), ref, v0, step=5e-4)
        t_b = time.perf_counter() - t0
    out.update({
        "time_domain_boundary_point_s": t_b,
        "time_domain_boundary_point_ratio": t_b / t_eig,
        "time_domain_boundary_point_status": b.status,
        "time_domain_boundary_point_speed": b.speed,
        "time_domain_boundary_point_simulations": b.evaluations,
    })
    return out


def bench_norms(quick: bool, study: bool) -> dict:
    """Norms, round trips and periodic morphing (issue 13), default ASAPP family (EA 0.33, spring 100 %).

    ``floquet_monodromy_2ms``: one monodromy matrix over one period of a triangle wave 6.096 <-> 7.62 m
    at 2 m/s (smoothed turns; Magnus step as the study's, 1.25e-3 s), 128 m/s, default model (8 modes,
    4 lags: 48 states without the gust lags) and a small one (3 modes, 2 lags: 12 states); each
    against one ``eigvals`` of a matrix of the same size. Target (issue): under 2 s.
    ``adiabatic_prediction_study``: :func:`aerostate.studies.timedomain.predict` of the default study
    (six cases, every rate and norm; no simulation). Target: under 10 s.
    ``time_domain_study``: the whole default time-domain study (five norms, local, maneuver, round-trip
    and Floquet rows) on two workers in a fresh folder (only without ``--no-study``; minutes).
    """
    import tempfile
    from functools import partial

    from aerostate.studies.timedomain import TimeDomainConfig, predict, run_time_domain
    from aerostate.studies.timedomain.periodic import triangle_schedule
    from aerostate.threads import blas_threads
    from aerostate.timedomain import aero_family, floquet, maneuver_step

    family = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0)
    sched = triangle_schedule(2.0, (6.096, 7.62), 1.0, 0.1)
    out = {}
    baselines = {}
    for tag, modes, lags in (("", 8, 4), ("_small", 3, 2)):
        fam = aero_family(family, (6.096, 7.62), modes=modes)
        res = floquet(fam, 128.0, sched, step=maneuver_step(2.0), lags=lags)      # warm: family system assembled
        A = res.monodromy
        with blas_threads(1):
            t_eig = baselines[tag] = best_time(lambda: np.linalg.eigvals(A), 20)
        t = best_time(lambda: floquet(fam, 128.0, sched, step=maneuver_step(2.0), lags=lags), 1 if quick else 3)
        out.update({f"floquet_monodromy_2ms{tag}_s": t, f"floquet_monodromy_2ms{tag}_ratio": t / t_eig,
                    f"floquet_monodromy_2ms{tag}_states": int(A.shape[0]), f"floquet_monodromy_2ms{tag}_steps": res.steps,
                    f"floquet_baseline_eigvals{tag}_s": t_eig, f"floquet_monodromy_2ms{tag}_status": res.status})
    out["floquet_monodromy_target_s"] = 2.0
    t_eig = baselines[""]                     # the default model's size for the study-level timings
    t0 = time.perf_counter()
    rows = predict()
    t_pred = time.perf_counter() - t0
    out.update({"adiabatic_prediction_study_s": t_pred, "adiabatic_prediction_study_ratio": t_pred / t_eig,
                "adiabatic_prediction_study_rows": len(rows), "adiabatic_prediction_study_target_s": 10.0,
                "adiabatic_prediction_baseline_eigvals_s": t_eig})
    if study:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            res = run_time_domain(tmp, TimeDomainConfig(), workers=2, progress=False)
            t_study = time.perf_counter() - t0
        out.update({"time_domain_study_s": t_study, "time_domain_study_ratio": t_study / t_eig,
                    "time_domain_study_rows": len(res.rows)})
    return out


def median_time(fn: Callable[[], object], repeat: int) -> tuple[float, object]:
    """Median wall time of ``repeat`` calls (s) and the last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def bench_lpv(quick: bool) -> dict:
    """LPV model and LMI certificates, default ASAPP family (EA 0.33, spring 100 %).

    Default model: 3 modes x (2 + 2 lags) = 12 aeroelastic states on 5 grid spans over
    6.096-7.62 m (``--quick``: 2 modes, 1 lag). ``certificate_*``: one ``certify`` of the
    extension box (0, 5) m/s at 116 m/s with gamma 1e3 (SDP plus dense re-check, refinements
    included), median of 3 (Clarabel: of 2), by the structured solver with early termination
    (the default), without it, and by Clarabel (the reference path). ``rate_limit_pair_*``:
    ``rate_limits`` with the default (relative) specification at 116 and 100 m/s, both
    directions, certificates only (``simulate=False``), median of 2; the Illinois search of
    the earlier code on the optimal margins for the solve count. ``certificate_20_states``:
    4 modes x (2 + 3 lags), box (0, 5) at 116 m/s. ``transit_limits``: the simulated one-way
    limits of the 116 m/s pair. Targets (issue 15): certificate >= 10x faster than Clarabel,
    pair <= 1 s at 116 m/s and <= 3 s at 100 m/s, 20-state certificate <= 2 s; issue 23: the pair
    converged in the grid of P (``rate_limits``' default) <= 5 s; ``report_envelopes_*`` (not with
    ``--quick``): the report's converged envelopes, 13 airspeeds x 2 wings, <= 120 s on 2 workers. The amplification
    curve and the escape rate: :func:`bench_rates`.
    """
    import warnings
    from functools import partial

    from aerostate.envelope import rate_limits
    from aerostate.lmi import certify
    from aerostate.lpvmodel import transit_limit

    warnings.simplefilter("ignore")  # cvxpy's "may be inaccurate": every certificate is re-checked
    family = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0)
    opts = {"modes": 2, "lags": 1} if quick else {}
    t0 = time.perf_counter()
    model = aerostate.lpv(family, 116.0, **opts)
    t_build = time.perf_counter() - t0
    m100 = aerostate.lpv(family, 100.0, **opts)
    f = model.free_states
    A = model.A(6.858)[:f, :f]
    t_eig = best_time(lambda: np.linalg.eigvals(A), 50)
    box = (0.0, 5.0)
    t_s, c_s = median_time(lambda: certify(model, box, gamma=1e3, check_model=False), 3)
    t_f, c_f = median_time(lambda: certify(model, box, gamma=1e3, early=False, check_model=False), 3)
    t_c, c_c = median_time(lambda: certify(model, box, gamma=1e3, solver="clarabel", check_model=False), 2)
    t_116, p116 = median_time(lambda: rate_limits(model, [116.0], simulate=False, check_model=False)[0], 2)
    t_100, p100 = median_time(lambda: rate_limits(m100, [100.0], simulate=False, check_model=False)[0], 2)
    t_ill, pill = median_time(lambda: rate_limits(m100, [100.0], simulate=False, early=False,
                                                  search="illinois", check_model=False)[0], 1)
    m20 = aerostate.lpv(family, 116.0, modes=4, lags=3) if not quick else model
    t_20, c_20 = median_time(lambda: certify(m20, box, gamma=1e3, check_model=False), 3)
    t_tr, _ = median_time(lambda: [transit_limit(model, s, (6.096, 7.62), p116.decay, p116.amplification)
                                   for s in ("extension", "retraction")], 1)
    record_116 = p116.as_dict()
    envelopes = {} if quick else bench_report_envelopes(t_eig)
    return {**envelopes,
        "lpv_states": model.size, "lpv_free_states": f, "lpv_grid_spans": int(model.grid.size),
        "lpv_build_s": t_build, "lpv_baseline_eigvals_s": t_eig,
        "lpv_interpolation_error_A": model.interpolation_error["A"],
        "certificate_structured_s": t_s, "certificate_structured_ratio": t_s / t_eig,
        "certificate_structured_iterations": c_s.solver.get("iterations"), "certificate_status": c_s.status,
        "certificate_structured_full_s": t_f, "certificate_structured_full_ratio": t_f / t_eig,
        "certificate_clarabel_s": t_c, "certificate_clarabel_ratio": t_c / t_eig,
        "certificate_speedup_vs_clarabel": t_c / t_s, "certificate_speedup_full_vs_clarabel": t_c / t_f,
        "certificate_speedup_target": 10.0,
        "certificate_margins_structured_full_clarabel": [c_f.solver.get("grid_margin"), c_c.solver.get("grid_margin")],
        "certificate_lmis": c_s.solver["lmis"], "certificate_lmi_size": f,
        "rate_limit_pair_116_s": t_116, "rate_limit_pair_116_ratio": t_116 / t_eig,
        "rate_limit_pair_116_target_s": 1.0, "rate_limit_pair_116_solves": p116.solves,
        "rate_limit_pair_116_converged": p116.converged, "rate_limit_pair_116_converged_target_s": 5.0,
        "rate_limit_pair_116_grid_spans": [record_116["extension_grid_spans"], record_116["retraction_grid_spans"]],
        "rate_limit_pair_116": [p116.extension_limit, p116.retraction_limit, p116.status],
        "rate_limit_pair_100_s": t_100, "rate_limit_pair_100_ratio": t_100 / t_eig,
        "rate_limit_pair_100_target_s": 3.0, "rate_limit_pair_100_solves": p100.solves,
        "rate_limit_pair_100": [p100.extension_limit, p100.retraction_limit, p100.status],
        "rate_limit_pair_100_illinois_s": t_ill, "rate_limit_pair_100_illinois_solves": pill.solves,
        "rate_limit_pair_100_illinois": [pill.extension_limit, pill.retraction_limit],
        "certificate_20_states": m20.free_states, "certificate_20_states_s": t_20,
        "certificate_20_states_target_s": 2.0, "certificate_20_states_status": c_20.status,
        "certificate_20_states_refinements": c_20.solver.get("refinements"),
        "transit_limits_116_s": t_tr, "transit_limits_116_ratio": t_tr / t_eig,
        **bench_rates(family, opts, t_eig),
    }


def bench_report_envelopes(t_eig: float) -> dict:
    """The report's converged envelopes (both wings, 13 airspeeds each, the report's search limit) from a cold case
    cache on 2 workers: ``report_envelopes_s`` and its ratio to the same-run eigvals; target 120 s (issue 23)."""
    import tempfile

    from aerostate.report.lpv_section import report_envelope_config
    from aerostate.studies.envelope import run_envelopes

    cfg = report_envelope_config()
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        run = run_envelopes(d, cfg, workers=2, progress=False)
        t = time.perf_counter() - t0
    recs = [r for e in run.envelopes for r in e.records()]
    return {"report_envelopes_s": t, "report_envelopes_ratio": t / t_eig, "report_envelopes_target_s": 120.0,
            "report_envelopes_airspeeds": len(recs),
            "report_envelopes_not_converged": sum(1 for r in recs for d in ("extension", "retraction")
                                                  if r.get(f"{d}_limit") is not None
                                                  and not r.get(f"{d}_converged", True))}


#: The benchmark's amplification curve: 7 rates (m/s) of the extension box at 100 m/s, decay 2.0 1/s.
CURVE_RATES = (0.0, 2.5, 5.0, 7.5, 10.0, 20.0, 30.0)


def bench_rates(family, opts: dict, t_eig: float) -> dict:
    """One amplification curve of 7 rates and one escape rate, as the report's rates section computes them.

    ``amplification_curve_7``: extension at 100 m/s, decay 2.0 1/s, rates ``CURVE_RATES``, P on 9 spans (the
    report's grid), the truth without the direct chattering search (``switching=False``, as in the report).
    ``escape_rate``: retraction from 7.62 m at 128 m/s (between the long and the short span's frozen flutter
    speeds), bound 20x, up to 30 m/s, tolerance 0.25 m/s, certified and simulated. Times and ratios to the
    same-run eigvals of the model's size (``t_eig``); targets (issue 23, section 5): <= 10 s each.
    """
    m100 = aerostate.lpv(family, 100.0, **opts)
    t_c, c = median_time(lambda: aerostate.amplification_curve(m100, CURVE_RATES, "extension", decay=2.0, grid=9,
                                                               switching=False, check_model=False), 1)
    m128 = aerostate.lpv(family, 128.0, **opts)
    t_e, e = median_time(lambda: aerostate.escape_rate(m128, start=7.62, check_model=False), 1)
    return {"amplification_curve_7_s": t_c, "amplification_curve_7_ratio": t_c / t_eig,
            "amplification_curve_7_target_s": 10.0, "amplification_curve_7_simulation_s": c.simulation_time,
            "amplification_curve_7_certified": [None if not np.isfinite(x) else float(x) for x in c.certified],
            "amplification_curve_7_simulated": [float(x) for x in c.simulated],
            "escape_rate_s": t_e, "escape_rate_ratio": t_e / t_eig, "escape_rate_target_s": 10.0,
            "escape_rate": [e.status, e.certified, e.simulated, e.stable_span], "escape_rate_evaluations":
            len(e.evaluations), **bench_rate_dependent(m100, t_eig)}


def bench_rate_dependent(model, t_eig: float) -> dict:
    """P(L, r) against P(L): extension box (0, 5) at 100 m/s, decay 0.1, a 0.2 s ramp's acceleration, P on
    9 spans, the smallest proven amplification of each (docs/lpv.md section 4). No target: the cost of the
    rate-dependent certificate, as a ratio to the P(L) one and to the same-run eigvals."""
    from aerostate.envelope.curve import proven_amplification
    from aerostate.specification import ramp_acceleration

    g = np.linspace(model.grid[0], model.grid[-1], 9)
    spans, acc = (float(g[0]), float(g[-1])), ramp_acceleration(5.0, 0.2)
    t_s, (a_s, _) = median_time(lambda: proven_amplification(model, (0.0, 5.0), spans, 0.1, acc, g), 1)
    t_r, c = median_time(lambda: aerostate.certify(model, rates=(0.0, 5.0), decay=0.1, gamma=None, acceleration=acc,
                                                   grid=g, lyapunov="span_rate", check_model=False), 1)
    return {"rate_dependent_s": t_r, "rate_dependent_ratio": t_r / t_eig, "rate_dependent_vs_span_only": t_r / t_s,
            "rate_dependent_amplification": [float(a_s), float(c.amplification)]}


def bench_dlm(quick: bool) -> dict:
    """Goland DLM flutter with a cold AIC cache and with the AICs cached, against strip-theory flutter.

    Cold: a fresh cache folder and an empty memory cache (every AIC computed by PanelAero).
    Cached: the same call again (tables from the memory cache; the disk cache serves a new
    process equally). Target (issue 21): a cached DLM flutter at most 3 times a strip flutter.
    """
    import tempfile

    from aerostate.aero import dlm

    wing = aerostate.goland()
    settings = dlm.DLM(panels=(6, 18)) if quick else dlm.DLM()
    A = first_order_matrix(wing)
    t_eig = best_time(lambda: np.linalg.eigvals(A), 20)
    old = os.environ.get("AEROSTATE_CACHE")
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["AEROSTATE_CACHE"] = tmp
        try:
            dlm.clear_memory_cache()
            t0 = time.perf_counter()
            r = aerostate.flutter(wing, aero=settings)
            t_cold = time.perf_counter() - t0
            t_cached = best_time(lambda: aerostate.flutter(wing, aero=settings), 3 if quick else 7)
            dlm.clear_memory_cache()
            t_disk = best_time(lambda: (dlm.clear_memory_cache(), aerostate.flutter(wing, aero=settings)), 3)
        finally:
            if old is None:
                os.environ.pop("AEROSTATE_CACHE", None)
            else:
                os.environ["AEROSTATE_CACHE"] = old
    t_strip = best_time(lambda: aerostate.flutter(wing), 3 if quick else 7)
    return {"dlm_panels": list(settings.panels), "dlm_baseline_eigvals_s": t_eig,
            "dlm_goland_flutter_speed": r.flutter_speed,
            "dlm_cold_s": t_cold, "dlm_cold_ratio": t_cold / t_eig,
            "dlm_cached_s": t_cached, "dlm_cached_ratio": t_cached / t_eig,
            "dlm_disk_cached_s": t_disk, "dlm_disk_cached_ratio": t_disk / t_eig,
            "strip_flutter_s": t_strip, "strip_flutter_ratio": t_strip / t_eig,
            "dlm_cached_over_strip": t_cached / t_strip, "dlm_cached_over_strip_target": 3.0,
            "dlm_disk_cached_over_strip": t_disk / t_strip}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-study", action="store_true", help="skip the full default studies (frozen and time-domain)")
    ap.add_argument("--only", choices=("foundation", "morphing", "statespace", "time_domain", "norms", "lpv", "dlm"),
                    help="run one group only")
    args = ap.parse_args()
    repeat = 3 if args.quick else 15
    out = {"python": platform.python_version(), "numpy": np.__version__, "aerostate": aerostate.__version__}
    groups = {"foundation": lambda: bench_foundation(repeat),
              "morphing": lambda: bench_morphing(repeat, study=not args.no_study),
              "statespace": lambda: bench_statespace(repeat), "time_domain": lambda: bench_time_domain(args.quick),
              "norms": lambda: bench_norms(args.quick, study=not args.no_study), "lpv": lambda: bench_lpv(args.quick),
              "dlm": lambda: bench_dlm(args.quick)}
    for name, fn in groups.items():
        if args.only in (None, name):
            out[name] = fn()
    out["load_average_1_5_15_min"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
