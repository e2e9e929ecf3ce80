"""Manipulators, grids and obstacle sets in .npz files: a format name and
version key, checked on load, so a large manipulator's offline tables are
built once (docs/algorithm.md §13)."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import DahmError

if TYPE_CHECKING:
    from .model import Manipulator
    from .obstacles import ObstacleGrid
    from .shapes import Obstacles, Shape

VERSION = 1


def _write(path: str | os.PathLike[str], kind: str, **arrays: Any) -> None:
    """Writes the file whole or not at all: into a temporary file beside it,
    then renamed over it, so a failed save leaves any old file as it was.
    Like numpy, adds `.npz` to a name without it."""
    final = os.fspath(path)
    if not final.endswith(".npz"):
        final += ".npz"
    folder = os.path.dirname(os.path.abspath(final))
    if not os.path.isdir(folder):
        raise FileNotFoundError(f"cannot save {final}: folder {folder} does not exist")
    fd, temporary = tempfile.mkstemp(dir=folder, prefix=".dahm-", suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez_compressed(f, format=np.array(kind), version=np.array(VERSION), **arrays)
        os.replace(temporary, final)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def _read(path: str | os.PathLike[str], kind: str) -> dict[str, np.ndarray]:
    path = os.fspath(path)
    try:
        with np.load(path, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
    except (ValueError, OSError) as e:
        if isinstance(e, FileNotFoundError):
            raise
        raise DahmError(f"{path} is not a dahm .npz file: {e}") from None
    found = str(data.get("format", "nothing"))
    if found != kind:
        raise DahmError(f"{path} holds {found!r}, expected {kind!r}")
    if int(data.get("version", -1)) != VERSION:
        raise DahmError(f"{path} has format version {data.get('version')}, this dahm reads version {VERSION}")
    return data


def _key(data: dict[str, np.ndarray], path: str | os.PathLike[str], key: str) -> np.ndarray:
    if key not in data:
        raise DahmError(f"{os.fspath(path)} lacks the key {key!r}")
    return data[key]


def save_grid(grid: ObstacleGrid, path: str | os.PathLike[str]) -> None:
    _write(path, "dahm.ObstacleGrid", occupancy=grid.occupancy, half_size=np.array(grid.half_size))


def load_grid(path: str | os.PathLike[str]) -> ObstacleGrid:
    from .obstacles import ObstacleGrid

    data = _read(path, "dahm.ObstacleGrid")
    try:
        return ObstacleGrid(_key(data, path, "occupancy"), float(_key(data, path, "half_size")))
    except DahmError as e:
        raise DahmError(f"{os.fspath(path)}: {e}") from None


def save_manipulator(m: Manipulator, path: str | os.PathLike[str]) -> None:
    """Distinct modules once each (frames and corners), and which module
    each position of the chain holds."""
    distinct: list[Any] = []
    index: list[int] = []
    for mod in m.modules:
        found = next((k for k, d in enumerate(distinct) if d is mod), None)
        if found is None:
            distinct.append(mod)
            found = len(distinct) - 1
        index.append(found)
    arrays = {"module_index": np.array(index, dtype=np.int64)}
    for k, mod in enumerate(distinct):
        corners = mod.corners
        arrays[f"frames_{k}"] = mod.frames
        arrays[f"corners_{k}"] = np.concatenate(corners)
        arrays[f"counts_{k}"] = np.array([len(c) for c in corners], dtype=np.int64)
    _write(path, "dahm.Manipulator", **arrays)


def load_manipulator(path: str | os.PathLike[str]) -> Manipulator:
    from .model import Manipulator, Module

    data = _read(path, "dahm.Manipulator")
    index = _key(data, path, "module_index")
    try:
        modules = []
        for k in range(int(index.max(initial=-1)) + 1):
            counts = _key(data, path, f"counts_{k}")
            corners = np.split(_key(data, path, f"corners_{k}"), np.cumsum(counts)[:-1])
            modules.append(Module.from_table(_key(data, path, f"frames_{k}"), corners))
        return Manipulator([modules[i] for i in index])
    except (DahmError, IndexError, ValueError) as e:
        raise DahmError(f"{os.fspath(path)}: {e}") from None


def save_obstacles(obstacles: Obstacles, path: str | os.PathLike[str]) -> None:
    arrays = {
        "dim": np.array(obstacles.dim),
        "n": np.array(obstacles.n),
        "half_size": np.array(obstacles.half_size),
        "base": obstacles.base,
        "count": np.array(len(obstacles.shapes)),
    }
    for i, s in enumerate(obstacles.shapes):
        arrays[f"shape{i}_class"] = np.array(type(s).__name__)
        arrays[f"shape{i}_points"] = s._points
        arrays[f"shape{i}_radius"] = np.array(s._radius)
        arrays[f"shape{i}_triangles"] = s._triangles
        arrays[f"shape{i}_pose"] = s.pose
    _write(path, "dahm.Obstacles", **arrays)


def load_obstacles(path: str | os.PathLike[str]) -> Obstacles:
    from . import shapes as sh

    data = _read(path, "dahm.Obstacles")
    items: list[Shape] = []
    try:
        for i in range(int(_key(data, path, "count"))):
            name = str(_key(data, path, f"shape{i}_class"))
            points = _key(data, path, f"shape{i}_points")
            radius = float(_key(data, path, f"shape{i}_radius"))
            pose = _key(data, path, f"shape{i}_pose")
            make: Callable[[], Shape] | None = {
                "Box": lambda: sh.Box(points[0], pose),
                "Ball": lambda: sh.Ball(radius, points[0], pose),
                "Capsule": lambda: sh.Capsule(points[0], points[1], radius, pose),
                "ConvexHull": lambda: sh.ConvexHull(points, pose),
                "Polygon": lambda: sh.Polygon(points, pose),
                "Mesh": lambda: sh.Mesh(points, _key(data, path, f"shape{i}_triangles"), pose),
            }.get(name)
            if make is None:
                raise DahmError(f"shape{i}_class is {name!r}, not a dahm shape")
            items.append(make())
        return sh.Obstacles(
            items, int(_key(data, path, "n")), float(_key(data, path, "half_size")), _key(data, path, "base")
        )
    except (DahmError, IndexError) as e:
        raise DahmError(f"{os.fspath(path)}: {e}") from None
