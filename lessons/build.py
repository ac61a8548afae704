"""Build the lessons' notebooks: ``python lessons/build.py`` (``--check`` to
verify that the committed notebooks are what this script makes).

Each lesson's notebook is written here as plain text, cells separated by
``%% md`` and ``%% code`` lines, so that a change to a lesson is a reviewable
diff of this file; the ``.ipynb`` files are generated from it, without
outputs.  Every notebook starts with the same setup cell (``SETUP``): your
``exercise.py`` is what it imports and plots, ``KIT_GRADE=reference`` makes it
the kit's reference instead, and ``KIT_FAST=1`` (the tests) makes every
computation small and replaces the sliders by one static plot.  The lessons'
texts are the ``LESSONS`` dictionary below, one string per lesson, in order.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import nbformat

HERE = Path(__file__).resolve().parent

SETUP = r"""# Setup (run me first): plots, sliders, exercise.py reloaded at each run
%load_ext autoreload
%autoreload 2
import os

import matplotlib.pyplot as plt
import numpy as np

from kit import equations as eq

# KIT_FAST=1 (the tests' mode): small sizes and one static plot per slider.
FAST = os.environ.get("KIT_FAST") == "1"
try:
    import ipywidgets as widgets
except ImportError:  # no widgets: static plots only
    widgets = None


def sliders(plot, **ranges):
    # Draw plot(**values) with one slider per (min, max, step, value) range;
    # once, at the given values, when there are no widgets or in fast mode.
    if widgets is None or FAST:
        plot(**{name: r[3] for name, r in ranges.items()})
        return
    widgets.interact(
        plot,
        **{
            name: widgets.FloatSlider(
                min=a, max=b, step=s, value=v, continuous_update=False
            )
            for name, (a, b, s, v) in ranges.items()
        },
    )


print("grading mode:", os.environ.get("KIT_GRADE") or "your exercise.py")
"""


def cells_of(text: str) -> list:
    """The notebook cells of a lesson written as ``%% md`` / ``%% code`` blocks."""
    cells, kind, lines = [], None, []

    def flush():
        body = "\n".join(lines).strip("\n")
        if kind == "md":
            cells.append(nbformat.v4.new_markdown_cell(body))
        elif kind == "code":
            cells.append(nbformat.v4.new_code_cell(body))

    for line in text.splitlines():
        if line.startswith("%% "):
            flush()
            kind, lines = line[3:].strip(), []
            if kind not in ("md", "code"):
                raise ValueError(f"unknown cell kind {kind!r}")
        else:
            lines.append(line)
    flush()
    return cells


def notebook(text: str) -> nbformat.NotebookNode:
    """A lesson's notebook: its title cell, the setup cell, then its cells."""
    cells = cells_of(text)
    nb = nbformat.v4.new_notebook()
    nb.cells = cells[:1] + [nbformat.v4.new_code_cell(SETUP.strip())] + cells[1:]
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"cell-{i:02d}"  # stable ids: rebuilding changes nothing
    nb.metadata = {
        "kernelspec": {
            "display_name": "Python 3",
            "language": "python",
            "name": "python3",
        },
        "language_info": {"name": "python"},
    }
    return nb


LESSONS: dict[str, str] = {}

# --- 00 ------------------------------------------------------------------------------

