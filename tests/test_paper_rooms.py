"""The paper's experiment with the kit's defaults: the targets it must meet.

Both of the paper's rooms, run as shipped: NN1 decides on graded evidence
(at least 20 distinct input vectors), is right about the way ahead, left and
right at least 95 % of the time and no less often than the rule "any input
> 0", and the map is good (occupied F1 >= 0.75, coverage >= 0.95).  With the
kit's remedy for the paper's unexplained passages, ``model.free_footprint``
(docs/PAPER.md 4.8), no cell the robot's centre drove through ends occupied,
in the paper's rooms and in the kit's own.
"""

from functools import cache
from pathlib import Path

import pytest
import yaml

from kit import scenario as ks
from kit import sim

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@cache
def metrics(stem: str, free_footprint: bool = False) -> dict:
    path = SCENARIOS / f"{stem}.yaml"
    if not free_footprint:
        return sim.run(ks.load(path)).metrics
    data = yaml.load(path.read_text(), Loader=ks.Loader)  # the kit's safe loader
    data = ks.apply_overrides(data, {"model.free_footprint": True})
    return sim.run(ks.from_dict(data, str(path))).metrics


@pytest.mark.slow
@pytest.mark.parametrize("stem", ["divided_room", "cluttered_room"])
def test_nn1_decides_on_graded_evidence_and_is_right(stem):
    m = metrics(stem)
    n = m["nn1"]
    assert n["distinct_inputs"] >= 20
    assert n["accuracy"] >= 0.95
    assert n["accuracy"] >= n["baseline_accuracy"]


@pytest.mark.slow
@pytest.mark.parametrize("stem", ["divided_room", "cluttered_room"])
def test_the_paper_rooms_map_well_with_the_defaults(stem):
    m = metrics(stem)
    assert m["occupied_f1"] >= 0.75
    assert m["coverage"] >= 0.95
    assert 0 < m["strict_occupied_f1"] <= m["occupied_f1"]


@pytest.mark.slow
@pytest.mark.parametrize(
    "stem", ["divided_room", "cluttered_room", "l_shaped_flat", "slanted_wall"]
)
def test_with_the_free_footprint_no_path_cell_ends_occupied(stem):
    assert metrics(stem, free_footprint=True)["path_occupied"] == 0
    # Without it the paper's passages stay closed (docs/PAPER.md 4.8).
    if stem in ("divided_room", "cluttered_room"):
        assert metrics(stem)["path_occupied"] > 0
