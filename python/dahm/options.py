"""The options of a solve: `Options`, one frozen object holding the 14
keywords of `dahm.solve`, checked when it is made. Their defaults are read
once from the Rust core (its `Options::default()`), so Python and Rust
cannot disagree about them; `dahm.solve`, `dahm.solve_batch`, scene files
(`[solver]`) and `dahm.reference.solve` all read them from here.
"""

from __future__ import annotations

import contextlib
import dataclasses
import re
from collections.abc import Iterator, Mapping
from contextvars import ContextVar
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from . import _convert as cv
from . import _core
from .errors import InvalidInputError

#: Every method name `dahm.solve` takes: the core's (suthakorn, two-by-two,
#: iteration, paper, multi-module, refine, exhaustive), then the NumPy GA
#: baseline "ga" (docs/algorithm.md §6, §7, §10–§12).
METHODS: tuple[str, ...] = (*_core.METHODS, "ga")
#: The method that answers a target frame given as the goal of a plan or as
#: a track's targets (`dahm.plan`, `dahm.track`, ``dahm plan``;
#: docs/algorithm.md §17.6): one of the core's methods (not "ga").
GOAL_METHOD: str = "refine"
#: The frame estimates of undecided modules (docs/algorithm.md §3.5), as the core names them.
MEANS: tuple[str, ...] = tuple(_core.MEANS)
#: The collision modes (docs/algorithm.md §13): "grid", the paper's module-area
#: test on the grid, and "exact", a module's body against the shapes.
COLLISIONS: tuple[str, ...] = tuple(_core.COLLISIONS)
#: The methods that avoid the chain's collision with itself unless told not to
#: (docs/algorithm.md §16.3): those beyond the paper, the GA included.
SELF_COLLISION_METHODS: tuple[str, ...] = (*_core.SELF_COLLISION_METHODS, "ga")

# The core calls L `l`; every other option has the same name in both.
_PY_NAME = {"l": "L"}
#: The options each method reads beyond `READ_BY_ALL`, by their names in
#: `dahm.solve` (``threads`` its worker threads for one solve); it ignores the
#: others. The core's methods' lists are the core's (``Method::options``,
#: ``_core.METHOD_OPTIONS``); "ga" is the NumPy GA's (python/dahm/ga.py):
#: D's L, the weight W of F and its seed.
METHOD_OPTIONS: dict[str, tuple[str, ...]] = {
    **{method: tuple(_PY_NAME.get(o, o) for o in reads) for method, reads in _core.METHOD_OPTIONS.items()},
    "ga": ("L", "seed", "weight"),
}
#: The options every method reads: the core's (the method; the tolerance and
#: self-collision setting, which decide how any answer is measured; and
#: trace: a solution keeps the steps its method has, refine and exhaustive
#: have none, so ``trace=False`` asks nothing of them they do not do), and the
#: collision mode, which is not a core option (it goes with the obstacles).
READ_BY_ALL: tuple[str, ...] = (*_core.OPTIONS_READ_BY_ALL, "collision")
#: The options `ignored` does not flag though a method may not read them: a
#: seed names a run of any method (`dahm.solve_batch` gives every problem
#: one, and its answer i is ``dahm.solve(..., seed=seeds[i])``); a method
#: without random draws gives the same answer for every seed.
NOT_FLAGGED: tuple[str, ...] = ("seed",)

# The core's defaults, read once. The core calls L `l`; the collision mode is
# not a core option (it goes with the obstacles), and "grid" is the paper's.
_CORE: dict[str, Any] = _core.Options.defaults()


