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
# # Lesson 07 - NN1 and navigation
#
# The robot explores without a plan: "from a starting position, it moves straight
# forward until its sensory system returns an echo from an obstacle. When the robot
# attains a fixed safety distance ... it turns 90° to the left and moves on. The robot
# can move along three directions, that is ahead, right and left" (sec. 5). The
# decision is NN1's.
#
# **NN1's inputs** are probabilities, not raw ranges. The paper started from the 70
# cells inside a cone and found that "with only four data situated in the cone arc, we
# can declare that a region is occupied or empty" (Fig 8): 12 inputs, four on the arc
# of each of the ahead, left and right cones, 0 "if there is no reflected echo (the way
# is free)".
#
# > **Paper note (what NN1 reads).** The paper speaks of "the twelve probability values
# > emanating from the ahead, right and left sensor cones" and of "the cells contents"
# > without saying whether they are the cone's own values or the map's after fusion. The
# > kit offers both (`robot.nn1_inputs`, `kit.controller.nn1_inputs`): `map`, the arc
# > cells' fused certainty max(v, 0) after this position's readings (the paper's
# > reading); `pings` (the default), each ping's own $P_O$ (eq. 7) on the four cells of
# > its arc, $P_O(\theta)$ at the sector's middle times $P_O(\delta)$ at the cell's
# > centre, averaged over the pings; `cone`, the cone's $P_O$ at the middle of four
# > sectors times the agreement of its pings (eq. 8 at each ping's range); `constant`,
# > $P_O$ on the arc alone. All are zero when no echo lies within the safety distance
# > (`pings` asks it of each ping, the others of the averaged range).
# > Measured against the world's truth, `pings` is the most accurate: a wall at exactly
# > the safety distance that one ping of two reads within it is heard, where the
# > averaged range can fall just beyond; the map's cells fail beside walls the ahead
# > cones wrongly emptied (lesson 09), where the side echo comes from half a metre away
# > but the map reads 0.
#
# **Its outputs** say which ways are obstructed. It was trained on the eight patterns
# of Table 1 and pruned from 12 hidden neurones by weight elimination (ref. [18]).
#
# **Exercise 7.1** - implement `sigmoid`, `table1`, `choose_direction` and
# `weight_elimination` in `exercise.py`.

# %%
# Setup (run me first): plots, sliders, exercise.py reloaded at each run
# %load_ext autoreload
# %autoreload 2
import matplotlib.pyplot as plt
import numpy as np

from kit.lessons import FAST, setup, sliders, student_or_reference

setup()

# %%
import itertools

from exercise import choose_direction, sigmoid, table1, weight_elimination

from kit import nets

choose_direction, sigmoid, table1, weight_elimination = student_or_reference(
    choose_direction, sigmoid, table1, weight_elimination
)

# %% [markdown]
# ## Table 1
#
# > **Paper note (Table 1's targets).** The text calls the desired output "a binary
# > vector O with a single non-zero component", but Table 1 lists all eight
# > combinations of (ahead, left, right) inputs in $\{0, P\}$ with outputs that mark
# > *which ways are obstructed* - several at once. The kit reads Table 1: the outputs
# > are the three obstructed flags.
#
# Your `table1(1)`: each row a pattern, the 12 inputs then the 3 targets.

# %%
X, Y = table1(1, rng=0)
fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.2), width_ratios=[4, 1])
a1.imshow(X, cmap="Reds", vmin=0, vmax=1)
a1.set_xticks([1.5, 5.5, 9.5], ["ahead", "left", "right"])
a1.set_ylabel("pattern")
a1.set_title("inputs: four arc cells per cone")
a2.imshow(Y, cmap="Greys", vmin=0, vmax=1)
a2.set_xticks([0, 1, 2], ["A", "L", "R"])
a2.set_title("obstructed")
plt.show()

# %% [markdown]
# ## Which way to go (Tables 2 and 3)
#
# Where two ways are free the paper favours one (Table 3's bold arrows): ahead first,
# then left, then right.
#
# > **Paper note (scenario 8).** With all three ways obstructed, "a special case which
# > is not treated in the present paper". The kit turns back, and marks that as its
# > own extension.

# %%
print(" A  L  R   ->")
for combo in itertools.product([0, 1], repeat=3):
    print(f" {combo[0]}  {combo[1]}  {combo[2]}   {choose_direction(np.array(combo))}")


# %% [markdown]
# ## Pruning: the weight-elimination penalty
#
# Training adds $\alpha\,C(w)$ to the error, with
# $C(w) = \sum \frac{(w/w_0)^2}{1 + (w/w_0)^2}$: a weight much smaller than $w_0$ costs
# about $(w/w_0)^2$ and is driven to 0; a large one costs about 1, whatever its size,
# and is kept. After training, weights below a threshold are cut, and hidden neurones
# left without weights removed. Move $w_0$: your penalty and its gradient.


