"""What the pictures of a workspace map (`dahm.plot.workspace`, `dahm.view`)
share: the log share of configurations per cell and the line of numbers
they are titled with."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from .workspace import Workspace


def log_share(counts: npt.NDArray[Any], total: int) -> npt.NDArray[np.float64]:
    """log10 of each cell's share of all configurations, NaN where none.

    Args:
        counts: Counts per cell.
        total: All configurations (or samples).

    Returns:
        An array of the shape of `counts`.
    """
    share = counts.astype(np.float64) / max(total, 1)
    with np.errstate(divide="ignore"):
        out = np.log10(share)
    out[counts == 0] = np.nan
    return out


def reachable_measure(ws: Workspace, free: bool = False) -> float:
    """The area (2D) or volume (3D) of the cells some configuration ends in.

    Args:
        ws: The map.
        free: Count only cells some collision-free configuration ends in.

    Returns:
        Cells times the cell's area (volume), in the manipulator's units.
    """
    cells = int((ws.free > 0).sum()) if free else int(ws.reachable.sum())
    return cells * ws.cell_size**ws.dim


def summary(ws: Workspace) -> str:
    """One line of what the map measures: exact or sampled, the
    collision-free share (with its uncertainty when sampled), the
    reachable area (volume) and the part of it reached collision-free.

    Args:
        ws: The map.

    Returns:
        The line.
    """
    unit = "²" if ws.dim == 2 else "³"
    how = "exact" if ws.exact else f"{ws.total:,} samples"
    free = f"collision-free {ws.free_fraction:.4g}"
    if not ws.exact:
        free += f" ± {ws.free_fraction_error:.2g}"
    what = "area" if ws.dim == 2 else "volume"
    return (
        f"{how}; {free}; reachable {what} {reachable_measure(ws):.4g} units{unit} "
        f"({int(ws.reachable.sum())} cells), collision-free {reachable_measure(ws, free=True):.4g} units{unit}"
    )
