"""The sensor's counter: the fast path every ping takes is eqs. (1)-(3)."""

import numpy as np
import pytest

from kit.sensor import Sensor


@pytest.mark.parametrize("temperature", [-10.0, 20.0, 35.0])
def test_quantise_is_counts_then_range_of(temperature):
    s = Sensor(temperature=temperature)
    rng = np.random.default_rng(7)
    ranges = np.concatenate(
        [rng.uniform(0.0, 8.0, 2000), np.arange(0, 801) * 0.01, [1e-9, 7.999999]]
    )
    for r in ranges.tolist():
        n, reported = s.quantise(r)
        assert n == s.counts(r)
        assert reported == s.range_of(n)


def test_reported_range_never_exceeds_the_true_one():
    s = Sensor()
    for r in np.linspace(0.01, 8.0, 997).tolist():
        n, reported = s.quantise(r)
        assert reported <= r + 1e-12 and r - reported < s.resolution + 1e-12
