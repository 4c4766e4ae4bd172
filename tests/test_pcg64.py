"""util/pcg64.py draws numpy's default_rng(seed).uniform stream bit for bit, for any int seed."""

from __future__ import annotations

import numpy as np
import pytest

from halfcar_env.util.pcg64 import seed_words, uniform_streams

#: small seeds, every seed a sub-env could draw (< 2^63), the word boundaries, and longer entropy
#: (> 4 words: SeedSequence's second mixing loop)
SEEDS = (list(range(300)) + [int(s) for s in np.random.default_rng(5).integers(0, 2**63 - 1, 200)]
         + [2**31, 2**32 - 1, 2**32, 2**32 + 1, 2**63 - 1, 2**64 - 1, 2**64, 2**96 + 3, 2**127 + 11,
            2**160 + 7, 2**200 + 1, 3**150])  # fmt: skip


def test_uniform_streams_equal_numpy() -> None:
    words, counts = seed_words(SEEDS)
    out = uniform_streams(words, counts, 0.0, 2.0 * np.pi, np.empty((len(SEEDS), 300)))
    ref = np.stack([np.random.default_rng(s).uniform(0.0, 2.0 * np.pi, 300) for s in SEEDS])
    np.testing.assert_array_equal(out.view(np.uint64), ref.view(np.uint64))


@pytest.mark.parametrize("low, high", [(0.0, 1.0), (-3.5, 2.25)])
def test_other_bounds_and_lengths(low: float, high: float) -> None:
    seeds = [0, 1, 2, 99, 2**40, 2**70]  # 6 streams: one group of four in lockstep and a partial one
    words, counts = seed_words(seeds)
    for m in (1, 7, 846):
        out = uniform_streams(words, counts, low, high, np.empty((len(seeds), m)))
        for r, s in enumerate(seeds):
            assert out[r].tobytes() == np.random.default_rng(s).uniform(low, high, m).tobytes()


@pytest.mark.parametrize("bad", [-1, 1.5, True, "3", None])
def test_seed_words_rejects_what_default_rng_would_not_take(bad: object) -> None:
    with pytest.raises(ValueError, match="seeds must be ints >= 0"):
        seed_words([0, bad])  # type: ignore[list-item]


def test_seed_words_as_seedsequence_splits_an_int() -> None:
    words, counts = seed_words([0, 5, 2**32 + 7])
    assert counts.tolist() == [1, 1, 2]
    assert words[2, :2].tolist() == [7, 1]
    assert seed_words([])[0].shape == (0, 1)


@pytest.mark.parametrize("limit", [2**32, 2**64])
def test_plain_int_seeds_split_as_the_general_loop(limit: int) -> None:
    """A list of plain ints below 2**64 is split at once; it gives what the per-seed loop gives."""
    seeds = [s for s in SEEDS if s < limit]
    fast = seed_words(seeds)
    slow = seed_words([np.uint64(s) for s in seeds])  # numpy integers: the per-seed loop
    assert fast[0].shape == (len(seeds), 1 if limit == 2**32 else 2)
    for a, b in zip(fast, slow):
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)
