"""Random streams keyed by (seed, purpose, tick): the noise of tick k depends on the seed and k
alone, so a run resumed at tick k draws exactly what the uninterrupted run drew.

A stream is numpy's `default_rng(SeedSequence(seed, spawn_key=key))`, bit for bit: a PCG64
Generator whose state is SeedSequence's hash of the seed and key, computed here by a numba port of
that hash (the same words at a third of the cost, paid by every tick's sensing)."""

from __future__ import annotations

import numpy as np
from numpy.random.bit_generator import ISpawnableSeedSequence

from tether.compiled import compiled

SENSING = 0
FRAMES = 1
GENERATOR = 2

WORD = 0xFFFFFFFF
POOL = 4  # SeedSequence's default pool size, in 32-bit words


@compiled
def _hashmix(value, constant):
    value ^= constant
    constant = (constant * 0x931E8875) & WORD
    value = (value * constant) & WORD
    return value ^ (value >> 16), constant


@compiled
def _mix(x, y):
    result = (0xCA01F9DD * x - 0x4973F715 * y) & WORD
    return result ^ (result >> 16)


@compiled
def _pcg64_seed(entropy):
    """SeedSequence's mix_entropy of the 32-bit words `entropy` into its pool, then its
    generate_state(4, uint64) (as int64 bit patterns); 32-bit arithmetic in int64, masked."""
    pool = np.zeros(POOL, dtype=np.int64)
    constant = 0x43B0D7E5
    for i in range(POOL):
        pool[i], constant = _hashmix(entropy[i] if i < len(entropy) else 0, constant)
    for source in range(POOL):
        for target in range(POOL):
            if source != target:
                mixed, constant = _hashmix(pool[source], constant)
                pool[target] = _mix(pool[target], mixed)
    for source in range(POOL, len(entropy)):
        for target in range(POOL):
            mixed, constant = _hashmix(entropy[source], constant)
            pool[target] = _mix(pool[target], mixed)
    words = np.empty(8, dtype=np.int64)
    constant = 0x8B51F9DD
    for i in range(8):
        value = pool[i % POOL] ^ constant
        constant = (constant * 0x58F38DED) & WORD
        value = (value * constant) & WORD
        words[i] = value ^ (value >> 16)
    state = np.empty(4, dtype=np.int64)
    for i in range(4):  # little-endian pairs of words
        state[i] = words[2 * i] | (words[2 * i + 1] << 32)
    return state


def _words(value: int) -> list[int]:
    """SeedSequence's 32-bit words of a non-negative integer, lowest first ([0] for 0)."""
    words = [value & WORD]
    value >>= 32
    while value:
        words.append(value & WORD)
        value >>= 32
    return words


def entropy(seed: int, key: tuple[int, ...]) -> np.ndarray:
    """SeedSequence(seed, spawn_key=key)'s 32-bit words as it mixes them (int64), for
    `_pcg64_seed`: the seed's words padded to the pool, then the key's (non-negative integers)."""
    if seed <= WORD and max(key) <= WORD:  # one word each: the usual case, without the loops
        words = [seed, 0, 0, 0, *key]
    else:
        run = _words(seed)
        words = run + [0] * (POOL - len(run)) + [w for k in key for w in _words(k)]
    return np.array(words, dtype=np.int64)


_U64 = np.uint64
_LOW32 = _U64(0xFFFFFFFF)
_MULTIPLIER = (_U64(2549297995355413924), _U64(4865540595714422341))  # PCG's 128-bit LCG multiplier
_DOUBLE = 1.0 / 9007199254740992.0  # 2**-53


@compiled
def _mulhi(a, b):
    """The high 64 bits of the 128-bit product of the uint64 a and b."""
    a0, a1, b0, b1 = a & _LOW32, a >> _U64(32), b & _LOW32, b >> _U64(32)
    low, cross0, cross1 = a0 * b0, a0 * b1, a1 * b0
    middle = (low >> _U64(32)) + (cross0 & _LOW32) + (cross1 & _LOW32)
    return a1 * b1 + (cross0 >> _U64(32)) + (cross1 >> _U64(32)) + (middle >> _U64(32))


