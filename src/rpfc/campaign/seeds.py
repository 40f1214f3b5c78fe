"""The runs' random streams: numpy's ``SeedSequence(seed).spawn(n)``, its children's
state words computed for all children at once.

A campaign's run ``i`` draws from ``numpy.random.default_rng(SeedSequence(seed).spawn(n)[i])``.
Spawning ``n`` children and seeding a generator from each costs numpy about 20 us a child
(each child mixes its entropy pool, then hashes it into the generator's state words, one
Python-level object at a time): at 10,000 runs that is a fifth of a campaign's per-flight
Python work. The two hashes are a few integer operations on 32-bit words, the same for
every child but its spawn key, so :func:`child_words` runs them once over an array of
children (numpy's own algorithm, ``numpy/random/bit_generator.pyx``: ``hashmix``, ``mix``,
``mix_entropy``, ``generate_state``). :func:`child_generator` hands each child's words to
:class:`numpy.random.PCG64` through the :class:`~numpy.random.bit_generator.ISeedSequence`
interface, so the streams are numpy's own, draw for draw.

numpy's :class:`~numpy.random.SeedSequence` stays the reference: :func:`child_words`
checks its first and last child against it on every call and, should they ever differ
(a numpy that changed the algorithm), returns numpy's own children's words instead.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
from numpy.random.bit_generator import ISeedSequence
from numpy.typing import NDArray

__all__ = ["child_generator", "child_words"]

_MASK32 = 0xFFFFFFFF
_POOL = 4  # numpy's DEFAULT_POOL_SIZE (uint32 words)
_INIT_A, _MULT_A = 0x43B0D7E5, 0x931E8875
_INIT_B, _MULT_B = 0x8B51F9DD, 0x58F38DED
_MIX_L, _MIX_R = 0xCA01F9DD, 0x4973F715
_XSHIFT = np.uint32(16)

U32 = NDArray[np.uint32]


def _words32(n: int) -> list[int]:
    """A non-negative integer as little-endian 32-bit words (0 -> [0]), as numpy
    coerces a seed or a spawn key."""
    out = [n & _MASK32]
    n >>= 32
    while n:
        out.append(n & _MASK32)
        n >>= 32
    return out


class _Hash:
    """numpy's ``hashmix``: a multiplier that evolves with every call (the same for every
    child: it depends only on how many words were hashed), applied to arrays of words."""

    def __init__(self, init: int, mult: int) -> None:
        self.const, self.mult = init, mult

    def __call__(self, value: U32) -> U32:
        value = value ^ np.uint32(self.const)
        self.const = (self.const * self.mult) & _MASK32
        value = value * np.uint32(self.const)
        return value ^ (value >> _XSHIFT)


def _mix(x: U32, y: U32) -> U32:
    result = np.uint32(_MIX_L) * x - np.uint32(_MIX_R) * y
    return result ^ (result >> _XSHIFT)


def _pools(seed: int, keys: NDArray[np.int64]) -> list[U32]:
    """The entropy pools (4 words, each an array over the children) of the children
    ``SeedSequence(seed, spawn_key=(k,))`` for every ``k`` in ``keys`` (< 2**32)."""
    run = _words32(seed)
    run += [0] * (_POOL - len(run))  # a spawn key pads the run's entropy to the pool
    n = keys.size
    entropy = [np.full(n, w, dtype=np.uint32) for w in run] + [keys.astype(np.uint32)]
    hashmix = _Hash(_INIT_A, _MULT_A)
    pool = [hashmix(entropy[i]) for i in range(_POOL)]
    for src in range(_POOL):
        for dst in range(_POOL):
            if src != dst:
                pool[dst] = _mix(pool[dst], hashmix(pool[src]))
    for src in range(_POOL, len(entropy)):
        for dst in range(_POOL):
            pool[dst] = _mix(pool[dst], hashmix(entropy[src]))
    return pool


def _state(pool: list[U32], words64: int) -> NDArray[np.uint64]:
    """numpy's ``generate_state(words64, uint64)`` of each child: (children, words64)."""
    hashmix = _Hash(_INIT_B, _MULT_B)
    half = [hashmix(pool[i % _POOL]) for i in range(2 * words64)]
    lo = np.stack(half[0::2], axis=1).astype(np.uint64)
    hi = np.stack(half[1::2], axis=1).astype(np.uint64)
    return lo | (hi << np.uint64(32))  # numpy joins the 32-bit words little-endian


def _numpy_words(seed: int, keys: list[int], words64: int) -> NDArray[np.uint64]:
    children = [np.random.SeedSequence(seed, spawn_key=(k,)) for k in keys]
    return np.array([c.generate_state(words64, np.uint64) for c in children], dtype=np.uint64)


def child_words(seed: int, n: int, words64: int = 4) -> NDArray[np.uint64]:
    """``SeedSequence(seed).spawn(n)[i].generate_state(words64, uint64)`` for every child
    ``i``, as one array.

    Parameters
    ----------
    seed : int
        The root entropy (a non-negative integer).
    n : int
        Children (< 2**32).
    words64 : int, optional
        64-bit words per child (PCG64 takes 4; a child's first word identifies it).

    Returns
    -------
    ndarray of uint64, shape (n, words64)

    Examples
    --------
    >>> w = child_words(2025, 3)
    >>> kids = np.random.SeedSequence(2025).spawn(3)
    >>> all((w[i] == kids[i].generate_state(4, np.uint64)).all() for i in range(3))
    True
    """
    if n <= 0:
        return np.zeros((0, words64), dtype=np.uint64)
    words = _state(_pools(seed, np.arange(n, dtype=np.int64)), words64)
    ends = sorted({0, n - 1})
    if not np.array_equal(words[ends], _numpy_words(seed, ends, words64)):  # pragma: no cover
        return _numpy_words(seed, list(range(n)), words64)  # numpy changed its algorithm
    return words


class _Words(ISeedSequence):
    """A child's state words, computed already, handed to a bit generator."""

    __slots__ = ("_words",)

    def __init__(self, words: NDArray[np.uint64]) -> None:
        self._words = words

    def generate_state(self, n_words: int, dtype: Any = np.uint32) -> NDArray[np.uint64]:
        if dtype is not np.uint64 or n_words != self._words.size:  # pragma: no cover
            raise ValueError("these state words serve PCG64's seeding only")
        return self._words


def child_generator(words: NDArray[np.uint64]) -> np.random.Generator:
    """``numpy.random.default_rng(child)`` of the child whose 4 :func:`child_words` are
    ``words``: the same stream, draw for draw.

    Parameters
    ----------
    words : ndarray of uint64, shape (4,)
        One child's row of :func:`child_words`.

    Returns
    -------
    numpy.random.Generator
        A PCG64 generator seeded as ``default_rng`` seeds it from that child.

    Examples
    --------
    >>> rng = child_generator(child_words(7, 2)[1])
    >>> ref = np.random.default_rng(np.random.SeedSequence(7).spawn(2)[1])
    >>> bool((rng.uniform(size=3) == ref.uniform(size=3)).all())
    True
    """
    # PCG64 takes any ISeedSequence (numpy's stubs name SeedSequence only)
    return np.random.Generator(np.random.PCG64(cast("np.random.SeedSequence", _Words(words))))