LESSONS["00_kit_and_paper"] = r"""
%% md
# Lesson 00 - The kit and the paper

This course rebuilds, piece by piece, one robotics paper: N. Achour, R. Toumi and
N. K. M'sirdi, *Building environment maps using neural networks*. A small robot
carries **one ultrasonic sensor** (a 40 kHz emitter and a separate receiver) on a
rod turned by **two stepper motors**: M2 pans it right, ahead and left (0°, 90°,
180°), M1 tilts it. From each position the robot reads three **cones** of range
data, each twice, and turns every reading into **probability profiles** (where the
beam says "empty", where it says "occupied") projected on a **grid of cells**.
The cells are fused with a **Bayes rule** and a **hysteresis comparator**; one
small neural net, **NN1**, decides where the robot goes next, another, **NN2**,
sorts every cell into six classes for the final map.

How each lesson works:

1. Read the notebook and run it from the top (the first code cell is the setup).
2. Open `exercise.py` in the same folder and replace each `raise NotImplementedError`
   with your code. The notebook imports *your* functions: its plots are your work.
3. Check yourself with `kit check NN` in a terminal (or `pytest lessons/NN_topic`):
   every test, its points, a hint for each failure, and your score.

| lesson | concept | paper |
|---|---|---|
| 00 | the kit and the paper, the two scales of a cell | sec. 1-2, 5-2, 7 |
| 01 | time of flight and the counter | eqs. (1)-(3) |
| 02 | the sonar beam | eqs. (4)-(9), Fig 4 |
| 03 | the world: rooms, rays, specular surfaces | sec. 3-3, 8 |
| 04 | the Bayesian update | eq. (13) |
| 05 | the hysteresis comparator | Fig 12 |
| 06 | back-propagation and NN2 | eqs. (10)-(12), Table 3 |
| 07 | NN1 and navigation | Table 1, sec. 5-1 |
| 08 | the rig in SimPy | sec. 3 |
| 09 | building the map | sec. 8 |
%% code
from exercise import certainty  # your function (the kit's with KIT_GRADE=reference)
%% md
## The room the robot maps

The paper's two runs map rooms of 75 × 45 cells, 0.65 ft (0.19812 m) on a side. The
kit describes them in scenario files; here is the divided room, drawn by the kit's
world model (lesson 03 builds it).
%% code
from pathlib import Path

from kit import scenario

scenarios = Path("..").resolve().parent / "scenarios"
room = scenario.load(scenarios / "divided_room.yaml")
fig, ax = plt.subplots(figsize=(7, 4.5))
room.world.draw(ax)
for s in room.robot.scans:
    ax.plot(*s.start, "k^", ms=9)
ax.set_aspect("equal")
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
ax.set_title(f"{room.name}: {room.grid.cols} x {room.grid.rows} cells "
             f"of {room.grid.cell:.5f} m; the robot starts at the triangle")
plt.show()
%% md
## Two scales for one cell

A cell holds an **occupancy probability** $p \in [0, 1]$: before any measurement
every cell is at $p = 0.5$ (sec. 7), and the Bayes rule of lesson 04 moves it. The
paper *shows* cells on another scale, a **certainty value** in $[-1, 1]$, with the
conventions of sec. 5-2: $[-1, 0[$ empty, $0$ unknown, $]0, 1]$ occupied. The kit
links the two by

$$v = 2p - 1 .$$

> **Paper note (two scales).** The paper uses both scales without saying how they
> meet: cells "initialised to 0.5" (sec. 7) and "a value in the range [-1, 1]"
> (sec. 7), NN2's inputs in $[-1, 1]$ (sec. 5-2). The kit's reading is that they are
> the same thing, $v = 2p - 1$, so that $p = 0.5$ is exactly "unknown".

**Exercise 0.1** - implement `certainty(p)` in `exercise.py`. Then run the cell below:
it plots *your* $v$ against $p$, with the six classes NN2 will learn (lesson 06).
%% code
p = np.linspace(0, 1, 201)
v = certainty(p)
fig, ax = plt.subplots(figsize=(6, 3.5))
bands = [(-1, -0.6, "highly empty"), (-0.6, -0.3, "fairly empty"),
         (-0.3, 0, "weakly empty"), (0, 0.3, "weakly occupied"),
         (0.3, 0.6, "fairly occupied"), (0.6, 1, "highly occupied")]
colours = plt.cm.RdBu_r(np.linspace(0.1, 0.9, 6))
for (lo, hi, name), c in zip(bands, colours):
    ax.axhspan(lo, hi, color=c, alpha=0.35, lw=0)
    ax.text(0.02, (lo + hi) / 2, name, va="center", fontsize=8)
ax.plot(p, v, "k", lw=2, label="your certainty(p)")
ax.axvline(0.5, ls=":", c="grey")
ax.set_xlabel("occupancy probability p")
ax.set_ylabel("certainty value v")
ax.legend(loc="lower right")
plt.show()
%% md
Check yourself: `kit check 00` in a terminal. The next lesson starts where the paper
starts, with the time the sound takes to come back.
"""

# --- 01 ------------------------------------------------------------------------------