@dataclass(frozen=True, kw_only=True)
class Options:
    """The options of one solve, checked when made (docs/algorithm.md §6).

    Every field is a keyword of `dahm.solve` with the same name and default,
    and `dahm.solve(m, target, obstacles, **dataclasses.asdict(options))`
    solves with them; `dahm.solve_batch` takes the same keywords but
    ``seed`` (its ``seeds`` give one per target). The defaults are the Rust
    core's (``Options::default()``), read once at import. Options are
    immutable and hashable; `replace` makes a checked copy with some changed.

    Attributes:
        method: One of `dahm.METHODS`: "suthakorn", "two-by-two", "iteration"
            (inverse kinematics only), "paper" (the paper's method),
            "multi-module", "refine", "exhaustive" or "ga" (the genetic
            algorithm baseline). Default `'paper'`.
        iterations: N_itr, the iterations of the reconfiguration step, an int
            at least 0. Default `10`.
        weight: W >= 0, the price of a collision in escaping's E = D + W·COL
            and the GA's F = D + W·C*. Default `0.5`.
        seed: The seed of the method's random draws, in [0, 2**64).
            Default `0`.
        mean: The frame estimate of undecided modules, one of "module-means"
            and "workspace-mean" (docs/algorithm.md §3.5). Default
            `'module-means'`.
        max_loops: The most passes of the paper's loop before status
            "loop-limit" (an int >= 1). Default `1000`.
        L: The length weighting the angle in D (a number >= 0).
            Default `0.1`.
        k: Pending modules per search of "multi-module" (2 <= k <= N): a
            chain of 2 modules needs ``k=2`` (the paper's method then), as
            the default asks for 3. Default `3`.
        tol: None, or (position, angle) in length units and radians: an
            answer is then ``reached`` when it is collision-free and within
            both. Default `None`.
        trace: Whether the solution keeps its steps. Default `True`.
        collision: One of `COLLISIONS`: "grid" (the paper's module-area test,
            on the grid of a `dahm.Obstacles`) or "exact" (a module's body
            against the shapes; needs a `dahm.Obstacles`). Default `'grid'`.
        budget: "refine" only: the most evaluations it may spend (an int >= 1),
            or None for the core's ``DEFAULT_BUDGET``. Default `None`.
        restarts: "refine" only: the paper starts it runs (an int >= 1), or
            None for the core's ``DEFAULT_RESTARTS``. Default `None`.
        self_collision: Whether a module that meets another module of the
            chain (at least the manipulator's ``self_gap`` apart) collides
            (docs/algorithm.md §16): True or False, or None for the method's
            default — on for the methods beyond the paper
            (`SELF_COLLISION_METHODS`), off for "paper" and the inverse
            kinematics methods, which thereby stay the paper's. Default `None`.
    """

    method: str = _CORE["method"]
    iterations: int = _CORE["iterations"]
    weight: float = _CORE["weight"]
    seed: int = _CORE["seed"]
    mean: str = _CORE["mean"]
    max_loops: int = _CORE["max_loops"]
    L: float = _CORE["l"]
    k: int = _CORE["k"]
    tol: tuple[float, float] | None = _CORE["tol"]
    trace: bool = _CORE["trace"]
    collision: str = "grid"  # the paper's test; not a core option (the mode goes with the obstacles)
    budget: int | None = _CORE["budget"]
    restarts: int | None = _CORE["restarts"]
    self_collision: bool | None = _CORE["self_collision"]

    def __post_init__(self) -> None:
        """Checks every option and keeps it in its normal form (ints as int,
        numbers as float, ``tol`` as a tuple of two floats).

        Raises:
            InvalidInputError: naming the first bad option.
        """
        method = cv.as_name(self.method, "method")
        mean = cv.as_name(self.mean, "mean")
        if method not in METHODS:
            raise InvalidInputError(f"unknown method {cv.shown(method)}: expected one of {', '.join(METHODS)}")
        if mean not in MEANS:
            raise InvalidInputError(f"unknown mean {cv.shown(mean)}: expected one of {', '.join(MEANS)}")
        if not isinstance(self.trace, bool):
            raise InvalidInputError(f"trace must be True or False, got {cv.shown(self.trace)}")
        if self.self_collision is not None and not isinstance(self.self_collision, bool):
            raise InvalidInputError(f"self_collision must be True, False or None, got {cv.shown(self.self_collision)}")
        # The types here (integers, finite numbers, in the core's integer
        # ranges); the values' bounds are the core's (Options::check_values).
        checked = dict(
            iterations=cv.as_int(self.iterations, "iterations"),
            weight=cv.as_float(self.weight, "weight"),
            seed=cv.as_seed(self.seed),
            max_loops=cv.as_int(self.max_loops, "max_loops"),
            L=cv.as_float(self.L, "L"),
            k=cv.as_int(self.k, "k"),
            tol=cv.as_tol(self.tol),
            collision=as_collision(self.collision),
            budget=None if self.budget is None else cv.as_int(self.budget, "budget", 0, 2**64),
            restarts=None if self.restarts is None else cv.as_int(self.restarts, "restarts"),
        )
        for name, value in checked.items():
            object.__setattr__(self, name, value)
        # The GA's values are checked as the core's: the check needs no method.
        (self if method != "ga" else dataclasses.replace(self, method=_CORE["method"])).core().check_values()

    def replace(self, **changes: Any) -> Options:
        """A copy with some options changed, checked again.

        Args:
            **changes: Options by name, as for `Options(...)`.

        Returns:
            The new options.

        Raises:
            TypeError: for a name that is not an option.
            InvalidInputError: naming the first bad option.
        """
        return dataclasses.replace(self, **changes)

    def core(self) -> _core.Options:
        """The options as the Rust core takes them (all but ``collision``,
        which goes with the obstacles).

        Returns:
            A ``dahm._core.Options``.

        Raises:
            InvalidInputError: for a method the core does not run ("ga").
        """
        return _core.Options(
            method=self.method,
            iterations=self.iterations,
            weight=self.weight,
            seed=self.seed,
            mean=self.mean,
            max_loops=self.max_loops,
            l=self.L,
            k=self.k,
            trace=self.trace,
            tol=self.tol,
            budget=self.budget,
            restarts=self.restarts,
            self_collision=self.self_collision,
        )

    @property
    def avoids_itself(self) -> bool:
        """Whether the solve avoids the chain's collision with itself (the
        option, or the method's default)."""
        if self.self_collision is not None:
            return self.self_collision
        return self.method in SELF_COLLISION_METHODS


