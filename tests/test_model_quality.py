"""The model-quality guard: an LPV model is certified only when it represents the wing.

References independent of the LPV model: p-k flutter of the full wing (exact Theodorsen, 8
in-vacuo modes) at every grid span, and the exact matrices at the mid-interval spans. Issue 22
item 3: a 2-mode, 2-point model at 1000 m/s was "certified to search limit" in both directions
although the wing flutters at 120-137 m/s.
"""

import json
from functools import partial

import numpy as np
import pytest

import aerostate
from aerostate.cli import main
from aerostate.errors import InvalidParameterError
from aerostate.lmi.quality import (FLUTTER_TOLERANCE, NOT_REPRESENTATIVE, REPRESENTATIVE, model_quality)

FAM = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0)


@pytest.fixture(scope="module")
def bad():
    """The issue's model: 2 modes, 1 lag, 2 grid spans, at 1000 m/s."""
    return aerostate.lpv(FAM, 1000.0, modes=2, lags=1, points=2)


@pytest.fixture(scope="module")
def good():
    """The default model size (3 modes, 2 lags, 5 spans) at 100 m/s, below flutter."""
    return aerostate.lpv(FAM, 100.0)


def test_the_default_model_passes_against_p_k_at_every_grid_span(good):
    q = model_quality(good)
    assert q.status == REPRESENTATIVE and q.ok
    for L, v_model, v_pk in zip(q.spans, q.model_flutter, q.pk_flutter):
        ref = aerostate.flutter(FAM(L)).flutter_speed          # p-k of the wing, computed again here
        assert v_pk == pytest.approx(ref, rel=1e-9)
        assert abs(v_model - ref) <= FLUTTER_TOLERANCE * ref
    assert 119.0 < min(q.pk_flutter) < max(q.pk_flutter) < 138.0    # the issue's 120-137 m/s over the range


def test_the_issue_model_fails_and_says_why(bad):
    q = model_quality(bad)
    assert q.status == NOT_REPRESENTATIVE and not q.ok
    assert q.model_flutter == (None, None) and all(v is not None for v in q.pk_flutter)
    assert "frozen-stable while p-k finds the wing unstable" in q.message
    assert q.interpolation_error > 0.1 and "mid-interval error of A" in q.message


def test_every_entry_point_that_certifies_refuses_it(bad):
    c = aerostate.certify(bad, rates=(0.0, 2.0), gamma=1e3)
    assert c.status == "model_not_representative" and not c.feasible and "p-k" in c.message
    [r] = aerostate.rate_limits(bad, [1000.0], search_limit=2.0, tolerance=0.5, simulate=False)
    assert (r.status, r.extension_limit, r.retraction_limit) == (NOT_REPRESENTATIVE, None, None)
    rec = r.as_dict()
    assert rec["model_status"] == NOT_REPRESENTATIVE and rec["model_pk_flutter"][0] is not None
    env = aerostate.morphing_envelope(FAM, [1000.0], search_limit=2.0, tolerance=0.5, pk=False, truth=(),
                                      modes=2, lags=1, points=2)
    assert env.rows[0]["status"] == NOT_REPRESENTATIVE and "model_check" in env.rows[0]
    s = aerostate.synthesize(bad, rates=(-1.0, 1.0), gamma=1e3)
    assert s.status == NOT_REPRESENTATIVE and not s.certified and np.isnan(s.gains).all()
    with pytest.raises(InvalidParameterError, match="does not represent the wing"):
        aerostate.certify(bad, rates=(0.0, 1.0), performance=("gust", "root_bending_moment"))


def test_a_closed_loop_is_judged_by_its_open_loop(bad):
    closed = bad.with_feedback(np.zeros((1, bad.free_states)))
    assert model_quality(closed) is model_quality(bad)
    assert aerostate.certify(closed, rates=(0.0, 1.0), gamma=1e3).status == "model_not_representative"


def test_check_model_false_certifies_the_model_alone(bad):
    c = aerostate.certify(bad, rates=(0.0, 2.0), gamma=1e3, check_model=False)
    assert c.status in ("feasible", "infeasible", "solver_failed")
    with pytest.raises(InvalidParameterError, match="check_model"):
        aerostate.certify(bad, rates=(0.0, 2.0), check_model="no")


def test_the_cli_refuses_it_with_exit_4_and_shows_the_guard(capsys):
    argv = ["rate-limits", "--workers", "1", "--quiet", "--no-pk", "--modes", "2", "--lags", "1", "--points", "2",
            "--search-limit", "2", "--tolerance", "0.5", "--speeds", "1000"]
    assert main(argv + ["--json"]) == 4
    [rec] = json.loads(capsys.readouterr().out)
    assert rec["status"] == NOT_REPRESENTATIVE and rec["extension_limit"] is None
    assert main(argv) == 4
    out = capsys.readouterr().out
    assert "refused/refused" in out and "model at 1000.00 m/s: does not represent the wing" in out


def test_the_guard_is_shown_for_a_good_model_too(good):
    [r] = aerostate.rate_limits(good, [100.0], search_limit=1.0, tolerance=0.5, simulate=False)
    assert r.model_quality is not None and r.model_quality.ok
    assert r.as_dict()["model_status"] == REPRESENTATIVE
    assert "frozen flutter" in r.as_dict()["model_check"]


def test_synthesize_checks_certify_options_before_solving(good):
    with pytest.raises(InvalidParameterError, match="certify_options.*bogus"):
        aerostate.synthesize(good, certify_options={"bogus": 1})
