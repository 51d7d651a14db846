"""One release of deprecation for the names that moved or were renamed in the split of aerostate.lmi.

Every old name a user may call still works, warns once with DeprecationWarning naming its new
home, and is the same object (or gives the same answer) as the new name.
"""

from __future__ import annotations

import importlib
import warnings
from functools import partial

import numpy as np
import pytest

import aerostate
import aerostate.lmi as lmi


@pytest.mark.parametrize("name", sorted(lmi.MOVED))
def test_every_moved_name_resolves_with_a_warning_naming_its_new_home(name):
    module, new = lmi.MOVED[name]
    with pytest.warns(DeprecationWarning, match=f"aerostate.lmi.{name} is deprecated; use {module}.{new}"):
        old = getattr(lmi, name)
    assert old is getattr(importlib.import_module(module), new)


def test_an_unknown_name_is_still_an_attribute_error():
    with pytest.raises(AttributeError):
        lmi.no_such_name  # noqa: B018


@pytest.fixture(scope="module")
def small():
    return aerostate.lpv(partial(aerostate.asapp, outboard_ea=0.33), 90.0, spans=(6.096, 6.858), modes=2, lags=1,
                         points=3)


def test_renamed_attributes_and_results_warn_and_agree(small):
    with pytest.warns(DeprecationWarning, match="LPVModel.spans is deprecated"):
        assert np.array_equal(small.spans, small.grid)
    c = aerostate.certify(small, (0.0, 1.0), decay=0.1, gamma=1e3, check_model=False)
    with pytest.warns(DeprecationWarning, match="Certificate.alpha is deprecated"):
        assert c.alpha == c.decay == 0.1
    res = aerostate.lmi.decay_rate(small, (0.0, 1.0), gamma=1e3, tolerance=0.2, check_model=False)
    with pytest.warns(DeprecationWarning, match="unpacking DecayRate as a tuple"):
        decay, cert = res
    assert res.status == "certified" and decay == res.decay and cert is res.certificate


def test_integer_directions_and_the_tuple_floquet_warn_and_agree(small):
    from aerostate.lpvmodel import floquet_multipliers, transit_limit

    new = transit_limit(small, "retraction", search_limit=2.0, tolerance=0.5)
    with pytest.warns(DeprecationWarning, match="direction=-1 is deprecated"):
        old = transit_limit(small, -1, search_limit=2.0, tolerance=0.5)
    assert (old.value, old.status) == (new.value, new.status)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        floquet = lmi.floquet
    with pytest.warns(DeprecationWarning, match="floquet_multipliers"):
        mu, T = floquet(small, 2.0)
    res = floquet_multipliers(small, 2.0)
    assert np.allclose(np.sort_complex(mu), np.sort_complex(res.multipliers)) and T == res.period
