"""A griffe extension for the API pages (mkdocs.yml): the solve options'
defaults, which dahm reads from its Rust core at import, are shown as their
values ('paper', 10, ...) rather than as the expressions that read them
(``_CORE["method"]`` in `dahm.Options`, ``Options.method`` in `dahm.solve`).

The values come from the installed dahm (``pip install '.[docs]'`` builds
it); without it the pages show the expressions, and the build still passes.
"""

from __future__ import annotations

import dataclasses
import re
from typing import Any

import griffe

# `Options.<field>` (a signature's default) or `_CORE["<core name>"]` (a field of dahm.Options).
_OPTION = re.compile(r"Options\.(\w+)")
_CORE = re.compile(r"""_CORE\[["'](\w+)["']\]""")


def _defaults() -> dict[str, Any] | None:
    try:
        import dahm
    except ImportError:
        return None
    return {f.name: f.default for f in dataclasses.fields(dahm.Options)}


class CoreDefaults(griffe.Extension):
    """Replaces the expressions of option defaults by their values."""

    def __init__(self) -> None:
        self.defaults = _defaults()

    def _value(self, text: str) -> str | None:
        if self.defaults is None:
            return None
        if m := _OPTION.fullmatch(text):
            name = m.group(1)
        elif m := _CORE.fullmatch(text):
            name = "L" if m.group(1) == "l" else m.group(1)
        else:
            return None
        return repr(self.defaults[name]) if name in self.defaults else None

    def on_function_instance(self, *, func: griffe.Function, **kwargs: Any) -> None:
        for p in func.parameters:
            value = None if p.default is None else self._value(str(p.default))
            if value is not None:
                p.default = value

    def on_attribute_instance(self, *, attr: griffe.Attribute, **kwargs: Any) -> None:
        value = None if attr.value is None else self._value(str(attr.value))
        if value is not None:
            attr.value = value