@compiled
def _step(pcg):
    """PCG64's 128-bit LCG step on pcg = [state high, state low, increment high, increment low]:
    state · multiplier + increment, mod 2¹²⁸."""
    high, low = pcg[0], pcg[1]
    product = low * _MULTIPLIER[1]
    new_low = product + pcg[3]
    carry = _U64(1) if new_low < product else _U64(0)
    pcg[0] = high * _MULTIPLIER[1] + low * _MULTIPLIER[0] + _mulhi(low, _MULTIPLIER[1]) + pcg[2] + carry
    pcg[1] = new_low


@compiled
def pcg64(entropy):
    """numpy's PCG64 seeded by SeedSequence's words `entropy` (`entropy()`), as its state array
    [state high, state low, increment high, increment low] (uint64): pcg64_set_seed's srandom."""
    words = _pcg64_seed(entropy).view(np.uint64)
    pcg = np.zeros(4, dtype=np.uint64)
    pcg[2] = (words[2] << _U64(1)) | (words[3] >> _U64(63))
    pcg[3] = (words[3] << _U64(1)) | _U64(1)
    _step(pcg)
    low = pcg[1] + words[1]
    pcg[0] += words[0] + (_U64(1) if low < pcg[1] else _U64(0))
    pcg[1] = low
    _step(pcg)
    return pcg


@compiled
def doubles(pcg, out, low, span):
    """Fill `out` with numpy's Generator draws from the state `pcg`, advanced: `low + span · u`,
    u its next_double ((next64 >> 11) · 2⁻⁵³, next64 XSL-RR of the stepped state): random() is
    (0, 1), uniform(a, b) is (a, b − a)."""
    flat = out.reshape(-1)
    for i in range(flat.shape[0]):
        _step(pcg)
        value = pcg[0] ^ pcg[1]
        turn = pcg[0] >> _U64(58)
        value = (value >> turn) | (value << ((_U64(64) - turn) & _U64(63)))
        flat[i] = low + span * (float(value >> _U64(11)) * _DOUBLE)


class _Seed(ISpawnableSeedSequence):
    """`SeedSequence(seed, spawn_key=key)` for PCG64: the state it is asked for computed by
    `_pcg64_seed`, anything else (spawning, other words) by numpy's SeedSequence itself."""

    def __init__(self, seed: int, key: tuple[int, ...]):
        self.entropy, self.spawn_key = seed, key
        self._real: np.random.SeedSequence | None = None

    def real(self) -> np.random.SeedSequence:
        if self._real is None:
            self._real = np.random.SeedSequence(self.entropy, spawn_key=self.spawn_key)
        return self._real

    def generate_state(self, n_words, dtype=np.uint32):
        if n_words != 4 or not (dtype is np.uint64 or np.dtype(dtype) == np.uint64):
            return self.real().generate_state(n_words, dtype)
        return _pcg64_seed(entropy(self.entropy, self.spawn_key)).view(np.uint64)

    def spawn(self, n_children):
        return self.real().spawn(n_children)


def stream(seed: int, *key: int) -> np.random.Generator:
    """numpy's default_rng(SeedSequence(seed, spawn_key=key)), the same Generator bit for bit."""
    if not (type(seed) is int and seed >= 0 and key and all(type(k) is int and k >= 0 for k in key)):
        return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))  # numpy's checks
    return np.random.Generator(np.random.PCG64(_Seed(seed, key)))  # type: ignore[arg-type]  # an ISeedSequence


def sensing(seed: int, tick: int) -> np.random.Generator:
    """The measurement-noise and shuffle stream of one tick."""
    return stream(seed, SENSING, tick)
