"""The manipulator: a serial chain of modules on a fixed base [3.1] (docs/algorithm.md §3).

Its base frame is the identity and its end frame is ``g(1) ∘ … ∘ g(N)``.
Partly decided chains (undecided modules have no configuration yet, written None)
are estimated in one of two modes [2.2.1], [3.1 (3)], [App. B].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import InvalidInputError
from ..options import MEANS
from .frames import identity, polar, scaled_distance
from .modules import Module

#: The frame estimates of undecided modules (docs/algorithm.md §3.5): the names `dahm.solve` takes.
MEAN_MODES = MEANS


class Manipulator:
    """A list of modules of one dimension, possibly dissimilar (docs/algorithm.md §3).

    Args:
        modules: The modules, base first.

    Attributes:
        modules: The modules, base first.
        dim: 2 or 3.
        n_modules: N.
        n_configs: The total number of configurations, a Python int.
        l_min: The length that normalises D (docs/algorithm.md §3.2, §16.5):
            with every module built from actuators, the distance from the base
            to the end origin with every module in configuration 0; with a
            table module, the sum of the modules' shortest end offsets.
        l_max: The same with the last configurations, or the longest offsets.
    """

    def __init__(self, modules: Sequence[Module]) -> None:
        modules = list(modules)
        if not modules:
            raise InvalidInputError("a manipulator needs at least one module")
        for i, module in enumerate(modules):
            if not isinstance(module, Module):
                raise InvalidInputError(f"modules[{i}] is not a Module")
        dims = {module.dim for module in modules}
        if len(dims) != 1:
            raise InvalidInputError(f"all modules must have one dimension, got {sorted(dims)}")
        self.modules = modules
        self.dim = modules[0].dim
        self.n_modules = len(modules)
        self.n_configs = math.prod(module.n_configs for module in modules)
        d = self.dim
        if all(module.kind != "table" for module in modules):
            self.l_min = float(np.linalg.norm(self.forward([0] * self.n_modules)[:d, d]))
            self.l_max = float(np.linalg.norm(self.forward([mod.n_configs - 1 for mod in modules])[:d, d]))
        else:
            offsets = [np.linalg.norm(module.frames[:, :d, d], axis=1) for module in modules]
            self.l_min = float(sum(float(o.min()) for o in offsets))
            self.l_max = float(sum(float(o.max()) for o in offsets))
        if self.l_min == 0.0:
            raise InvalidInputError("L_min is 0: lengths cannot be normalised")

    def __repr__(self) -> str:
        return f"Manipulator(dim={self.dim}, n_modules={self.n_modules})"

    @classmethod
    def vgt(cls, n_modules: int = 20, **vgt_kw: Any) -> Manipulator:
        """The paper's 2D case [4.1.1]: ``n_modules`` similar VGT modules.

        Args:
            n_modules: N.
            **vgt_kw: The arguments of `Module.vgt`.

        Returns:
            The manipulator.
        """
        return cls([Module.vgt(**vgt_kw)] * _count(n_modules))

    @classmethod
    def rps(cls, n_modules: int = 20, **rps_kw: Any) -> Manipulator:
        """The paper's 3D case [4.1.2]: ``n_modules`` similar 3-RPS modules.

        Args:
            n_modules: N.
            **rps_kw: The arguments of `Module.rps`.

        Returns:
            The manipulator.
        """
        return cls([Module.rps(**rps_kw)] * _count(n_modules))

    def check_config(self, config: npt.ArrayLike) -> list[int]:
        """A full configuration as a list of ints, one valid index per module.

        Args:
            config: One index per module.

        Returns:
            The indices as ints.

        Raises:
            InvalidInputError: for a configuration of the wrong length, type or range.
        """
        array = np.asarray(config)
        if array.ndim != 1 or array.shape[0] != self.n_modules:
            raise InvalidInputError(f"config must be 1-D of length {self.n_modules}, got shape {array.shape}")
        if array.dtype.kind not in "iu":
            raise InvalidInputError(f"config must hold integers, got dtype {array.dtype}")
        values = [int(v) for v in array]
        for i, (value, module) in enumerate(zip(values, self.modules)):
            if not 0 <= value < module.n_configs:
                raise InvalidInputError(f"config[{i}] = {value} is not in 0 … {module.n_configs - 1}")
        return values

    def forward(self, config: npt.ArrayLike) -> np.ndarray:
        """The end frame ``g(1) ∘ … ∘ g(N)`` of a full configuration.

        Args:
            config: One index per module.

        Returns:
            The (d+1, d+1) end frame.
        """
        return self.module_frames(config)[-1].copy()

    def module_frames(self, config: npt.ArrayLike) -> np.ndarray:
        """(N+1, d+1, d+1): the base (identity), then each module's end frame in the base frame.

        Args:
            config: One index per module.

        Returns:
            The (N+1, d+1, d+1) frames.
        """
        values = self.check_config(config)
        frames = [identity(self.dim)]
        for module, j in zip(self.modules, values):
            frames.append(frames[-1] @ module.frames[j])
        return np.array(frames)

    def chain(
        self,
        partial: Sequence[int | None],
        mean: str,
        start: np.ndarray | None = None,
        lo: int = 0,
        hi: int | None = None,
    ) -> np.ndarray:
        """``start ∘ g(lo) ∘ … ∘ g(hi-1)``, multiplied left to right (start: the identity).

        A decided module contributes ``g_j``; an undecided one (None) its g_mean
        (module-means) or ``[[M, b_m], [0, 1]]`` (workspace-mean). Splitting a chain at
        lo / hi gives bit for bit the same product as one pass from the base.

        Args:
            partial: One configuration index or None per module.
            mean: The frame estimate of undecided modules.
            start: The frame to start from (default the identity).
            lo: The first module of the product.
            hi: One past the last (default N).

        Returns:
            The product.
        """
        if mean not in MEAN_MODES:
            raise InvalidInputError(f"mean must be one of {MEAN_MODES}, got {mean!r}")
        product = identity(self.dim) if start is None else start
        hi = self.n_modules if hi is None else hi
        for i in range(lo, hi):
            module, j = self.modules[i], partial[i]
            if j is not None:
                product = product @ module.frames[j]
            elif mean == "module-means":
                product = product @ module.mean_frame
            else:
                product = product @ module.mean_unprojected
        return product

    def finish_estimate(self, product: np.ndarray, partial: Sequence[int | None], mean: str) -> np.ndarray:
        """workspace-mean with an undecided module: replace the rotation block by its polar.

        Args:
            product: A chain's product.
            partial: The partial configuration it was made of.
            mean: The frame estimate of undecided modules.

        Returns:
            The estimate.
        """
        if mean == "workspace-mean" and any(j is None for j in partial):
            d = self.dim
            product = product.copy()
            product[:d, :d] = polar(product[:d, :d])
        return product

    def estimate(self, partial: Sequence[int | None], mean: str = "module-means") -> np.ndarray:
        """The (estimated) end frame of a partly decided chain (docs/algorithm.md §3).

        ``partial[i]`` is a configuration index or None (undecided).
        module-means: an undecided module contributes its g_mean; compose as usual.
        workspace-mean: it contributes [[M, b_m], [0, 1]]; compose, then replace the
        rotation block by its polar. With no undecided module: the plain product.

        Args:
            partial: One configuration index or None per module.
            mean: "module-means" or "workspace-mean".

        Returns:
            The (d+1, d+1) estimated end frame.
        """
        return self.finish_estimate(self.chain(partial, mean), partial, mean)

    def normalized_distance(self, g: np.ndarray, target: np.ndarray, L: float) -> float:
        """D with translations divided by L_min, L not divided [2.4] (docs/algorithm.md §6).

        Args:
            g: A frame.
            target: The target frame.
            L: The length weighting the angle.

        Returns:
            The normalised D.
        """
        return scaled_distance(g, target, L=L, length_unit=self.l_min)


def _count(n_modules) -> int:
    if isinstance(n_modules, bool) or not isinstance(n_modules, (int, np.integer)):
        raise InvalidInputError(f"n_modules must be an int, got {n_modules!r}")
    if n_modules < 1:
        raise InvalidInputError(f"n_modules must be >= 1, got {n_modules}")
    return int(n_modules)


def as_manipulator(m: Any) -> Manipulator:
    """A reference Manipulator for `m`: itself, or, for another implementation's
    manipulator (such as ``dahm.Manipulator``), one rebuilt from its modules'
    tables (``frames``, ``corners``) so both can be given the same object.

    Args:
        m: A reference Manipulator, or another implementation's.

    Returns:
        A reference Manipulator.

    Raises:
        InvalidInputError: for anything else.
    """
    if isinstance(m, Manipulator):
        return m
    modules = getattr(m, "modules", None)
    if modules is None or not all(hasattr(x, "frames") and hasattr(x, "corners") for x in modules):
        raise InvalidInputError("m must be a Manipulator")
    rebuilt = {}  # one table module per distinct module object, as the original shares them
    for x in modules:
        if id(x) not in rebuilt:
            # The tables, and how the module was built (which decides L_min).
            rebuilt[id(x)] = Module(x.frames, x.corners, kind=getattr(x, "kind", "table"))
    return Manipulator([rebuilt[id(x)] for x in modules])
