"""The exceptions and the warning of dahm (the Rust core raises them too).

Every error of dahm is a `DahmError`, itself a `ValueError`, so
``except ValueError`` and ``except dahm.DahmError`` both catch them all. Its
three subclasses are the three kinds of the core's error, so that a caller
can tell bad input from a problem without an answer:

- `InvalidInputError`: an argument has the wrong type, shape, range or value
  (the message names it);
- `GeometryError`: the lengths given cannot make the module (a VGT triangle
  that cannot close, a 3-RPS plate that cannot be assembled);
- `InfeasibleError`: the problem has no answer of the kind asked for (no
  collision-free configuration for `dahm.real_targets`).

`DahmError` itself is raised only for what is none of these: a missing
optional dependency (matplotlib, tqdm, plotly, Pillow), an executor of
`dahm.solve_batch` that returns the wrong answers, and the exact-collision
bench's boxes that do not rasterise to its field. A stop on Ctrl-C raises
`KeyboardInterrupt`, not a `DahmError`.
"""


class DahmError(ValueError):
    """The base class of dahm's errors; the message names the argument."""


class InvalidInputError(DahmError):
    """An argument has the wrong type, shape, range or value.

    Raised by the argument checks of every public function and by the core
    (a target that is not a rigid transform, options out of range, a file of
    another kind); the message names the argument, e.g. ``targets[3]``.
    """


class GeometryError(DahmError):
    """The lengths given cannot make the module.

    A VGT whose actuator lengths cannot close a triangle with the link, or a
    3-RPS module whose plate cannot be assembled above the base
    (docs/algorithm.md §2).
    """


class InfeasibleError(DahmError):
    """The problem has no answer of the kind asked for.

    For example `dahm.real_targets` when the obstacles leave no
    collision-free configuration. (`dahm.solve` never raises it: an answer
    that cannot avoid the obstacles is reported by its status.)
    """


class DahmWarning(UserWarning):
    """A problem dahm can answer but that is probably not what was meant.

    A case space smaller than the manipulator's reach (outside it everything
    counts as free), a target out of reach, an obstacle at the base. The same
    sentences are in `dahm.Solution.warnings`.
    """
