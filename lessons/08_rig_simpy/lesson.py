# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     notebook_metadata_filter: kernelspec,-jupytext.text_representation
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Lesson 08 - The rig in SimPy
#
# The paper's rig is a handful of things happening in time: the PC fires the emitter
# every 100 ms, the burst lasts 1.5 ms, the counter ticks every 58.3 µs until the echo,
# the stepper motors turn the sensor a step at a time, the base drives and turns. The
# kit simulates it as a **discrete-event** model with SimPy: each piece is a
# *process*, a plain Python generator that `yield`s the time it waits; SimPy runs them
# in the order of their events.
#
# Time is `env.now`, in **integer microseconds**: a float clock adding 0.1 s a million
# times drifts; integers never do.
#
# **Exercise 8.1** - implement `ticks` and `cone_inputs` in `exercise.py`.

# %%
# Setup (run me first): plots, sliders, exercise.py reloaded at each run
# %load_ext autoreload
# %autoreload 2
import matplotlib.pyplot as plt
import numpy as np

from kit.lessons import setup, show, sliders, student_or_reference

setup()

# %%
import simpy
from exercise import cone_inputs, ticks

from kit.sensor import Sensor

cone_inputs, ticks = student_or_reference(cone_inputs, ticks)

print(
    f"0.1 s = {ticks(0.1)} ticks; float drift after 10**6 periods: "
    f"{sum([0.1] * 10**6) - 10**5:.2e} s"
)

# %% [markdown]
# ## A process of your own
#
# A ping clock and its echo, in a dozen lines: every period, emit; the echo of a
# wall at range $d$ comes back one time of flight later (eq. 3 turned round,
# $TOF = 2d/c$). `env.process` starts a generator; `yield env.timeout(dt)` waits.

# %%
sensor = Sensor()
log = []


def echo(env, d):
    yield env.timeout(ticks(sensor.burst))
    log.append((env.now, "end of burst"))
    yield env.timeout(ticks(2 * d / sensor.c) - ticks(sensor.burst))
    log.append((env.now, f"echo, N = {sensor.counts(d)}"))


def ping_clock(env, ranges):
    for d in ranges:
        log.append((env.now, "emit"))
        env.process(echo(env, d))
        yield env.timeout(ticks(sensor.period))


env = simpy.Environment()
env.process(ping_clock(env, [2.0, 4.5, 7.9]))
env.run()
for t, what in log:
    print(f"{t / 1e3:9.3f} ms  {what}")

# %% [markdown]
# ## The paper's timings
#
# | what | value | where |
# |---|---|---|
# | emission-reception period | 100 ms | sec. 3-2 |
# | burst | 1.5 ms | sec. 3-2 |
# | counter period | 58.3 µs (1 cm) | eq. (1) |
# | pan and tilt | stepper motors M2 and M1 | sec. 3 |
# | readings per cone | 2, averaged | sec. 3-3 |
#
# > **Paper note (the pan angles).** Readings are kept "when the angle between the
# > acoustic axis and the horizontal is 0°, 90° and +180° of the motor M2" (sec. 3-3).
# > The kit reads M2 at 0°, 90°, 180° as right, ahead and left of the robot, so a
# > beam's world bearing is heading + pan - 90°; M1 tilts. Each cone is read twice
# > and the two ranges averaged.
#
# > **Paper note (the steppers' speed).** The paper gives no step angle or rate; the
# > kit's scenario files use 1.8° steps (a 200-step motor) at 200 steps/s, so a 90°
# > pan takes 50 steps, 0.25 s.
#
# ## The event timeline of one position
#
# `kit.sim.run` plays the whole rig: at each position three cones (right, ahead, left:
# pan 0°, 90°, 180°), each read twice, then NN1's move. Every event is logged; here is
# one position's scan on a time axis.

# %%
from kit import report, scenario, sim
from kit.grading import scenarios_dir

tiny = scenario.load(scenarios_dir() / "tiny_room.yaml")
result = sim.run(tiny)
position, i0, i1 = report.timeline_slice(result)
ev = result.events.arrays()
kinds = [sim.EVENT_KINDS[k] for k in ev["kind"][i0:i1]]
show(
    report.timeline(
        ev["t"][i0:i1],
        kinds,
        ev["a"][i0:i1],
        title=f"position {position}: scan, then move",
    )
)

# %%
names = result.events.names()
counts = {k: names.count(k) for k in sim.EVENT_KINDS if k in names}
print(
    f"simulated {result.metrics['sim_time_s']:.1f} s of the rig in "
    f"{result.metrics['wall_time_s']:.2f} s:",
    counts,
)

# %% [markdown]
# ## What NN1 sees
#
# At each position the controller hands NN1 four values on the arc of each cone.
# The simplest reading is the cone's own $P_O$ (eq. 7) at the middle of four sectors:
# your `cone_inputs`, four positive values or four zeros. Zeros mean "free": no echo,
# or an echo beyond the safety distance (3 cells here). The shipped rooms grade these
# values by where each arc cell lies in each ping's band, ping by ping
# (`robot.nn1_inputs: pings`, the default), or by how well the cone's pings agree
# (`cone`), or read the map's arc cells instead (`map`, the paper's "cells
# contents"); lesson 07
# compares the readings. Move the safety distance and see the inputs of the last
# position of the run appear and disappear.

# %%
grid = result.grid
last = result.readings[-6:]  # the last position: 3 cones x 2 pings


def plot_inputs(safety=0.6):
    fig, ax = plt.subplots(figsize=(6, 3))
    for k, name in enumerate(("right", "ahead", "left")):
        pings = [rd for rd in last if abs(rd.pan - k * np.pi / 2) < 1e-6]
        rs = [rd.range for rd in pings if rd.range is not None]
        r = float(np.mean(rs)) if rs else None
        rd = pings[0]
        inputs = cone_inputs(grid, rd.x, rd.y, rd.bearing, r, safety)
        ax.bar(
            np.arange(4) + 5 * k,
            inputs,
            label=f"{name}: r = " + ("none" if r is None else f"{r:.2f} m"),
        )
    ax.set_ylim(0, 1)
    ax.set_xticks([])
    ax.set_title(f"NN1's 12 inputs, safety distance {safety:.2f} m")
    ax.legend(fontsize=8)
    plt.show()


sliders(plot_inputs, safety=(0.1, 3.0, 0.1, 0.6))

# %% [markdown]
# ## Real time
#
# The same model can run against the wall clock (SimPy's `RealtimeEnvironment`), as
# the lab's serial rig does: `sim.make_env(realtime=f)` takes $f$ wall seconds per
# simulated second (1 is real time).

# %%
import time

env = sim.make_env(realtime=0.02)
log = []
env.process(ping_clock(env, [1.0] * 10))
t0 = time.perf_counter()
env.run()
print(
    f"10 pings, {env.now / 1e6:.1f} s simulated in "
    f"{time.perf_counter() - t0:.3f} s of wall time"
)

# %% [markdown]
# Check yourself: `kit check 08`.
