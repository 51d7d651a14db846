"""Numbers of docs/control.md (the closed-loop envelope of the report)."""

from __future__ import annotations

from functools import lru_cache

from . import number
from ._cache import disk_cached


def _envelope() -> dict:
    import tempfile

    from aerostate.studies.closed_loop import ClosedLoopConfig, run_closed_loop

    with tempfile.TemporaryDirectory() as d:
        run = run_closed_loop(d, ClosedLoopConfig(), workers=1, progress=False)
    vf = run.flutter_speed
    recs = run.records
    open_ok = [r["speed"] / vf for r in recs if r["open_extension_limit"] is not None]
    lost = [r for r in recs if r.get("fixed_frozen_max_real", -1.0) > 0]
    effort = [r["scheduled_effort_bound"] for r in recs if r["scheduled_effort_bound"] is not None]
    return {"vf": vf, "vd": run.design_speed, "open_last": max(open_ok), "effort_lo": min(effort),
            "effort_hi": max(effort), "lost": lost[0]["speed"] / vf, "lost_re": lost[0]["fixed_frozen_max_real"]}


@lru_cache(maxsize=None)
def _cl() -> dict:
    return disk_cached("control.closed_loop_envelope", _envelope, __file__)


number("control.cl_vf", fmt="{:.2f}", rel=1e-4, slow=True)(lambda: _cl()["vf"])
number("control.cl_vd", fmt="{:.2f}", rel=1e-4, slow=True)(lambda: _cl()["vd"])
number("control.cl_open_last", fmt="{:.2f}", abs=1e-6, slow=True)(lambda: _cl()["open_last"])
number("control.cl_effort_lo", fmt="{:.2e}", rel=0.02, slow=True)(lambda: _cl()["effort_lo"])
number("control.cl_effort_hi", fmt="{:.2e}", rel=0.02, slow=True)(lambda: _cl()["effort_hi"])
number("control.cl_fixed_lost", fmt="{:.2f}", abs=1e-6, slow=True)(lambda: _cl()["lost"])
number("control.cl_fixed_lost_re", fmt="{:+.2f}", abs=0.02, slow=True)(lambda: _cl()["lost_re"])