LESSONS["01_time_of_flight"] = r"""
%% md
# Lesson 01 - Time of flight and the counter

The range finder measures **time**: the PC fires the emitter, a counter starts, and
the first echo stops it. Sound travels to the obstacle and back, so the range is half
the distance sound covers in that time (sec. 3-2):

$$T = \frac{2x}{c} \quad (1) \qquad TOF = T \cdot N \quad (2) \qquad
d = \frac{c \cdot TOF}{2} \quad (3)$$

The counter's clock period $T$ is chosen so that one count is $x = 1$ cm of range:
with $c = 343$ m/s (at 20 °C), $T = 58.3\ \mu s$. The emission-reception period is
100 ms and the burst lasts 1.5 ms; readings below $R_{min} \approx 9.45$ mm or above
$R_{max}$ (8 m, the amplifier's range) are rejected.

**Exercise 1.1** - implement the five functions of `exercise.py`:
`counter_period`, `time_of_flight`, `range_from_tof`, `counter_counts` and
`speed_of_sound`, then run the notebook from here.
%% code
from exercise import (
    counter_counts,
    counter_period,
    range_from_tof,
    speed_of_sound,
    time_of_flight,
)

T = counter_period(0.01, 343.0)
print(f"T = {T * 1e6:.2f} us per count")
for n in (1, 100, 250, 800):
    tof = time_of_flight(n, T)
    print(f"N = {n:4d}: TOF = {tof * 1e3:7.3f} ms, d = {range_from_tof(tof):.3f} m")
%% md
## The counter quantises the range

The counter counts whole periods, $N = \lfloor TOF / T \rfloor$, so every range reads
as a whole number of centimetres, rounded **down**. The staircase below is your
chain of eqs. (1)-(3): true range in, range read out.
%% code
r_true = np.linspace(0.0, 0.1, 2001)
c = 343.0
n = counter_counts(2 * r_true / c, T)
r_read = range_from_tof(time_of_flight(n, T), c)
fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.5))
a1.plot(r_true * 100, r_read * 100, drawstyle="steps-post")
a1.plot(r_true * 100, r_true * 100, ":", c="grey")
a1.axvline(0.945, c="r", ls="--", label="R_min = 9.45 mm")
a1.set_xlabel("true range (cm)")
a1.set_ylabel("range read (cm)")
a1.legend()
a2.hist((r_true - r_read) * 1000, bins=40)
a2.set_xlabel("true - read (mm)")
a2.set_title("quantisation error: within one count")
plt.show()
%% md
> **Paper note (R_min below one count).** The paper's $R_{min} \approx 9.45$ mm is
> *less* than one count (1 cm): the counter cannot tell 9.45 mm from 0. The kit
> keeps the paper's $R_{min}$ for the sonar model (lesson 02), where it is the start
> of the probably-empty region, and rejects readings of 0 counts.

> **Paper note (58.3 µs).** $T = 2x/c = 58.31\ \mu s$ holds only at $c = 343$ m/s.
> The kit computes $c$ from the air temperature (its extension), so $T$ changes with
> the temperature too.

## The speed of sound and the temperature

In dry air $c = 331.3\sqrt{1 + T_C / 273.15}$ m/s. A rig that assumes 343 m/s on a
cold morning reads every range wrong by the ratio of the two speeds. Move the
sliders: the temperature of the air, and the true range of the target.
%% code
def plot_temperature(temperature=5.0, r=4.0):
    temps = np.linspace(-10, 40, 101)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.5))
    a1.plot(temps, speed_of_sound(temps))
    a1.axhline(343.0, ls=":", c="grey", label="the paper's 343 m/s")
    a1.plot([temperature], [speed_of_sound(temperature)], "ro")
    a1.set_xlabel("air temperature (degC)")
    a1.set_ylabel("c (m/s)")
    a1.legend()
    c_true = speed_of_sound(temperature)
    tof = 2 * np.asarray(r) / c_true          # what the air does
    d_assumed = range_from_tof(tof, 343.0)     # what a rig assuming 343 m/s reads
    ranges = np.linspace(0.1, 8, 50)
    a2.plot(ranges, (range_from_tof(2 * ranges / c_true, 343.0) - ranges) * 100)
    a2.plot([r], [(d_assumed - r) * 100], "ro")
    a2.set_xlabel("true range (m)")
    a2.set_ylabel("error if c = 343 m/s is assumed (cm)")
    err = (d_assumed - r) * 100
    a2.set_title(f"{temperature:.0f} degC, {r:.1f} m: error {err:+.1f} cm")
    plt.show()


sliders(plot_temperature, temperature=(-10.0, 40.0, 1.0, 5.0), r=(0.5, 8.0, 0.5, 4.0))
%% md
## Why a 100 ms period?

The echo of the farthest target must come back before the next emission, or it
would be read as a near one. At 8 m, $TOF = 2 \cdot 8 / 343 = 46.6$ ms: well inside
the 100 ms emission-reception period.
%% code
tof_max = time_of_flight(counter_counts(2 * 8.0 / 343.0, T), T)
print(f"8 m: TOF = {tof_max * 1e3:.1f} ms, {counter_counts(2 * 8.0 / 343.0, T)} counts,"
      f" {100 * tof_max / 0.1:.0f} % of the 100 ms period")
%% md
Check yourself: `kit check 01`.
"""