#: The option names, in the order of `dahm.solve`'s signature.
NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Options))
_DEFAULTS: dict[str, Any] = {f.name: f.default for f in dataclasses.fields(Options)}


def ignored(opts: Options, threads: int = 1) -> list[str]:
    """The options set to other than their default that ``opts.method``
    ignores (`METHOD_OPTIONS`; the seed is not flagged, `NOT_FLAGGED`),
    each as a warning's sentence.

    Args:
        opts: The options.
        threads: The worker threads asked for one solve (1, the default, is
            not flagged; 0 means one per core).

    Returns:
        One sentence per ignored option, e.g. "budget is ignored by method
        'ga' (read by refine)", in the order of `NAMES`.
    """
    reads = METHOD_OPTIONS[opts.method]
    given = [n for n in NAMES if n not in READ_BY_ALL + NOT_FLAGGED and getattr(opts, n) != _DEFAULTS[n]]
    given += ["threads"] if threads != 1 else []
    return [_ignored(name, opts.method) for name in given if name not in reads]


def read_by(method: str, options: dict[str, Any]) -> dict[str, Any]:
    """The options of ``options`` that ``method`` reads (`METHOD_OPTIONS`),
    with those every method reads and the seed: what to pass each method of
    a loop over methods that share one dict of options, so that none warns.

    Args:
        method: One of `METHODS`.
        options: Options by name, as `dahm.solve` takes them.

    Returns:
        A new dict.

    Raises:
        InvalidInputError: for an unknown method.
    """
    if method not in METHOD_OPTIONS:
        raise InvalidInputError(f"unknown method {cv.shown(method)}: expected one of {', '.join(METHODS)}")
    kept = (*METHOD_OPTIONS[method], *READ_BY_ALL, *NOT_FLAGGED)
    return {name: value for name, value in options.items() if name in kept}


def _ignored(name: str, method: str) -> str:
    """The sentence for option ``name`` that ``method`` ignores."""
    readers = [m for m in METHODS if name in METHOD_OPTIONS[m]]
    return f"{shown_name(name)} is ignored by method {method!r} (read by {', '.join(readers)})"


# How the option warnings name each option in this context: a caller that took
# the options under names of its own (the CLI's flags, a scene's [solver]
# keys) sets them around its calls with `named_as`, so that the warning is
# worded with them where it is made (rewriting its text afterwards broke with
# any change of wording). A context variable, not an argument of dahm.solve,
# dahm.plan, ...: the names are the caller's business, not the library's API.
_NAMES_SHOWN: ContextVar[Mapping[str, str]] = ContextVar("dahm_option_names", default=MappingProxyType({}))


@contextlib.contextmanager
def named_as(names: Mapping[str, str]) -> Iterator[None]:
    """Within the block, the warnings of this thread (or task), and the
    errors of the core it raises, name option ``name`` as ``names[name]``
    (an option not in ``names`` by its own name).

    Args:
        names: The name to show, by option name (`NAMES`, ``threads``).
    """
    token = _NAMES_SHOWN.set(names)
    try:
        yield
    finally:
        _NAMES_SHOWN.reset(token)


def shown_name(name: str) -> str:
    """How a warning names option ``name`` here (see `named_as`).

    Args:
        name: The option's name in `dahm.solve`.

    Returns:
        The caller's name for it, or ``name``.
    """
    return _NAMES_SHOWN.get().get(name, name)


# An option named in a sentence of the core (a solution's warnings, an error's
# message, which the bindings name with named_in): its name in Options (the
# core's `l` is L) between backquotes.
_CORE_OPTION = re.compile(r"`(\w+)`")


def named_in(sentence: str) -> str:
    """A sentence of the core with each option it names shown as
    `shown_name` shows it here: the core marks an option as `` `budget` ``,
    so that a caller's names (the CLI's flags, a scene's keys) reach the
    warnings made in Rust as they reach those made in Python.

    Args:
        sentence: The core's text.

    Returns:
        The text with each marked option named, without the marks.
    """
    return _CORE_OPTION.sub(lambda mo: shown_name(_PY_NAME.get(mo[1], mo[1])), sentence)


def as_collision(value: Any) -> str:
    """A checked collision mode.

    Args:
        value: "grid" or "exact".

    Returns:
        The mode.

    Raises:
        InvalidInputError: for anything else.
    """
    name = cv.as_name(value, "collision")
    if name not in COLLISIONS:
        raise InvalidInputError(f"unknown collision {cv.shown(name)}: expected one of {', '.join(COLLISIONS)}")
    return name
