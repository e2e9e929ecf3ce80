"""The `.npz` container of saved objects (docs/algorithm.md §13): a format
name and version key, checked on load, beside the arrays of the object's
state.

Each class that saves (`Manipulator`, `ObstacleGrid`, `Obstacles`) has one
state: a dict of arrays made by its ``_state()`` and read back by its
``_from_state()``. Pickling (``__reduce__``) and ``save`` / ``load`` both
go through that pair, so a pickle and a file hold the same arrays and
rebuild the object the same way. This module only writes and reads the
container; it knows nothing of the classes.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

import numpy as np

from .errors import DahmError, InvalidInputError

#: The format version written. Version 2 (self-collision, issue 16) keeps a
#: module built from actuators as its actuators; version 1 files, whose
#: modules are all tables, still load.
VERSION = 2
#: The versions read.
READABLE = (1, 2)
_T = TypeVar("_T")


def save(path: str | os.PathLike[str], kind: str, state: Mapping[str, Any]) -> None:
    """Writes ``state`` to a .npz file whole or not at all.

    The file is written beside its final name, then renamed over it, so a
    failed save leaves any old file as it was. Like numpy, adds `.npz` to a
    name without it.

    Args:
        path: The file.
        kind: The format name stored with the state (e.g. "dahm.Manipulator").
        state: The arrays (or scalars) to store, by name.

    Raises:
        FileNotFoundError: when the folder does not exist.
        OSError: when the file cannot be written.
    """
    final = os.fspath(path)
    if not final.endswith(".npz"):
        final += ".npz"
    folder = os.path.dirname(os.path.abspath(final))
    if not os.path.isdir(folder):
        raise FileNotFoundError(f"cannot save {final}: folder {folder} does not exist")
    fd, temporary = tempfile.mkstemp(dir=folder, prefix=".dahm-", suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as f:
            arrays: dict[str, Any] = {name: np.asarray(value) for name, value in state.items()}
            np.savez_compressed(f, **{"format": np.array(kind), "version": np.array(VERSION), **arrays})
        os.replace(temporary, final)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def load(path: str | os.PathLike[str], kind: str, build: Callable[[dict[str, Any]], _T]) -> _T:
    """Reads a file written by `save` and builds its object from the state.

    Args:
        path: The file.
        kind: The format name the file must hold.
        build: The class's ``_from_state``.

    Returns:
        What ``build`` makes of the state.

    Raises:
        FileNotFoundError: for a missing file.
        InvalidInputError: for a file that is not a dahm .npz file, holds
            another kind or version, or lacks a key.
        DahmError: the subclass ``build`` raised, with the path in front.
    """
    name = os.fspath(path)
    try:
        with np.load(name, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
    except (ValueError, OSError) as e:
        if isinstance(e, FileNotFoundError):
            raise
        raise InvalidInputError(f"{name} is not a dahm .npz file: {e}") from None
    found = str(data.pop("format", "nothing"))
    if found != kind:
        raise InvalidInputError(f"{name} holds {found!r}, expected {kind!r}")
    version = data.pop("version", None)
    if version is None or int(version) not in READABLE:
        readable = " and ".join(map(str, READABLE))
        raise InvalidInputError(f"{name} has format version {version}, this dahm reads versions {readable}")
    try:
        return build(data)
    except KeyError as e:
        raise InvalidInputError(f"{name} lacks the key {e.args[0]!r}") from None
    except DahmError as e:
        raise type(e)(f"{name}: {e}") from None
    except (IndexError, ValueError, TypeError) as e:
        raise InvalidInputError(f"{name}: {e}") from None
