"""The runs' streams computed for all children at once equal numpy's SeedSequence's."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rpfc.campaign import load_campaign
from rpfc.campaign.seeds import child_generator, child_words


@settings(max_examples=60, deadline=None)
@given(
    seed=st.one_of(st.integers(0, 2**32 + 7), st.integers(0, 2**160)),
    n=st.integers(1, 40),
    words=st.integers(1, 6),
)
def test_child_words_are_numpys_spawned_childrens_state(seed, n, words):
    kids = np.random.SeedSequence(seed).spawn(n)
    expected = np.array([k.generate_state(words, np.uint64) for k in kids])
    got = child_words(seed, n, words)
    assert got.dtype == np.uint64
    assert got.shape == (n, words)
    assert np.array_equal(got, expected)


def test_many_children_and_no_children():
    kids = np.random.SeedSequence(2025).spawn(5000)
    got = child_words(2025, 5000)
    for i in (0, 1, 255, 256, 4095, 4999):  # spawn keys over one byte and over 12 bits
        assert np.array_equal(got[i], kids[i].generate_state(4, np.uint64))
    assert child_words(3, 0).shape == (0, 4)


@given(seed=st.integers(0, 2**64), i=st.integers(0, 9))
@settings(max_examples=25, deadline=None)
def test_generator_from_the_words_is_default_rng_of_the_child(seed, i):
    rng = child_generator(child_words(seed, 10)[i])
    ref = np.random.default_rng(np.random.SeedSequence(seed).spawn(10)[i])
    assert rng.uniform(0.5, 2.0) == ref.uniform(0.5, 2.0)
    assert rng.normal(1.0, 0.1) == ref.normal(1.0, 0.1)
    assert rng.integers(7) == ref.integers(7)
    assert np.array_equal(rng.random(9), ref.random(9))


def test_unpaired_runs_draw_from_their_own_child():
    spec = load_campaign(
        {
            "name": "t",
            "base": "paper-rpfc-condition1",
            "seed": 123,
            "grid": {"controller.kind": ["pfc", "rpfc"]},
            "random": {
                "draws": 4,
                "mismatch.mass": {"loguniform": [0.8, 1.25]},
                "disturbance.scale": {"normal": [1.0, 0.2]},
            },
        }
    )
    children = np.random.SeedSequence(123).spawn(8)  # one per run: not paired
    runs = spec.runs()
    assert [r.index for r in runs] == list(range(8))
    for run, child in zip(runs, children, strict=True):
        rng = np.random.default_rng(child)
        assert run.parameters["mismatch.mass"] == float(
            np.exp(rng.uniform(np.log(0.8), np.log(1.25)))
        )
        assert run.parameters["disturbance.scale"] == float(rng.normal(1.0, 0.2))
        assert run.seed == int(child.generate_state(1, np.uint64)[0]) & ((1 << 63) - 1)
    assert len({r.seed for r in runs}) == 8
