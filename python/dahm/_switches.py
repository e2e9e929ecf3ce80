"""The one check of a plan's switches against its configurations, for
`dahm.Plan` and for the viewer (which also takes plans of its caller's own
making)."""

from __future__ import annotations

import operator
from typing import Any

import numpy as np

from . import _convert as cv
from .errors import InvalidInputError

#: One step of a plan: the (module, from_state, to_state) triples of the
#: modules it switches, modules ascending.
Step = tuple[tuple[int, int, int], ...]


def _index(value: Any) -> int:
    """An integer of a switch triple: `operator.index` (10.5 is not one), and
    not a bool (as `dahm`'s integer arguments)."""
    if isinstance(value, (bool, np.bool_)):
        raise TypeError("a bool is not a module or a state")
    return operator.index(value)


def checked_switches(configs: np.ndarray, switches: Any, where: str = "") -> tuple[Step, ...]:
    """`switches` as tuples of integer triples, refused unless each step
    names exactly the modules whose state changes between its two
    configurations (`check_plan` samples the steps from the configurations,
    so each must say the same).

    Args:
        configs: (S + 1, N) integer configurations, checked by the caller.
        switches: The S steps, each (module, from_state, to_state) triples.
        where: What holds them, for the messages ("plan" names
            ``plan.switches``); empty for a `dahm.Plan`'s own fields.

    Raises:
        InvalidInputError: naming the step and what it should be.
    """
    at = f"{where}." if where else ""
    if isinstance(switches, (str, bytes)) or not hasattr(switches, "__len__"):
        raise InvalidInputError(f"{at}switches must be a sequence of steps, got {cv.shown(switches)}")
    if len(switches) != configs.shape[0] - 1:
        raise InvalidInputError(
            f"{where or 'a plan'} of {configs.shape[0]} configurations has {configs.shape[0] - 1} steps, "
            f"{at}switches has {len(switches)}"
        )
    steps = []
    for k, step in enumerate(switches):
        before, after = configs[k], configs[k + 1]
        expected = [(int(i), int(before[i]), int(after[i])) for i in np.flatnonzero(before != after)]
        name = f"{at}switches[{k}] (step {k})"
        try:
            given = [(_index(i), _index(a), _index(b)) for i, a, b in step]
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"{name} must be (module, from_state, to_state) triples, got {cv.shown(step)}"
            ) from None
        if not given and not expected:
            raise InvalidInputError(f"{name} switches no module: {at}configs[{k}] and {at}configs[{k + 1}] are equal")
        if given != expected:
            raise InvalidInputError(
                f"{name} is {cv.shown(given)}, but {at}configs[{k}] and {at}configs[{k + 1}] "
                f"differ in {cv.shown(expected)} (module, from_state, to_state), modules ascending"
            )
        steps.append(tuple(given))
    return tuple(steps)
