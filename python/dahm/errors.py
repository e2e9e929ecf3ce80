"""The one exception type of dahm (the Rust core raises it too)."""


class DahmError(ValueError):
    """Bad input or an impossible problem; the message names the argument."""


class DahmWarning(UserWarning):
    """A problem dahm can answer but that is probably not what was meant: a
    case space smaller than the manipulator's reach (outside it everything
    counts as free), a target out of reach, an obstacle at the base."""
