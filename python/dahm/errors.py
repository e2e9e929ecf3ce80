"""The one exception type of dahm (the Rust core raises it too)."""


class DahmError(ValueError):
    """Bad input or an impossible problem; the message names the argument."""
