"""Train NN2 with the kit and with scikit-learn's MLPClassifier, side by side.

Same data (``kit.nets.nn2_training_set(50)`` of ``kit train nn2``'s seed 0),
same architecture (1-9-6, logistic hidden units), stochastic gradient descent
one pattern at a time with momentum 0.8 in a new random order each epoch.
The kit stops when E_G < EG0; scikit-learn has no such rule, so it runs the
same number of epochs as the kit needed (its own no-improvement stop
disabled).  What differs and cannot be matched: scikit-learn has one learning
rate for both layers (0.22 here, the paper's eta_H) and softmax outputs with a
log-loss, where the kit has eta_H = 0.22, eta_O = 0.33, logistic outputs and
the squared error of eq. (12).  Then the prediction calls the simulator makes:
NN1 on one robot position, NN2 on a whole 75 x 45 grid.

Run:  .venv/bin/python benchmarks/bench_nets.py
"""

from __future__ import annotations

import time
import warnings

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.neural_network import MLPClassifier

from kit import nets


def best_of(f, repeat, number):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(number):
            f()
        times.append((time.perf_counter() - t) / number)
    return min(times)


def main():
    rng = np.random.default_rng(0)
    v, c = nets.nn2_training_set(nets.NN2_RECIPE["n_per_class"], rng)
    vb, cb = nets.boundary_patterns()
    print(f"NN2 1-9-6 on {len(v)} patterns, stochastic mode, momentum 0.8")

    kit = nets.NN2(
        eg0=nets.NN2_RECIPE["eg0"],
        max_epochs=nets.NN2_RECIPE["max_epochs"],
        random_state=rng,
    )
    t = time.perf_counter()
    kit.fit(v, c)
    t_kit = time.perf_counter() - t
    epochs = kit.n_iter_

    sk = MLPClassifier(
        hidden_layer_sizes=(9,),
        activation="logistic",
        solver="sgd",
        batch_size=1,
        learning_rate="constant",
        learning_rate_init=0.22,
        momentum=0.8,
        nesterovs_momentum=False,
        alpha=0.0,
        shuffle=True,
        max_iter=epochs,
        tol=0.0,
        n_iter_no_change=epochs + 1,
        random_state=0,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        t = time.perf_counter()
        sk.fit(v[:, None], c)
        t_sk = time.perf_counter() - t

    rows = [
        ("kit.nets.NN2", t_kit, kit.n_iter_, kit.stop_reason_, kit),
        ("sklearn MLPClassifier", t_sk, sk.n_iter_, f"max_iter ({epochs}) reached", sk),
    ]
    print(f"{'':22s} {'seconds':>8s} {'epochs':>6s} {'ms/epoch':>8s}  "
          "agree>=0.02  boundary39  stop")  # fmt: skip
    for name, secs, n, stop, net in rows:
        print(
            f"{name:22s} {secs:8.2f} {n:6d} {1e3 * secs / n:8.2f}  "
            f"{100 * nets.nn2_agreement(net):9.2f} %  "
            f"{100 * np.mean(net.predict(vb[:, None]) == cb):7.1f} %  {stop}"
        )
    print(f"ratio sklearn / kit, seconds for the same epochs: {t_sk / t_kit:.1f}x")

    nn1, nn2 = nets.load_nn1(), nets.load_nn2()
    x1 = nets.table1(1, rng=0, p_low=0.1)[0][5:6]
    grid = np.random.default_rng(0).uniform(-1, 1, 75 * 45)
    t1 = best_of(lambda: nn1.predict(x1), 5, 2000)
    t2 = best_of(lambda: nn2.predict(grid), 5, 50)
    print(f"load_nn1().predict, 1 position (1, 12):    {1e6 * t1:8.1f} us")
    print(f"load_nn2().predict, a 75 x 45 grid (3375,): {1e6 * t2:8.1f} us")


if __name__ == "__main__":
    main()