# --- 02 ------------------------------------------------------------------------------

LESSONS["02_sonar_beam"] = r"""
%% md
# Lesson 02 - The sonar beam

An ultrasonic sensor sees a **cone**, not a ray. The echo says that *something* lies
at range $R$ *somewhere* across the beam, and that the space before it is probably
empty. The paper models a point $P$ of the cone by its distance $\delta$ to the
sensor and its angle $\theta$ to the acoustic axis, with $R$ the range measured,
$\varepsilon$ the mean sonar deviation error and $\omega$ the beam width (sec. 4).

**Probably empty** region, $\delta \in [R_{min}, R - \varepsilon]$,
$|\theta| \le \omega/2$:

$$P_E(x, y) = P_E(\delta)\,P_E(\theta) \quad (4) \qquad
P_E(\delta) = 1 - \left(\frac{\delta - R_{min}}{R - \varepsilon - R_{min}}\right)^2
\quad (5) \qquad P_E(\theta) = 1 - \left(\frac{2\theta}{\omega}\right)^2 \quad (6)$$

**Probably occupied** band on the beam front, $\delta \in [R - \varepsilon,
R + \varepsilon]$:

$$P_O(x, y) = P_O(\delta)\,P_O(\theta) \quad (7) \qquad
P_O(\delta) = 1 - \left(\frac{\delta - R}{\varepsilon}\right)^2 \quad (8) \qquad
P_O(\theta) = 1 - \left(\frac{2\theta}{\omega}\right)^2 \quad (9)$$

and each profile is 0 outside its interval. The product form comes from the paper's
claim that $\delta$ and $\theta$ are independent.

**Exercise 2.1** - implement `pe_delta`, `pe_theta`, `p_empty`, `po_delta`,
`po_theta` and `p_occupied` in `exercise.py`.
%% code
from exercise import p_empty, p_occupied, pe_delta, pe_theta, po_delta, po_theta

OMEGA = np.radians(30.0)   # the paper's beam width in the plane
EPS = 0.2                  # m, about one cell (see the paper note below)
RMIN = 0.00945             # m, sec. 3-2
%% md
## Fig 4: the two radial profiles

The paper's Fig 4 draws $P_E(\delta)$ falling from 1 at $R_{min}$ to 0 at
$R - \varepsilon$, and $P_O(\delta)$ peaking at $R$. Your functions, for one reading
at $R = 2$ m:
%% code
delta = np.linspace(0, 2.6, 1000)
R = 2.0
fig, ax = plt.subplots(figsize=(7, 3.5))
ax.plot(delta, pe_delta(delta, R, EPS, RMIN), label=r"$P_E(\delta)$, eq. (5)")
ax.plot(delta, po_delta(delta, R, EPS), label=r"$P_O(\delta)$, eq. (8)")
for x, name in ((RMIN, "$R_{min}$"), (R - EPS, r"$R-\varepsilon$"), (R, "$R$"),
                (R + EPS, r"$R+\varepsilon$")):
    ax.axvline(x, c="grey", ls=":")
    ax.text(x, 1.04, name, ha="center")
ax.set_xlabel(r"$\delta$ (m)")
ax.set_ylim(0, 1.12)
ax.legend()
plt.show()
%% md
> **Paper note (the beam width).** The paper gives three widths: a cone "with an
> aperture angle of 20°" (sec. 2), "an approximate total range of view of 20° to 25°"
> observed (sec. 3-3), and "ω of about 30°" for the two-dimensional projection used
> by the model (sec. 4). The kit models the profiles with ω = 30° and casts its
> simulated rays over 25° (lesson 03).

> **Paper note (ε).** The paper names ε, "the mean sonar deviation error", but gives
> no value. The kit uses 0.2 m, about one cell (0.198 m): the occupied band is then
> 2ε wide, two cells, so the arc always covers some cell centre.

## The cone on a grid

The grid only knows cells. A reading updates the cells whose centre gets some
evidence: the kit computes $\delta$ and $\theta$ of each cell centre and evaluates
eqs. (4) and (7) there. Move the sliders: beam width, ε, and range.
%% code
def plot_cone(omega_deg=30.0, eps=0.2, r=2.0):
    cell = 0.19812 / (2 if FAST else 4)  # finer than the paper's cells
    xs = np.arange(-1.5, 3.0, cell) + cell / 2
    ys = np.arange(-1.5, 1.5, cell) + cell / 2
    X, Y = np.meshgrid(xs, ys)
    d, t = np.hypot(X, Y), np.arctan2(Y, X)    # the beam points along +x
    om = np.radians(omega_deg)
    pe = p_empty(d, t, r, eps, RMIN, om)
    po = p_occupied(d, t, r, eps, om)
    fig, ax = plt.subplots(figsize=(7, 4))
    im = ax.pcolormesh(X, Y, po - pe, cmap="RdBu_r", vmin=-1, vmax=1, shading="nearest")
    fig.colorbar(im, label="$P_O - P_E$ (red: occupied, blue: empty)")
    ax.plot(0, 0, "k^", ms=10)
    ax.set_aspect("equal")
    ax.set_title(f"one reading at R = {r:.1f} m, omega = {omega_deg:.0f} deg, "
                 f"eps = {eps:.2f} m")
    plt.show()


sliders(plot_cone, omega_deg=(5.0, 60.0, 1.0, 30.0), eps=(0.02, 0.6, 0.02, 0.2),
        r=(0.5, 2.8, 0.1, 2.0))
%% md
## What the angle does

The angular profile is the same for both regions: the closer to the acoustic axis,
the more the reading tells ("increasing energy content towards the acoustic axis",
sec. 4). A wide beam smears one echo over many cells: the obstacle is *somewhere*
on the arc. That is why one reading cannot place a wall, and why the robot needs
many readings from many places.
%% code
theta = np.radians(np.linspace(-40, 40, 401))
fig, ax = plt.subplots(figsize=(7, 3))
for w in (15, 30, 45):
    ax.plot(np.degrees(theta), pe_theta(theta, np.radians(w)), label=f"omega = {w} deg")
ax.set_xlabel(r"$\theta$ (deg)")
ax.set_ylabel(r"$P_E(\theta) = P_O(\theta)$")
ax.legend()
plt.show()
%% md
Check yourself: `kit check 02`.
"""


def build(names: list[str] | None = None, check: bool = False) -> list[Path]:
    """Write (or, with ``check``, compare) the notebooks; return those that differ."""
    stale = []
    for name, text in LESSONS.items():
        if names and name not in names:
            continue
        path = HERE / name / "lesson.ipynb"
        nb = notebook(text)
        new = nbformat.writes(nb) + "\n"
        old = path.read_text(encoding="utf-8") if path.is_file() else None
        if new != old:
            stale.append(path)
            if not check:
                path.write_text(new, encoding="utf-8")
    return stale


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("lessons", nargs="*", help="lesson folders (default: all)")
    parser.add_argument(
        "--check",
        action="store_true",
        help="only say whether the notebooks are up to date",
    )
    args = parser.parse_args(argv)
    stale = build(args.lessons, check=args.check)
    for path in stale:
        print(
            ("out of date: " if args.check else "wrote ") + str(path.relative_to(HERE))
        )
    return 1 if (args.check and stale) else 0


if __name__ == "__main__":
    sys.exit(main())
