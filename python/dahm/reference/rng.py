"""The random generator shared by the Rust core and this reference (docs/algorithm.md §5).

SplitMix64 with wrapping u64 arithmetic; ``below``, ``shuffle`` and ``random_pair``
are the only ways the solvers draw (the random order list of step A.2 and the random
pending pairs of steps D.3 / the iteration method [2.2.1]).
"""

from __future__ import annotations

import operator

from ..errors import InvalidInputError

MASK64 = (1 << 64) - 1


def check_seed(seed) -> int:
    """A seed is an int in [0, 2**64); anything else is an InvalidInputError.

    Args:
        seed: The seed.

    Returns:
        The seed as an int.
    """
    if isinstance(seed, bool):
        raise InvalidInputError("seed must be an int in [0, 2**64), not a bool")
    try:
        value = operator.index(seed)
    except TypeError:
        raise InvalidInputError(f"seed must be an int in [0, 2**64), got {seed!r}") from None
    if not 0 <= value <= MASK64:
        raise InvalidInputError(f"seed must be an int in [0, 2**64), got {value}")
    return value


class SplitMix64:
    """SplitMix64: ``state`` starts at the seed; each ``next()`` yields one u64.

    Args:
        seed: An int in [0, 2**64).

    Attributes:
        state: The generator's state, a u64.
    """

    def __init__(self, seed: int) -> None:
        self.state = check_seed(seed)

    def next(self) -> int:
        """``state += 0x9E3779B97F4A7C15``; mix; return a u64.

        Returns:
            The next u64.
        """
        self.state = (self.state + 0x9E3779B97F4A7C15) & MASK64
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
        return z ^ (z >> 31)

    def below(self, n: int) -> int:
        """``(next() · n) >> 64``: an int in [0, n); always exactly one ``next()``.

        Args:
            n: The bound, >= 1.

        Returns:
            The int.
        """
        if n < 1:
            raise InvalidInputError(f"below(n) needs n >= 1, got {n}")
        return (self.next() * n) >> 64

    def shuffle(self, items: list) -> None:
        """In place: for i = len-1 down to 1, ``k = below(i + 1)``, swap items i and k.

        Args:
            items: The list to shuffle.
        """
        for i in range(len(items) - 1, 0, -1):
            k = self.below(i + 1)
            items[i], items[k] = items[k], items[i]

    def random_pair(self, lo: int, n_modules: int) -> tuple[int, int]:
        """Two distinct modules in ``lo … n_modules-1`` as (a, b), a < b (docs/algorithm.md §5, D.3).

        Args:
            lo: The first module that may be drawn.
            n_modules: N.

        Returns:
            The pair.
        """
        m = n_modules - lo
        if lo < 0 or m < 2:
            raise InvalidInputError(f"random_pair needs at least two modules in {lo} … {n_modules - 1}")
        a = lo + self.below(m)
        b = lo + self.below(m - 1)
        if b >= a:
            b += 1
        return (min(a, b), max(a, b))
