"""The `.npz` container of saved objects (docs/algorithm.md §13): a format
name and version key, checked on load, beside the arrays of the object's
state.

Each class that saves (`Manipulator`, `ObstacleGrid`, `Obstacles`) has one
state: a dict of arrays made by its ``_state()`` and read back by its
``_from_state()``. Pickling (``__reduce__``) and ``save`` / ``load`` both
go through that pair, so a pickle and a file hold the same arrays and
rebuild the object the same way. This module only writes and reads the
container, and gives the classes their equality by state (`ByState`);
it knows nothing else of them.
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import stat
import zipfile
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from ._convert import as_load_path, as_path, shown
from .errors import DahmError, InvalidInputError

#: The format version written. Version 2 (self-collision, issue 16) keeps a
#: module built from actuators as its actuators; version 1 files, whose
#: modules are all tables, still load.
VERSION = 2
#: The versions read.
READABLE = (1, 2)
_T = TypeVar("_T")


class ByState:
    """Equality by value for a class that saves: two objects are equal when
    they are of one type and their ``_state()`` holds the same arrays and
    numbers, so a pickled, loaded or deep-copied object equals its original
    (as shapes and results do). The hash is of the state's numbers and
    names (its 0-d entries), which equal objects share."""

    __slots__ = ()

    def _state(self) -> Mapping[str, Any]:
        raise NotImplementedError

    def __eq__(self, other: object) -> bool:
        if self is other:
            return True
        if type(self) is not type(other):
            return NotImplemented
        mine, theirs = self._state(), other._state()
        return mine.keys() == theirs.keys() and all(np.array_equal(mine[k], theirs[k]) for k in mine)

    def __hash__(self) -> int:
        state = self._state()
        return hash((type(self).__name__, *(np.asarray(v).item() for _, v in sorted(state.items()) if np.ndim(v) == 0)))


def save(path: str | bytes | os.PathLike[str] | os.PathLike[bytes], kind: str, state: Mapping[str, Any]) -> None:
    """Writes ``state`` to a .npz file whole or not at all.

    The file is written beside its final name, then renamed over it, so a
    failed save leaves any old file as it was. Like numpy, adds `.npz` to a
    name without it (`load` finds the file by the same name). The file is
    created as ``open`` creates one: ``0o666`` less the umask.

    Args:
        path: The file.
        kind: The format name stored with the state (e.g. "dahm.Manipulator").
        state: The arrays (or scalars) to store, by name.

    Raises:
        InvalidInputError: when ``path`` is empty, a folder, or an existing
            FIFO, socket or device (never written beside it as path + ".npz").
        FileNotFoundError: when the folder does not exist.
        OSError: when the file cannot be written (a read-only file is not
            replaced).
    """
    final = as_path(path)
    if not final:  # not silently written as ".npz", a hidden file in the current folder
        raise InvalidInputError("cannot save to an empty file name; give one such as arm.npz")
    _check_file_name(final)
    if not final.endswith(".npz"):
        final += ".npz"
        _check_file_name(final)
    written = os.path.realpath(final)  # through a symbolic link, as open() writes: the link stays a link
    folder = os.path.dirname(written)
    if not os.path.isdir(folder):
        raise FileNotFoundError(f"cannot save {final}: folder {folder} does not exist")
    # Replacing needs only the folder's write bit: a file the user made
    # read-only is refused, as open() would refuse it.
    if os.path.exists(written) and not os.access(written, os.W_OK):
        raise OSError(errno.EACCES, "Permission denied (the file is read-only)", final)
    # Created as open() creates a file (0o666 less the umask), not 0600 as by
    # tempfile.mkstemp: a saved file is shared as any other the user writes.
    # The random name is 128 bits: an existing one is an error, not retried.
    temporary = os.path.join(folder, f".dahm-{secrets.token_hex(16)}.npz")
    try:
        fd = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
    except OSError as e:  # named by the file asked for, not by the temporary's hidden name
        raise OSError(e.errno, e.strerror, final) from e
    try:
        with os.fdopen(fd, "wb") as f:
            arrays: dict[str, Any] = {name: np.asarray(value) for name, value in state.items()}
            np.savez_compressed(f, **{"format": np.array(kind), "version": np.array(VERSION), **arrays})
        os.replace(temporary, written)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def _check_file_name(name: str) -> None:
    """Refuses an existing path that is not a regular file: a folder (never
    written beside it as name + ".npz"), a FIFO or a device (a save replaced
    it with a file, or wrote ``/dev/null.npz`` for ``/dev/null``)."""
    kind = _irregular(name)
    if kind == "folder":
        raise InvalidInputError(f"cannot save to {name}: it is a folder; give a file name")
    if kind:
        raise InvalidInputError(f"cannot save to {name}: it is not a regular file (a {kind}); give a file name")


def check_out_path(path: str | bytes | os.PathLike[str] | os.PathLike[bytes], name: str, example: str) -> str:
    """A file to write, checked before any work is done for it: a name, in
    a folder that exists, and not a folder itself (never written beside it
    under another name), nor an existing FIFO or device.

    Args:
        path: The file.
        name: The argument or option that gave it, for the message.
        example: A file name to suggest.

    Returns:
        The path as a string.

    Raises:
        InvalidInputError: naming ``name`` and what is wrong.
    """
    p = as_path(path, name)
    if not p:
        raise InvalidInputError(f"{name}: an empty file name; give one such as {example}")
    folder = os.path.dirname(p)
    if folder and not os.path.isdir(folder):
        raise InvalidInputError(f"{name}: folder {folder!r} does not exist")
    kind = _irregular(p)
    if kind == "folder":
        raise InvalidInputError(f"{name}: {p!r} is a folder; give a file name such as {example}")
    if kind:
        # Opening a FIFO for writing waits for a reader, forever; a device keeps nothing of the work.
        raise InvalidInputError(f"{name}: {p!r} is not a regular file (a {kind}); give a file name such as {example}")
    return p


#: The most bytes a file's arrays may take once read (a 1024³ grid's
#: occupancy of a version-1 file, with room to spare): a file claiming more
#: is refused before anything is allocated.
MAX_BYTES = 1 << 31


class State(dict[str, Any]):
    """A saved object's arrays by name, read with checks that name the field.

    `load` hands one to the class's ``_from_state``; a pickle's plain dict is
    wrapped in one by `State.of`. Every accessor raises `InvalidInputError`
    naming the field and what it wants (a missing field raises `KeyError`,
    which `load` reports as the missing key).

    Attributes:
        version: The file's format version (`VERSION` for a pickle).
        prefix: What the fields' names are prefixed with in the file
            (``m3_`` for the fields of a manipulator's module 3), for messages.
    """

    version: int = VERSION
    prefix: str = ""

    def parts(self, stem: str, count: int) -> list[State]:
        """The fields of ``count`` parts (a manipulator's modules, a set's
        shapes), named stem + k + ``_`` + name, by name: part k's fields
        in one pass over the state, whatever its size. A field of a part
        k >= count is refused: a count too small would drop a part unseen."""
        out = [State() for _ in range(count)]
        for i, part in enumerate(out):
            part.version, part.prefix = self.version, f"{self.prefix}{stem}{i}_"
        for key, value in self.items():
            if key.startswith(stem) and "_" in key:
                k, name = key[len(stem) :].split("_", 1)
                if k.isdigit() and int(k) >= count:
                    raise InvalidInputError(
                        f"field {self._field(key)} is of part {k}, beyond the {count} the file counts"
                    )
                if k.isdigit():
                    out[int(k)][name] = value
        return out

    def _field(self, key: str) -> str:
        return repr(self.prefix + key)

    def __missing__(self, key: str) -> Any:
        raise KeyError(self.prefix + key)

    @classmethod
    def of(cls, state: Any) -> State:
        """``state`` as a `State` (a pickle's dict, or a `State` as it is)."""
        if isinstance(state, State):
            return state
        if not isinstance(state, dict):
            raise InvalidInputError(f"a saved state must be a dict of arrays, got {type(state).__name__}")
        return cls(state)

    def _array(self, key: str) -> np.ndarray:
        value = self[key]
        try:
            a = np.asarray(value)
        except Exception:  # noqa: BLE001 - anything that is not an array is a bad field
            raise InvalidInputError(f"field {self._field(key)} is not an array") from None
        if a.dtype.hasobject:
            raise InvalidInputError(f"field {self._field(key)} holds Python objects, not numbers")
        return a

    def integer(self, key: str, lo: int = 0, hi: int = 2**63) -> int:
        """A scalar integer in ``[lo, hi)``."""
        a = self._array(key)
        if a.shape != () or a.dtype.kind not in "iu":
            raise InvalidInputError(f"field {self._field(key)} must be one integer, got {_what(a)}")
        v = int(a)
        if not lo <= v < hi:
            raise InvalidInputError(f"field {self._field(key)} must be an integer from {lo} to {hi - 1}, got {v}")
        return v

    def number(self, key: str) -> float:
        """A finite scalar number (an integer or a float, not a bool)."""
        a = self._array(key)
        if a.shape != () or a.dtype.kind not in "iuf":
            raise InvalidInputError(f"field {self._field(key)} must be one number, got {_what(a)}")
        v = float(a)
        if not np.isfinite(v):
            raise InvalidInputError(f"field {self._field(key)} must be a finite number, got {v}")
        return v

    def text(self, key: str, choices: tuple[str, ...] | None = None) -> str:
        """A scalar string (one of ``choices`` when given)."""
        a = self._array(key)
        if a.shape != () or a.dtype.kind != "U":
            raise InvalidInputError(f"field {self._field(key)} must be one string, got {_what(a)}")
        v = str(a)
        if choices is not None and v not in choices:
            raise InvalidInputError(
                f"field {self._field(key)} must be one of {', '.join(map(repr, choices))}, got {shown(v)}"
            )
        return v

    def integers(self, key: str, ndim: int = 1, lo: int = 0, hi: int = 2**63) -> npt.NDArray[np.int64]:
        """An int64 array of ``ndim`` dimensions, every entry in ``[lo, hi)``."""
        a = self._array(key)
        if a.ndim != ndim or (a.dtype.kind not in "iu" and a.size):
            raise InvalidInputError(f"field {self._field(key)} must be a {ndim}-D array of integers, got {_what(a)}")
        if a.size and (a.min() < lo or a.max() >= hi):
            bad = a.min() if a.min() < lo else a.max()
            raise InvalidInputError(f"field {self._field(key)} must hold integers from {lo} to {hi - 1}, got {bad}")
        return np.array(a, dtype=np.int64)

    def numbers(self, key: str, ndim: int) -> npt.NDArray[np.float64]:
        """A float64 array of ``ndim`` dimensions of finite numbers (not bools)."""
        a = self._array(key)
        if a.ndim != ndim or (a.dtype.kind not in "iuf" and a.size):
            raise InvalidInputError(f"field {self._field(key)} must be a {ndim}-D array of numbers, got {_what(a)}")
        out = np.array(a, dtype=np.float64)
        if not np.all(np.isfinite(out)):
            raise InvalidInputError(f"field {self._field(key)} must hold finite numbers")
        return out

    def bytes_(self, key: str) -> npt.NDArray[np.uint8]:
        """A 1-D uint8 array."""
        a = self._array(key)
        if a.ndim != 1 or a.dtype != np.uint8:
            raise InvalidInputError(f"field {self._field(key)} must be a 1-D array of bytes (uint8), got {_what(a)}")
        return a

    def bools(self, key: str) -> npt.NDArray[np.bool_]:
        """A bool array."""
        a = self._array(key)
        if a.dtype != np.bool_:
            raise InvalidInputError(f"field {self._field(key)} must be a bool array, got {_what(a)}")
        return a


def _what(a: np.ndarray) -> str:
    """How an array reads in a message: its dtype and shape."""
    return f"dtype {a.dtype}, shape {a.shape}"


def check_regular(name: str, what: str) -> None:
    """Refuses, before it is opened, a path that is there but not a regular
    file: a folder, a FIFO (opening one waits for a writer, forever) or a
    device (``/dev/zero`` reads without end). A missing path passes: opening
    it raises the `FileNotFoundError`.

    Args:
        name: The path.
        what: What it should be, for the message ("a dahm .npz file").

    Raises:
        InvalidInputError: naming the path and what it is.
    """
    kind = _irregular(name)
    if kind == "folder":
        raise InvalidInputError(f"{name} is a folder, not {what}")
    if kind:
        raise InvalidInputError(f"{name} is not a regular file (a {kind}), not {what}")


def _irregular(name: str) -> str | None:
    """What an existing path is when it is no regular file: "folder",
    "FIFO", "socket", "character device", ...; None for a regular file or
    a path that is not there."""
    try:
        mode = os.stat(name).st_mode
    except OSError:
        return None
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "folder"
    return next((k for k, test in _SPECIAL if test(mode)), "special file")


#: The kinds of path that are neither folders nor regular files, by name.
_SPECIAL = (
    ("FIFO", stat.S_ISFIFO),
    ("socket", stat.S_ISSOCK),
    ("character device", stat.S_ISCHR),
    ("block device", stat.S_ISBLK),
)


def _read(name: str) -> State:
    """The arrays of a .npz file, every failure an `InvalidInputError` that
    names the file (never numpy's advice to load pickles)."""
    check_regular(name, "a dahm .npz file")
    try:
        archive = zipfile.ZipFile(name)
    except FileNotFoundError:
        raise
    except Exception as e:  # noqa: BLE001 - zipfile fails on a damaged archive in many ways
        # A regular file (checked above): its size is what it holds.
        why = "empty" if os.path.exists(name) and os.path.getsize(name) == 0 else "not a zip archive"
        if isinstance(e, OSError) and not isinstance(e, zipfile.BadZipFile):
            why = e.strerror or str(e)
        raise InvalidInputError(f"{name} is not a dahm .npz file ({why})") from None
    state = State()
    with archive:
        try:
            members = archive.infolist()
            total = sum(info.file_size for info in members)
            if total > MAX_BYTES:
                raise InvalidInputError(
                    f"{name} holds {total} bytes of arrays, more than a dahm file may ({MAX_BYTES}); refused unread"
                )
            for info in members:
                key = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
                with archive.open(info) as f:
                    state[key] = _read_array(f, key)
        except InvalidInputError as e:
            raise InvalidInputError(f"{name}: {e}") from None
        except Exception as e:  # noqa: BLE001 - a damaged member in any way is a bad file
            raise InvalidInputError(f"{name} is not a dahm .npz file (a damaged archive: {type(e).__name__})") from None
    return state


def _read_array(f: Any, key: str, noun: str = "field") -> np.ndarray:
    """One member of the archive: an .npy array of numbers, bools or text."""
    noun = f"{noun} {shown(key)}"  # the member's name, as the file has it
    try:
        version = np.lib.format.read_magic(f)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
        else:
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
    except Exception:  # noqa: BLE001
        raise InvalidInputError(f"{noun} is not an .npy array") from None
    if dtype.hasobject:
        raise InvalidInputError(f"{noun} holds Python objects (a pickle), which dahm never loads")
    count = int(np.prod(shape, dtype=object))
    if count * dtype.itemsize > MAX_BYTES:
        raise InvalidInputError(f"{noun} claims {count} entries of {dtype}, more than a dahm file may hold")
    data = f.read(count * dtype.itemsize)
    if len(data) != count * dtype.itemsize:
        raise InvalidInputError(f"{noun} is truncated")
    a = np.frombuffer(data, dtype=dtype, count=count)
    return a.reshape(shape[::-1]).T if fortran else a.reshape(shape)


def read_npy(path: str | bytes | os.PathLike[str] | os.PathLike[bytes]) -> np.ndarray:
    """One .npy file (a scene's occupancy), read as `load` reads the arrays
    of a .npz file: never a pickle, never more than the file holds.

    Args:
        path: The file.

    Returns:
        The array.

    Raises:
        FileNotFoundError: for a missing file.
        InvalidInputError: for anything but an .npy array of numbers, bools or text.
    """
    name = as_path(path)
    check_regular(name, "an .npy file")
    with open(name, "rb") as f:
        return _read_array(f, name, "file")


def load(path: str | bytes | os.PathLike[str] | os.PathLike[bytes], kind: str, build: Callable[[State], _T]) -> _T:
    """Reads a file written by `save` and builds its object from the state.

    A name without `.npz` that names no file reads name + ".npz" when that
    exists: the file ``save`` wrote for the same name.

    Nothing of the file is trusted: a file that is not a .npz archive, is
    truncated, holds pickles or arrays too large, another kind or version,
    or fields of the wrong type, shape or range raises an
    `InvalidInputError` naming the file and the field.

    Args:
        path: The file.
        kind: The format name the file must hold.
        build: The class's ``_from_state``.

    Returns:
        What ``build`` makes of the state.

    Raises:
        FileNotFoundError: for a missing file.
        InvalidInputError: for an empty name; for a file that is not a dahm .npz file, holds
            another kind or version, or lacks a key.
        DahmError: the subclass ``build`` raised, with the path in front.
    """
    name = as_load_path(path, "arm.npz")
    if not name.endswith(".npz") and not os.path.lexists(name) and os.path.exists(name + ".npz"):
        name += ".npz"  # the name save wrote for it
    data = _read(name)
    try:
        found = data.text("format") if "format" in data else "nothing"
    except InvalidInputError:
        raise InvalidInputError(f"{name} is not a dahm .npz file (its format field is not a name)") from None
    if found != kind:
        raise InvalidInputError(f"{name} holds {shown(found)}, expected {kind!r}")
    readable = " and ".join(map(str, READABLE))
    try:
        version = data.integer("version", 0) if "version" in data else None
    except InvalidInputError:
        version = None
    if version not in READABLE:
        got = "none" if "version" not in data else repr(data["version"].tolist())
        raise InvalidInputError(f"{name} has format version {got}, this dahm reads versions {readable}")
    del data["format"], data["version"]
    data.version = version
    try:
        return build(data)
    except KeyError as e:
        raise InvalidInputError(f"{name} lacks the key {e.args[0]!r}") from None
    except DahmError as e:
        raise type(e)(f"{name}: {e}") from None
    except (IndexError, ValueError, TypeError, OverflowError, MemoryError) as e:
        raise InvalidInputError(f"{name}: {e}") from None
