"""kit.controller: what NN1 reads, who steers, and the decisions it records."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from kit import controller as kc
from kit import nets, sim
from kit import scenario as ks
from kit.grid import OccupancyGrid

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "scenarios" / "tiny_room.yaml"
ARC = [7 / 16, 15 / 16, 15 / 16, 7 / 16]  # eq. (9) at the middles of 4 sectors


def _wall_ahead(r=0.5):
    g = OccupancyGrid(20, 10, 0.2)
    g.integrate(1.0, 1.0, 0.0, r)
    return g


def test_the_map_reading_is_the_arc_cells_occupied_certainty():
    g = _wall_ahead()
    rows, cols = g.arc_cells(1.0, 1.0, 0.0, 0.5)
    e = kc.nn1_inputs(g, 1.0, 1.0, 0.0, 0.5, 0.6, "map")
    np.testing.assert_array_equal(e, np.maximum(g.v[rows, cols], 0))
    assert np.all(e > 0) and np.all(e < 1)
    # A map that believes the arc empty gives zeros, echo or not: the finding.
    for _ in range(5):
        g.integrate(0.0, 1.0, 0.0, 3.0)
    assert kc.nn1_inputs(g, 1.0, 1.0, 0.0, 0.5, 0.6, "map").tolist() == [0.0] * 4


def test_the_cone_reading_is_graded_by_the_pings_agreement():
    g = _wall_ahead()
    both = kc.nn1_inputs(g, 1.0, 1.0, 0.0, 0.5, 0.6, "cone", pings=[0.5, 0.5])
    np.testing.assert_allclose(both, ARC)
    one = kc.nn1_inputs(g, 1.0, 1.0, 0.0, 0.5, 0.6, "cone", pings=[0.5, None])
    np.testing.assert_allclose(one, np.multiply(ARC, 0.5))
    # Pings 2 cm either side of their average agree by eq. (8): 1 - (0.02/eps)^2.
    apart = kc.nn1_inputs(g, 1.0, 1.0, 0.0, 0.5, 0.6, "cone", pings=[0.48, 0.52])
    np.testing.assert_allclose(apart, np.multiply(ARC, 1 - (0.02 / g.eps) ** 2))
    assert kc.nn1_inputs(g, 1.0, 1.0, 0.0, 0.5, 0.6, "constant").tolist() == ARC


def test_the_pings_reading_is_each_pings_profile_on_its_arc_cells_averaged():
    g = _wall_ahead()
    x, y = 1.0, 1.0
    rows, cols = g.arc_cells(x, y, 0.0, 0.5)
    cx, cy = g.g2w(cols, rows)
    d = np.hypot(cx - x, cy - y)  # eq. (8) at each arc cell's own centre
    profile = np.multiply(ARC, 1 - ((d - 0.5) / g.eps) ** 2)
    both = kc.nn1_inputs(g, x, y, 0.0, 0.5, 0.6, "pings", pings=[0.5, 0.5])
    np.testing.assert_allclose(both, profile)
    one = kc.nn1_inputs(g, x, y, 0.0, 0.5, 0.6, "pings", pings=[0.5, None])
    np.testing.assert_allclose(one, profile / 2)
    # Graded by where the cells lie in the band: not the fixed sector values.
    assert not np.allclose(both, ARC) and np.all((both > 0) & (both <= 1))
    # The gate is per ping: an average beyond the safety with one ping within
    # it is half seen, where the averaged readings are silent.
    half = kc.nn1_inputs(g, x, y, 0.0, 0.605, 0.6, "pings", pings=[0.59, 0.62])
    assert np.all(half > 0) and half.max() < 0.5
    for reading in ("cone", "constant", "map"):
        silent = kc.nn1_inputs(g, x, y, 0.0, 0.605, 0.6, reading, pings=[0.59, 0.62])
        assert silent.tolist() == [0.0] * 4


def test_the_pings_reading_varies_with_the_position_in_the_cell():
    g = OccupancyGrid(20, 10, 0.2)
    seen = {
        tuple(kc.nn1_inputs(g, 1.0 + dx, 1.0, 0.0, 0.5, 0.6, "pings").round(3))
        for dx in np.linspace(0.0, 0.19, 8)
    }
    assert len(seen) >= 4


def test_shipped_nn1_reads_the_pings_arcs_as_table1():
    """Every arc the pings reading gives (one ping or both, any cell offset)."""
    net = nets.load_nn1()
    g = OccupancyGrid(40, 40, 0.2)
    rng = np.random.default_rng(1)
    arcs = []
    for _ in range(200):
        x, y = rng.uniform(3.0, 5.0, 2)
        q = rng.uniform(0.05, 0.6, 2)
        pings = [q[0], None] if rng.random() < 0.5 else list(q)
        arcs.append(
            kc.nn1_inputs(
                g, x, y, rng.uniform(-np.pi, np.pi), q.mean(), 0.6, "pings", pings=pings
            )
        )
    arcs = np.array(arcs)
    assert np.all(arcs.max(axis=1) > 0)
    k = np.arange(8)
    Y = np.stack([(k >> 2) & 1, (k >> 1) & 1, k & 1], axis=1).astype(bool)
    for i in range(0, len(arcs) - 2, 3):
        X = np.where(np.repeat(Y, 4, axis=1), arcs[i : i + 3].ravel(), 0.0)
        assert net.predict(X).tolist() == Y.tolist()


@pytest.mark.parametrize("reading", kc.NN1_INPUTS)
@pytest.mark.parametrize("r", [None, 0.61, 5.0, float("nan")])
def test_every_reading_is_zero_without_an_echo_within_the_safety(reading, r):
    g = _wall_ahead()
    e = kc.nn1_inputs(g, 1.0, 1.0, 0.0, r, 0.6, reading, pings=[r, r])
    assert e.tolist() == [0.0] * 4


def test_a_bad_reading_is_refused():
    with pytest.raises(ValueError, match="reading must be one of"):
        kc.nn1_inputs(_wall_ahead(), 1.0, 1.0, 0.0, 0.5, 0.6, "guess")
    with pytest.raises(ValueError, match="pings"):
        kc.nn1_inputs(_wall_ahead(), 1.0, 1.0, 0.0, 0.5, 0.6, "cone", pings=[])


def test_threshold_rule_is_any_input_above_zero():
    assert kc.threshold_rule(np.zeros(12)) == (False, False, False)
    x = np.zeros(12)
    x[7] = 1e-9
    assert kc.threshold_rule(x) == (False, True, False)


def test_shipped_nn1_is_not_the_threshold_rule():
    """NN1 answers graded evidence: strong arcs obstructed, noise-level ones free."""
    net = nets.load_nn1()
    k = np.arange(8)
    Y = np.stack([(k >> 2) & 1, (k >> 1) & 1, k & 1], axis=1).astype(bool)
    for scale in (0.5, 1.0):  # one ping of two, or both, echoed
        X = np.where(np.repeat(Y, 4, axis=1), np.tile(ARC, 3) * scale, 0.0)
        assert net.predict(X).tolist() == Y.tolist()
    faint = np.full((1, 12), 0.005)  # positive, so the rule says obstructed
    assert kc.threshold_rule(faint[0]) == (True, True, True)
    assert net.predict(faint)[0].tolist() == [False, False, False]
    # Its confidence grows with the evidence, which a 0/1 rule's cannot.
    p = [net.predict_proba(np.full((1, 12), v))[0, 0] for v in (0.01, 0.03, 0.06, 0.2)]
    assert p == sorted(p) and p[0] < 0.5 < p[-1]


def _tiny(**robot):
    sc = ks.load(TINY)
    return replace(sc, robot=replace(sc.robot, **robot))


def test_decisions_are_recorded_and_scored_against_the_truth():
    r = sim.run(_tiny())
    d = r.trace.decisions
    assert len(d) == r.metrics["positions"] == r.metrics["nn1"]["decisions"]
    n = r.metrics["nn1"]
    assert n["distinct_inputs"] == len({tuple(np.round(e.inputs, 3)) for e in d})
    assert n["distinct_inputs"] > 4  # graded: not three booleans
    assert n["accuracy"] >= n["baseline_accuracy"]
    conf = n["confusion"]
    assert sum(sum(row.values()) for row in conf.values()) == 3 * len(d)
    right = conf["obstructed"]["obstructed"] + conf["free"]["free"]
    assert right == pytest.approx(n["accuracy"] * 3 * len(d))


def test_a_navigator_that_always_says_free_is_caught(monkeypatch):
    class Free:
        def predict(self, X):
            return np.zeros((len(X), 3), dtype=bool)

    good = sim.run(_tiny()).metrics
    monkeypatch.setattr(nets, "load_nn1", Free)
    bad = sim.run(_tiny()).metrics
    assert bad["nn1"]["accuracy"] < good["nn1"]["accuracy"]
    assert bad["nn1"]["accuracy"] < bad["nn1"]["baseline_accuracy"]
    assert bad["safety_overrides"] > 0 == good["safety_overrides"]


def test_the_threshold_navigator_steers_instead_of_nn1(monkeypatch):
    class Free:
        def predict(self, X):
            return np.zeros((len(X), 3), dtype=bool)

    monkeypatch.setattr(nets, "load_nn1", Free)
    r = sim.run(_tiny(navigator="threshold"))
    assert r.metrics["safety_overrides"] == 0  # the rule sees every near echo
    assert r.metrics["nn1"]["accuracy"] < r.metrics["nn1"]["baseline_accuracy"]


@pytest.mark.parametrize("field, value", [("nn1_inputs", "guess"), ("navigator", 1)])
def test_scenario_fields_are_checked(field, value):
    with pytest.raises(Exception, match=f"robot.{field}"):
        ks.from_dict({"name": "x", "robot": {field: value}})


def test_scenario_fields_reach_the_plan():
    sc = ks.from_dict(
        {"name": "x", "robot": {"nn1_inputs": "map", "navigator": "threshold"}}
    )
    plan = sim.plan_of(sc)
    assert (plan.nn1_inputs, plan.navigator) == ("map", "threshold")
    assert (ks.from_dict({"name": "y"}).robot.nn1_inputs, plan.pings) == ("pings", 2)
    assert math.isclose(plan.safety, 3 * 0.19812)


def test_free_footprint_is_a_checked_model_field():
    with pytest.raises(Exception, match="model.free_footprint"):
        ks.from_dict({"name": "x", "model": {"free_footprint": "yes"}})
    sc = ks.from_dict({"name": "x", "model": {"free_footprint": True}})
    r = sim.run(replace(ks.load(TINY), model={**ks.load(TINY).model, **sc.model}))
    assert r.grid.free_footprint and r.metrics["path_occupied"] == 0
    assert r.grid.visited.sum() == r.metrics["path_cells"]


@pytest.mark.parametrize("value", [0, 1, "low", True])
def test_k_e_is_a_checked_model_field(value):
    with pytest.raises(Exception, match="model.k_e"):
        ks.from_dict({"name": "x", "model": {"k_e": value}})
    assert ks.from_dict({"name": "x", "model": {"k_e": 0.2}}).model["k_e"] == 0.2