# %%
def plot_penalty(w0=1.0):
    w = np.linspace(-4, 4, 401)
    per_weight = np.array([weight_elimination(np.array([wi]), w0)[0] for wi in w])
    _, grad = weight_elimination(w, w0)
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(w, per_weight, label="C for one weight")
    ax.plot(w, grad, "--", label="dC/dw")
    ax.axvspan(-w0, w0, color="grey", alpha=0.15, label="|w| < w0: driven to 0")
    ax.set_xlabel("w")
    ax.legend()
    plt.show()


sliders(plot_penalty, w0=(0.2, 3.0, 0.1, 1.0))

# %% [markdown]
# ## Training and pruning NN1 on your Table 1
#
# `kit.nets.NN1` is the network (12 inputs, logistic neurones, $\eta = K/I$,
# $\lambda = 0.8$); here it learns from *your* Table 1: first with the penalty, then
# pruned, then retrained (briefly in fast mode).

# %%
r = nets.NN1_RECIPE
X, Y = table1(4 if FAST else r["n_draws"], rng=1, p_low=r["p_low"])
epochs = 30 if FAST else r["max_epochs"]
net = nets.NN1(
    r["n_hidden"],
    alpha=r["alpha"],
    w0=r["w0"],
    eg0=r["eg0"],
    max_epochs=epochs,
    random_state=0,
).fit(X, Y)
print(
    f"penalised: {net.architecture}, {net.n_weights} weights, "
    f"{net.n_iter_} epochs, accuracy {net.score(X, Y):.0%}"
)
net.prune(r["threshold"])
print(f"pruned:    {net.architecture}, {net.n_weights} weights")
net.set_params(alpha=0.0, warm_start=True).fit(X, Y)
print(
    f"retrained: accuracy {net.score(X, Y):.0%}; "
    f"eta_H = {net.eta_hidden_:.3f}, eta_O = {net.eta_output_:.3f}"
)
shipped = nets.load_nn1()
print(f"the kit's shipped NN1 (kit train nn1): {shipped.architecture}")

# %% [markdown]
# ## A trajectory
#
# The whole loop, simulated (lesson 08 opens it up): at each position the robot reads
# its three cones, puts them on the map, gives NN1 the cones' 12 arc values and moves
# one step the way `choose_direction` says. The tiny room of the kit, one scan:

# %%
from kit import scenario, sim
from kit.grading import scenarios_dir

tiny = scenario.load(scenarios_dir() / "tiny_room.yaml")
result = sim.run(tiny)
traj = result.trajectory
fig, ax = plt.subplots(figsize=(6, 4.5))
tiny.world.draw(ax, legend=False)
ax.plot(traj[:, 1], traj[:, 2], "k-", lw=1)
ax.quiver(
    traj[:, 1],
    traj[:, 2],
    np.cos(traj[:, 3]),
    np.sin(traj[:, 3]),
    np.arange(len(traj)),
    scale=25,
    width=0.006,
    cmap="viridis",
)
ax.set_aspect("equal")
ax.set_title(f"{len(traj)} positions, {len(result.readings)} readings")
plt.show()

# %% [markdown]
# ## NN1 against the truth
#
# At every decision the world knows whether each way is obstructed within the safety
# distance (`kit.metrics.obstructed`: rays across the sensor's fan, no noise). The run's
# `metrics["nn1"]` scores NN1's three answers and the rule "any input > 0" on the same
# inputs. Where do they disagree, and who is right? NN1 calls an arc "free" only when
# its values are faint (below about 0.03): with the `pings` or `cone` reading that
# never happens, so NN1 and the rule agree everywhere; their misses are walls the
# sonar does not hear (a surface tilted beyond its critical angle, a table below the
# beam), which no network fed by the echo can see. With the `map` reading NN1 and the
# rule both say "free" beside walls the map has emptied: compare the readings.

# %%
from dataclasses import replace

for reading in ("pings", "cone", "map"):
    run = sim.run(replace(tiny, robot=replace(tiny.robot, nn1_inputs=reading)))
    n = run.metrics["nn1"]
    print(
        f"{reading:5s}: NN1 {n['accuracy']:.3f}, rule {n['baseline_accuracy']:.3f}, "
        f"{n['disagreements']} disagreements ({n['nn1_right']} with NN1 right), "
        f"{n['distinct_inputs']} distinct inputs, truth/answer {n['confusion']}"
    )

# %% [markdown]
# Check yourself: `kit check 07`.
