"""The paper's equations (kit.equations), checked against the paper's own numbers.

Each test reads like one of the paper's worked examples: the counter period of
sec. 3-2, the profiles of sec. 4 at their ends and midpoints, the Bayes update
of sec. 6, the classes of Table 3 and the hysteresis of Fig 12.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from kit import equations as eq

# The paper's sensor: R_min = 9.45 mm (sec. 3-2), omega about 30 deg (sec. 4).
RMIN = 0.00945
OMEGA = math.radians(30)
EPS = 0.2  # m, about one 0.19812 m cell (the kit's choice)

finite = {"allow_nan": False, "allow_infinity": False}
ranges = st.floats(0.5, 8.0, **finite)  # R, m
deltas = st.floats(0.0, 10.0, **finite)  # delta, m
thetas = st.floats(-math.pi, math.pi, **finite)  # theta, rad
omegas = st.floats(0.05, 3.0, **finite)  # omega, rad, inside (0, pi)
epss = st.floats(0.01, 0.4, **finite)  # eps, m
probabilities = st.floats(1e-6, 1 - 1e-6, **finite)  # p, away from 0 and 1
unit = st.floats(0.0, 1.0, **finite)
confidences = st.floats(0.01, 0.99, **finite)  # k


# --- Sec. 3-2: time of flight --------------------------------------------------


def test_counter_period_is_58_31_us_for_one_count_per_centimetre():
    # "In order that the counter rocks every centimetre, the clock period must
    # be 58.3 us": T = 2x/c with x = 1 cm, c = 343 m/s.
    assert eq.counter_period() == 2 * 0.01 / 343.0
    assert round(eq.counter_period() * 1e6, 2) == 58.31


def test_8_m_takes_46_6_ms_there_and_back():
    T = eq.counter_period()
    tof = eq.time_of_flight(800, T)  # 800 counts of 1 cm
    assert round(tof * 1e3, 1) == 46.6
    assert eq.range_from_tof(tof) == pytest.approx(8.0, rel=1e-12)


def test_range_from_tof_is_half_the_path():
    # d = c TOF / 2: one second there and back is 171.5 m at 343 m/s.
    assert eq.range_from_tof(1.0) == 171.5
    assert eq.range_from_tof(1.0, c=300.0) == 150.0


@given(st.integers(0, 100_000))
def test_counter_counts_inverts_eq_2(n):
    T = eq.counter_period()
    assert eq.counter_counts(eq.time_of_flight(n, T), T) == n
    # Half a period later the counter has not yet ticked again.
    assert eq.counter_counts(eq.time_of_flight(n, T) + 0.5 * T, T) == n


def test_speed_of_sound_at_20_degrees_is_the_papers_343():
    assert eq.speed_of_sound(20.0) == pytest.approx(343.0, abs=0.3)
    assert eq.speed_of_sound(0.0) == 331.3
    assert eq.speed_of_sound(30.0) > eq.speed_of_sound(20.0)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: eq.counter_period(x=0.0), "x"),
        (lambda: eq.counter_period(c=-343.0), "c"),
        (lambda: eq.time_of_flight(-1, 1e-5), "n"),
        (lambda: eq.time_of_flight(10, 0.0), "period"),
        (lambda: eq.range_from_tof(-1e-3), "tof"),
        (lambda: eq.speed_of_sound(-300.0), "temperature_c"),
    ],
)
def test_time_of_flight_rejects_impossible_values_by_name(call, name):
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        call()


# --- Sec. 4: the profiles at their ends and midpoints --------------------------


def test_pe_delta_at_its_ends_and_midpoint():
    # Eq (5) on an 8 m reading: surely empty at R_min, 1 - (1/2)^2 midway,
    # nothing left at R - eps.
    R = 8.0
    mid = (RMIN + R - EPS) / 2
    assert eq.pe_delta(RMIN, R, EPS, RMIN) == 1.0
    assert eq.pe_delta(mid, R, EPS, RMIN) == pytest.approx(0.75, rel=1e-12)
    assert eq.pe_delta(R - EPS, R, EPS, RMIN) == 0.0


def test_pe_theta_and_po_theta_at_their_ends_and_midpoints():
    # Eqs (6) and (9): 1 on the axis, 1 - (1/2)^2 at omega/4, 0 at the edges.
    for profile in (eq.pe_theta, eq.po_theta):
        assert profile(0.0, OMEGA) == 1.0
        for side in (-1, 1):
            assert profile(side * OMEGA / 4, OMEGA) == pytest.approx(0.75, rel=1e-12)
            assert profile(side * OMEGA / 2, OMEGA) == 0.0


def test_po_delta_at_its_ends_and_midpoints():
    # Eq (8): 1 on the arc delta = R, 0.75 half-way to either edge, 0 at R +- eps.
    R = 8.0
    assert eq.po_delta(R, R, EPS) == 1.0
    for side in (-1, 1):
        assert eq.po_delta(R + side * EPS / 2, R, EPS) == pytest.approx(0.75, rel=1e-12)
        assert eq.po_delta(R + side * EPS, R, EPS) == pytest.approx(0.0, abs=1e-12)


def test_products_of_eqs_4_and_7_at_the_midpoints():
    # Variable separation: P(x, y) = P(delta) P(theta), 0.75 * 0.75 at both midpoints.
    R = 8.0
    mid = (RMIN + R - EPS) / 2
    pe = eq.p_empty(mid, OMEGA / 4, R, EPS, RMIN, OMEGA)
    po = eq.p_occupied(R + EPS / 2, -OMEGA / 4, R, EPS, OMEGA)
    assert pe == pytest.approx(0.5625, rel=1e-12)
    assert po == pytest.approx(0.5625, rel=1e-12)


def test_profiles_broadcast_over_arrays():
    delta = np.linspace(0.0, 3.0, 7)[:, None]
    theta = np.linspace(-0.4, 0.4, 5)[None, :]
    pe = eq.p_empty(delta, theta, 2.0, EPS, RMIN, OMEGA)
    po = eq.p_occupied(delta, theta, 2.0, EPS, OMEGA)
    assert pe.shape == po.shape == (7, 5)
    expected = np.array(
        [
            [eq.p_empty(d, t, 2.0, EPS, RMIN, OMEGA) for t in theta[0]]
            for d in delta[:, 0]
        ]
    )
    np.testing.assert_array_equal(pe, expected)


@given(deltas, thetas, ranges, epss, omegas)
def test_profiles_lie_in_0_1(delta, theta, r, eps, omega):
    for value in (
        eq.pe_delta(delta, r, eps, RMIN),
        eq.po_delta(delta, r, eps),
        eq.pe_theta(theta, omega),
        eq.po_theta(theta, omega),
        eq.p_empty(delta, theta, r, eps, RMIN, omega),
        eq.p_occupied(delta, theta, r, eps, omega),
    ):
        assert 0.0 <= value <= 1.0


@given(deltas, thetas, ranges, epss, omegas)
def test_profiles_are_symmetric_in_theta(delta, theta, r, eps, omega):
    assert eq.pe_theta(theta, omega) == eq.pe_theta(-theta, omega)
    assert eq.p_empty(delta, theta, r, eps, RMIN, omega) == eq.p_empty(
        delta, -theta, r, eps, RMIN, omega
    )
    assert eq.p_occupied(delta, theta, r, eps, omega) == eq.p_occupied(
        delta, -theta, r, eps, omega
    )


@given(deltas, thetas, ranges, epss, omegas)
def test_profiles_are_zero_outside_their_regions(delta, theta, r, eps, omega):
    if delta < RMIN or delta > r - eps:
        assert eq.pe_delta(delta, r, eps, RMIN) == 0.0
        assert eq.p_empty(delta, theta, r, eps, RMIN, omega) == 0.0
    if abs(delta - r) > eps:
        assert eq.po_delta(delta, r, eps) == 0.0
        assert eq.p_occupied(delta, theta, r, eps, omega) == 0.0
    if abs(theta) > omega / 2:
        assert eq.pe_theta(theta, omega) == eq.po_theta(theta, omega) == 0.0
        assert eq.p_empty(delta, theta, r, eps, RMIN, omega) == 0.0
        assert eq.p_occupied(delta, theta, r, eps, omega) == 0.0


@given(deltas, thetas, ranges, epss, omegas)
def test_profiles_are_positive_inside_their_regions(delta, theta, r, eps, omega):
    inside_theta = abs(theta) < omega / 2 * (1 - 1e-9)
    if inside_theta and RMIN <= delta < (r - eps) - 1e-9 * r:
        assert eq.p_empty(delta, theta, r, eps, RMIN, omega) > 0.0
    if inside_theta and abs(delta - r) < eps * (1 - 1e-9):
        assert eq.p_occupied(delta, theta, r, eps, omega) > 0.0


@given(ranges, epss, st.floats(0.0, 1.0, **finite))
def test_pe_delta_falls_from_rmin_to_r_minus_eps(r, eps, a):
    assume(r - eps > RMIN)
    d1 = RMIN + a * (r - eps - RMIN)
    d2 = RMIN + min(1.0, a + 0.1) * (r - eps - RMIN)
    assert eq.pe_delta(d1, r, eps, RMIN) >= eq.pe_delta(d2, r, eps, RMIN)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: eq.pe_delta(1.0, 2.0, 0.0, RMIN), "eps"),
        (lambda: eq.po_delta(1.0, 2.0, -0.1), "eps"),
        (lambda: eq.p_empty(1.0, 0.0, 2.0, -0.2, RMIN, OMEGA), "eps"),
        (lambda: eq.pe_theta(0.0, 0.0), "omega"),
        (lambda: eq.po_theta(0.0, math.pi), "omega"),
        (lambda: eq.p_occupied(1.0, 0.0, 2.0, EPS, -1.0), "omega"),
        (lambda: eq.pe_delta(1.0, 2.0, EPS, -0.01), "rmin"),
        (lambda: eq.pe_delta(1.0, 2.0, EPS, 2.0), "rmin"),
        (lambda: eq.p_empty(1.0, 0.0, 0.005, EPS, RMIN, OMEGA), "rmin"),
        (lambda: eq.pe_delta(1.0, -2.0, EPS, RMIN), "r"),
        (lambda: eq.po_delta(1.0, 0.0, EPS), "r"),
        (lambda: eq.measurement_likelihood(0.0, 1.0, k=0.0), "k"),
        (lambda: eq.measurement_likelihood(0.0, 1.0, k=1.0), "k"),
        (lambda: eq.measurement_likelihood(0.0, 1.0, k=float("nan")), "k"),
    ],
)
def test_invalid_model_parameters_raise_naming_them(call, name):
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        call()


# --- Sec. 6: p(M|o) and the Bayes update ----------------------------------------


def test_measurement_likelihood_on_the_arc_on_the_axis_and_outside():
    # The kit's reading: p(M|o) = 1/2 + k/2 (PO - PE), k = 0.9.
    assert eq.measurement_likelihood(0.0, 1.0) == 0.95  # on the arc
    assert eq.measurement_likelihood(1.0, 0.0) == pytest.approx(0.05, rel=1e-12)
    assert eq.measurement_likelihood(0.0, 0.0) == 0.5  # no information


@given(unit, unit, confidences)
def test_measurement_likelihood_never_reaches_0_or_1(pe, po, k):
    p_m_o = eq.measurement_likelihood(pe, po, k)
    assert 0.0 < p_m_o < 1.0
    # More occupied than empty evidence never lowers p(M|o) below 1/2, and back.
    if po > pe:
        assert p_m_o >= 0.5
    elif po < pe:
        assert p_m_o <= 0.5
    else:
        assert p_m_o == 0.5


def test_bayes_update_worked_example():
    # A cell at the prior 0.5 (sec. 7) on the arc of one reading takes the
    # evidence, p(M|o) = 0.95; a second identical reading makes it surer.
    p1 = eq.bayes_update(0.5, 0.95)
    p2 = eq.bayes_update(p1, 0.95)
    assert p1 == pytest.approx(0.95, rel=1e-12)
    assert p2 == pytest.approx(0.95**2 / (0.95**2 + 0.05**2), rel=1e-12)
    # The same reading seen as "probably empty" undoes it.
    assert eq.bayes_update(p1, 0.05) == pytest.approx(0.5, rel=1e-12)


@given(probabilities, unit, unit, confidences)
def test_bayes_update_stays_in_0_1_and_moves_toward_the_evidence(p, pe, po, k):
    p_m_o = eq.measurement_likelihood(pe, po, k)
    after = eq.bayes_update(p, p_m_o)
    assert 0.0 < after < 1.0
    # Evidence moves p its way; tiny evidence may round to no move at all.
    if p_m_o > 0.5:  # evidence of occupancy
        assert after > p if p_m_o > 0.5 + 1e-3 else after >= p
    elif p_m_o < 0.5:  # evidence of emptiness
        assert after < p if p_m_o < 0.5 - 1e-3 else after <= p
    else:  # no information
        assert after == pytest.approx(p, rel=1e-12)


@given(probabilities, st.floats(0.005, 0.995), st.floats(0.005, 0.995))
def test_bayes_update_does_not_depend_on_the_order_of_readings(p, a, b):
    ab = eq.bayes_update(eq.bayes_update(p, a), b)
    ba = eq.bayes_update(eq.bayes_update(p, b), a)
    assert ab == pytest.approx(ba, rel=1e-9)


def test_certainty_maps_the_prior_to_unknown():
    # Sec. 7: the grid starts at 0.5, "an average occupancy certainty": v = 0.
    assert eq.certainty(0.5) == 0.0
    assert eq.certainty(1.0) == 1.0
    assert eq.certainty(0.0) == -1.0
    np.testing.assert_array_equal(eq.certainty([0.25, 0.75]), [-0.5, 0.5])


# --- Sec. 5-2, Table 3: the six classes -------------------------------------------


def _below(x):
    return float(np.nextafter(x, -np.inf))


def _above(x):
    return float(np.nextafter(x, np.inf))


@pytest.mark.parametrize(
    ("v", "cls"),
    [
        (-1.0, -3),  # highly empty [-1, -0.6[
        (_below(-0.6), -3),
        (-0.6, -2),  # fairly empty [-0.6, -0.3[
        (_below(-0.3), -2),
        (-0.3, -1),  # weakly empty [-0.3, 0[
        (_below(0.0), -1),
        (0.0, 0),  # unknown
        (_above(0.0), 1),  # weakly occupied ]0, 0.3]
        (0.3, 1),
        (_above(0.3), 2),  # fairly occupied ]0.3, 0.6]
        (0.6, 2),
        (_above(0.6), 3),  # highly occupied ]0.6, 1]
        (1.0, 3),
    ],
)
def test_classify_bounds_exactly_as_table_3(v, cls):
    assert eq.classify(v) == cls


@given(st.floats(-1.0, 1.0, **finite), st.floats(-1.0, 1.0, **finite))
def test_classify_is_monotone_and_keeps_the_sign_of_v(a, b):
    lo, hi = min(a, b), max(a, b)
    assert eq.classify(lo) <= eq.classify(hi)
    assert np.sign(eq.classify(a)) == np.sign(a)
    assert abs(eq.classify(a)) <= 3


@pytest.mark.parametrize("v", [-1.01, 1.01, float("nan")])
def test_classify_rejects_values_outside_minus_1_1(v):
    with pytest.raises(ValueError, match=r"\bv\b"):
        eq.classify(v)


# --- Fig 12: the hysteresis comparator ---------------------------------------------

EMP, UNK, OCC = eq.EMPTY, eq.UNKNOWN, eq.OCCUPIED


@pytest.mark.parametrize(
    ("before", "v", "after"),
    [
        (UNK, 0.26, OCC),  # unknown -> occupied above T_O = 0.25
        (UNK, 0.25, EMP),  # ... but not at T_O
        (UNK, 0.2, EMP),  # unknown -> empty below T_O
        (EMP, 0.26, OCC),  # empty -> occupied above T_O
        (EMP, 0.2, EMP),  # empty stays empty between T_E and T_O
        (OCC, 0.2, OCC),  # occupied stays occupied between T_E and T_O
        (OCC, 0.1, OCC),  # ... and at T_E = 0.1
        (OCC, 0.09, EMP),  # occupied -> empty below T_E
        (OCC, -0.5, EMP),
        (EMP, -0.5, EMP),
    ],
)
def test_hysteresis_transitions_of_fig_12(before, v, after):
    assert eq.hysteresis(before, v) == after


def test_hysteresis_loop_of_fig_12():
    # v rises through T_O and falls back through T_E: the cell turns occupied
    # at 0.26 and stays so until v drops below 0.1.
    vs = [0.0, 0.2, 0.26, 0.2, 0.12, 0.1, 0.09, 0.2, 0.3]
    states, s = [], UNK
    for v in vs:
        s = eq.hysteresis(s, v)
        states.append(s)
    assert states == [EMP, EMP, OCC, OCC, OCC, OCC, EMP, EMP, OCC]


@given(
    st.sampled_from([EMP, UNK, OCC]),
    st.floats(-1.0, 1.0, **finite),
    st.floats(-1.0, 1.0, **finite),
    st.floats(-1.0, 1.0, **finite),
)
def test_hysteresis_outside_the_band_depends_only_on_v(state, v, a, b):
    t_e, t_o = min(a, b), max(a, b)
    out = eq.hysteresis(state, v, t_o, t_e)
    assert out in (EMP, OCC)  # a comparator never answers unknown
    if v > t_o:
        assert out == OCC
    elif v < t_e:
        assert out == EMP
    else:  # the band [T_E, T_O]: occupied cells stay occupied, others empty
        assert out == (OCC if state == OCC else EMP)


def test_hysteresis_on_arrays_and_its_thresholds():
    out = eq.hysteresis(np.array([UNK, EMP, OCC, OCC]), np.array([0.2, 0.3, 0.2, 0.05]))
    np.testing.assert_array_equal(out, [EMP, OCC, OCC, EMP])
    with pytest.raises(ValueError, match=r"^t_e\b"):
        eq.hysteresis(UNK, 0.0, t_o=0.1, t_e=0.25)


# --- Sec. 5-1: back-propagation ------------------------------------------------------


def test_learning_rates_of_nn1():
    # eta = K / I with K = 2: 12 inputs per hidden neurone, 4 per output.
    assert eq.learning_rate(12) == pytest.approx(2 / 12, rel=1e-12)
    assert eq.learning_rate(4) == 0.5
    with pytest.raises(ValueError, match=r"^n_inputs\b"):
        eq.learning_rate(0)


def test_error_energy_and_global_error():
    y = np.array([[0.9, 0.1, 0.2], [1.0, 0.0, 0.0]])
    d = np.array([[1, 0, 0], [1, 0, 0]])
    energies = eq.error_energy(y, d)
    np.testing.assert_allclose(energies, [0.5 * (0.01 + 0.01 + 0.04), 0.0], rtol=1e-12)
    assert eq.global_error(energies) == pytest.approx(0.015, rel=1e-12)


def test_momentum_step_and_apply_step():
    # Eq (10) is eta delta y^T plus lambda times the previous change; eq (11) adds it.
    rng = np.random.default_rng(0)
    dw_prev = rng.normal(size=(3, 4))
    delta, y = rng.normal(size=3), rng.normal(size=4)
    dw = eq.momentum_step(dw_prev, 0.5, delta, y, lam=0.8)
    for j in range(3):
        for i in range(4):
            assert dw[j, i] == pytest.approx(
                0.5 * delta[j] * y[i] + 0.8 * dw_prev[j, i], rel=1e-12
            )
    w = rng.normal(size=(3, 4))
    np.testing.assert_array_equal(eq.apply_step(w, dw), w + dw)
