"""Grader of lesson 01: time of flight and the counter (eqs. (1)-(3))."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kit import equations as ref
from kit.grading import agree, expect, same_signature

resolution = st.floats(1e-4, 0.1)
sound = st.floats(250.0, 400.0)
period = st.floats(1e-6, 1e-3)
seconds = st.floats(0.0, 0.1)
counts = st.integers(0, 100_000)


@pytest.mark.points(1)
def test_counter_period_paper(ex):
    """Eq. (1) at the paper's numbers: 1 cm per count at 343 m/s."""
    same_signature(ex.counter_period, ref.counter_period)
    agree(
        ex.counter_period,
        ref.counter_period,
        0.01,
        343.0,
        hint="eq. (1) is T = 2x/c: 1 cm at 343 m/s gives 58.31 us",
    )
    agree(
        ex.counter_period,
        ref.counter_period,
        hint="with no arguments, use the defaults x = 0.01 m, c = 343 m/s",
    )


@pytest.mark.points(1)
@given(x=resolution, c=sound)
def test_counter_period_any(ex, x, c):
    """Eq. (1) for any resolution and speed of sound, numbers and arrays."""
    agree(
        ex.counter_period,
        ref.counter_period,
        x,
        c,
        hint="T = 2x/c: the factor 2 is the way there and back",
    )
    agree(
        ex.counter_period,
        ref.counter_period,
        np.array([x, 2 * x]),
        c,
        hint="counter_period must work on an array of resolutions too",
    )


@pytest.mark.points(1)
@given(n=counts, t=period)
def test_time_of_flight(ex, n, t):
    """Eq. (2): TOF = T * N, for numbers and arrays of counts."""
    same_signature(ex.time_of_flight, ref.time_of_flight)
    agree(ex.time_of_flight, ref.time_of_flight, n, t, hint="eq. (2) is TOF = T * N")
    agree(
        ex.time_of_flight,
        ref.time_of_flight,
        np.array([0, n, 2 * n]),
        t,
        hint="time_of_flight must work on an array of counts too",
    )


@pytest.mark.points(1)
def test_range_worked(ex):
    """Eq. (3) on a worked value: 250 counts of 1 cm is 2.5 m."""
    same_signature(ex.range_from_tof, ref.range_from_tof)
    tof = ref.time_of_flight(250, ref.counter_period())
    got = agree(
        ex.range_from_tof,
        ref.range_from_tof,
        tof,
        hint="eq. (3) is d = c TOF / 2: 250 counts of 1 cm must give 2.5 m",
    )
    expect(abs(got - 2.5) < 1e-9, "250 counts of 1 cm must give 2.5 m")


@pytest.mark.points(1)
@given(tof=seconds, c=sound)
def test_range_any(ex, tof, c):
    """Eq. (3) for any time of flight and speed of sound."""
    agree(
        ex.range_from_tof,
        ref.range_from_tof,
        tof,
        c,
        hint="d = c TOF / 2: halve it, the sound went there and back",
    )
    agree(
        ex.range_from_tof,
        ref.range_from_tof,
        np.array([tof, tof / 2]),
        c=c,
        hint="range_from_tof must work on an array of times too",
    )


@pytest.mark.points(2)
def test_counter_counts_worked(ex):
    """The counter counts whole periods: it floors, never rounds."""
    same_signature(ex.counter_counts, ref.counter_counts)
    T = ref.counter_period()
    for frac in (0.0, 0.5, 0.99):
        agree(
            ex.counter_counts,
            ref.counter_counts,
            (123 + frac) * T,
            T,
            hint="N = floor(TOF / T): 123.99 periods are still 123 counts",
        )
    tofs = np.array([0.0, 0.4, 1.0, 7.7, 800.0]) * T
    got = agree(
        ex.counter_counts,
        ref.counter_counts,
        tofs,
        T,
        hint="counter_counts must work on an array of times too",
    )
    expect(
        np.asarray(got).dtype.kind in "iu",
        "counter_counts must return integers (use .astype(np.int64))",
    )


@pytest.mark.points(1)
@given(n=counts, t=period)
def test_counter_counts_exact_multiples(ex, n, t):
    """An exact multiple of T gives exactly N, despite floating point."""
    agree(
        ex.counter_counts,
        ref.counter_counts,
        ref.time_of_flight(n, t),
        t,
        hint="an exact multiple N*T must give N: multiply TOF/T by (1 + 1e-12) "
        "before np.floor",
    )


@pytest.mark.points(1)
@given(r=st.floats(0.01, 8.0), temp=st.floats(-20.0, 40.0))
def test_quantised_range(ex, r, temp):
    """Eqs. (1)-(3) together: the range read back lies within one count below
    the true range."""
    c = ex.speed_of_sound(temp)
    T = ex.counter_period(0.01, c)
    n = ex.counter_counts(2 * r / c, T)
    d = ex.range_from_tof(ex.time_of_flight(n, T), c)
    expect(
        d <= r + 1e-9 and r - d < 0.01 + 1e-9,
        f"a true range of {r:.4f} m must read back between {r - 0.01:.4f} and "
        f"{r:.4f} m (you read {float(d):.4f} m): check the chain of eqs. (1)-(3)",
    )


@pytest.mark.points(1)
@given(temp=st.floats(-40.0, 60.0))
def test_speed_of_sound(ex, temp):
    """c = 331.3 sqrt(1 + T/273.15), and 343.2 m/s at 20 degC."""
    same_signature(ex.speed_of_sound, ref.speed_of_sound)
    agree(
        ex.speed_of_sound,
        ref.speed_of_sound,
        20.0,
        hint="c = 331.3 sqrt(1 + T/273.15) gives 343.2 m/s at 20 degC",
    )
    agree(
        ex.speed_of_sound,
        ref.speed_of_sound,
        temp,
        hint="c = 331.3 sqrt(1 + T/273.15), T in degC",
    )
    agree(
        ex.speed_of_sound,
        ref.speed_of_sound,
        np.array([temp, 20.0]),
        hint="speed_of_sound must work on an array of temperatures too",
    )
