"""Equality and slices of results (issue 20, adversarial run 3, finding 6 and finding 11's fifth bullet)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import dahm


@pytest.fixture(scope="module")
def case(vgt_s_targets):
    return vgt_s_targets(4, 3)  # the asserts below count on these 4 targets


def test_batches_with_the_same_answers_are_equal(case):
    m, g, f, _ = case
    b = dahm.solve_batch(m, f, g, tol=(0.05, 0.1), trace=True)
    again = dahm.solve_batch(m, f, g, tol=(0.05, 0.1), trace=True)
    assert b == pickle.loads(pickle.dumps(b)) and b == again and not b != again
    assert b != dahm.solve_batch(m, f[:3], g, tol=(0.05, 0.1), trace=True)  # fewer answers
    assert b != dahm.solve_batch(m, f, g, tol=(0.05, 0.1))  # no traces
    assert b != dahm.solve_batch(m, f, g, tol=(0.05, 0.1), trace=True, seeds=[9, 8, 7, 6], method="refine")
    assert b != [b[i] for i in range(len(b))]
    with pytest.raises(TypeError):
        hash(b)


def test_a_batch_equals_a_copy_with_other_times_only(case):
    m, g, f, _ = case
    b = dahm.solve_batch(m, f, g)
    columns = {c.name: getattr(b, c.attribute) for c in dahm.batch.COLUMNS.values()}
    slower = dahm.batch.Batch(m, b.method, {**columns, "online_seconds": columns["online_seconds"] + 1.0}, 99.0)
    assert slower == b
    longer = dahm.Manipulator.vgt(20, link=dahm.model.PAPER_LINK * 1.01)  # the same configurations end elsewhere
    assert dahm.batch.Batch(longer, b.method, columns, b.wall_seconds) != b
    worse = dahm.batch.Batch(m, b.method, {**columns, "errors": columns["errors"] + 1e-12}, b.wall_seconds)
    assert worse != b


def test_a_slice_of_a_batch_is_the_list_of_its_solutions(case):
    m, g, f, _ = case
    b = dahm.solve_batch(m, f, g)
    assert b[1:3] == [b[1], b[2]]
    assert b[::-1] == [b[3], b[2], b[1], b[0]]
    assert b[10:] == []
    with pytest.raises(TypeError, match="integers or slices"):
        b[1.0]


def test_evaluations_compare_their_arrays(case):
    m, g, f, c = case
    ev = dahm.evaluate(m, f[0], c, g)
    assert ev == dahm.evaluate(m, f[0], c, g)
    assert not ev != dahm.evaluate(m, f[0], c, g)
    assert ev != dahm.evaluate(m, f[1], c, g)
    assert ev != dahm.evaluate(m, f[0], c[:2], g)  # other shapes: unequal, no error
    assert ev == pickle.loads(pickle.dumps(ev))
    assert ev != tuple(ev)
    nan = dahm.api.Evaluation(np.array([np.nan]), np.array([0.0]), np.array([True]))
    assert nan == dahm.api.Evaluation(np.array([np.nan]), np.array([0.0]), np.array([True]))
