"""Hand-built results (Plan, Track, Solution): their array fields are
converted and owned (a caller's list or array is never kept), and input that
is no array of the field's kind is a DahmError naming the field."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import dahm
from dahm.plan import check_plan


@pytest.fixture(scope="module")
def made():
    """A small free plan and track of dahm's own (no obstacles)."""
    m = dahm.Manipulator.vgt(3)
    p = dahm.plan(m, np.zeros(3, dtype=np.int64), np.array([0, 0, 1]))
    targets = np.stack([m.forward(np.array(c)) for c in ([0, 0, 1], [0, 1, 1])])
    tr = dahm.track(m, targets, start=np.zeros(3, dtype=np.int64))
    assert p.status == tr.status == "ok" and p.n_steps >= 1
    return m, p, tr


def of_lists(result, names):
    """`result` rebuilt from its array fields as nested lists, and the lists;
    the rebuilt one holds read-only arrays of the original's dtypes."""
    lists = {name: getattr(result, name).tolist() for name in names}
    rebuilt = dataclasses.replace(result, **lists)
    for name in names:
        a = getattr(rebuilt, name)
        assert isinstance(a, np.ndarray) and not a.flags.writeable and a.dtype == getattr(result, name).dtype
    return rebuilt, lists


def test_a_plan_of_lists_holds_arrays_of_its_own(made):
    # review 5, finding 1: the lists were kept, and check_plan raised AttributeError on them.
    m, p, _ = made
    q, lists = of_lists(p, ("configs", "goal", "clearances"))
    assert q.configs.dtype == np.int64 and q.clearances.dtype == np.float64
    lists["configs"][0][0] = 7  # the caller's list changes; the plan does not
    assert q == p and check_plan(m, q) is None


def test_a_plan_refuses_arrays_of_the_wrong_kind(made):
    _, p, _ = made
    rows = p.configs.tolist()
    cases = {
        "configs": [rows[0], rows[1][:-1]],  # ragged
        "goal": p.goal.astype(float),
        "clearances": ["far"] * p.n_steps,
    }
    for name, value in cases.items():
        with pytest.raises(dahm.InvalidInputError, match=f"^{name} (is not a rectangular array|must be a 1-D)"):
            dataclasses.replace(p, **{name: value})
    with pytest.raises(dahm.InvalidInputError, match="^configs must be a 2-D array of integers, got shape .* of bool"):
        dataclasses.replace(p, configs=p.configs.astype(bool))
    with pytest.raises(dahm.InvalidInputError, match=r"^goal must be a 1-D array of integers, got shape \(1, 3\)"):
        dataclasses.replace(p, goal=p.goal[None])


def test_a_plan_copies_a_callers_writable_array(made):
    _, p, _ = made
    configs = np.array(p.configs)
    q = dataclasses.replace(p, configs=configs)
    configs[-1, 0] += 1
    assert np.array_equal(q.configs, p.configs) and configs.flags.writeable


def test_a_track_of_lists_holds_arrays_of_its_own(made):
    _, _, tr = made
    t, lists = of_lists(tr, ("configs", "targets", "errors"))
    configs, errors = lists["configs"], lists["errors"]
    lists["targets"][0][0][0] = 9.0
    assert t == tr
    with pytest.raises(dahm.InvalidInputError, match="^configs is not a rectangular array"):
        dataclasses.replace(tr, configs=[configs[0], configs[1][:1]])
    with pytest.raises(
        dahm.InvalidInputError, match=r"^targets must be a 3-D array of real numbers, got shape \(2, 3\)"
    ):
        dataclasses.replace(tr, targets=np.zeros((2, 3)))
    with pytest.raises(dahm.InvalidInputError, match="^errors must be a 1-D array of real numbers, got .* of <U"):
        dataclasses.replace(tr, errors=["small"] * len(errors))
