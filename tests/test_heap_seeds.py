"""The seeds a heap deck gives LIGGGHTS: primes above 10000, all different within one deck (LIGGGHTS
refuses an insertion whose distribution templates share a seed), unchanged where they never collided."""

import math

import pytest

from post import heap
from post.diagnosis_study import SYNTHETIC_SEED_BASE


def is_prime(n):
    return n > 1 and all(n % p for p in range(2, math.isqrt(n) + 1))


@pytest.mark.parametrize("replicate", [0, 1, 2, 7, SYNTHETIC_SEED_BASE, SYNTHETIC_SEED_BASE + 1,
                                       SYNTHETIC_SEED_BASE + 3, SYNTHETIC_SEED_BASE + 54])
def test_every_seed_of_a_deck_is_a_distinct_prime(replicate):
    seeds = heap.case_seeds(replicate)
    templates = heap.template_seeds(seeds["templates"], 10)   # the mixture's 2 x 5 sizes
    every = [seeds["insertion"], seeds["distribution"], *templates]
    assert len(set(every)) == len(every)
    assert all(s > 10000 and is_prime(s) for s in every)


def test_a_prime_gap_wider_than_the_stride_takes_the_next_prime():
    # replicate 1,000,003 (a synthetic dataset's): two templates' strides end in one prime gap, both
    # at 1000013723, which LIGGGHTS refused ("all the random seeds ... are different")
    first = heap.case_seeds(SYNTHETIC_SEED_BASE + 3)["templates"]
    plain = [heap.primes_above(first + 97 * i, 1)[0] for i in range(10)]
    assert len(set(plain)) < len(plain)          # the collision is real
    fixed = heap.template_seeds(first, 10)
    assert len(set(fixed)) == 10
    # where the plain rule gave distinct seeds, it is kept: every earlier deck renders as before
    assert [f for f, p in zip(fixed, plain) if f != p] == [fixed[i] for i in range(1, 10) if plain[i] == plain[i - 1]]
    # the studies' and the diagnosis's own seeds (0-59) never collided: their decks are unchanged
    for replicate in range(60):
        first = heap.case_seeds(replicate)["templates"]
        assert heap.template_seeds(first, 10) == [heap.primes_above(first + 97 * i, 1)[0] for i in range(10)]
