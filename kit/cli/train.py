"""``kit train nn1|nn2``: train one of the paper's networks and save it.

NN1 is trained with the weight-elimination penalty from 12 hidden neurones,
pruned and retrained (:func:`kit.nets.train_nn1`); NN2 is trained on its six
classes (:func:`kit.nets.train_nn2`).  The command prints a progress line per
block of epochs, then the final architecture, the accuracies and why training
stopped; it saves the weights (``.npz``) and a PNG of the learning curve next
to them.  The same seed gives the same weights, bit for bit; the networks
shipped in ``kit/data/`` are ``kit train nn1 --out kit/data/nn1.npz`` and
``kit train nn2 --out kit/data/nn2.npz`` with the default seed.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from kit.cli import add_seed_option
from kit.errors import KitError


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "train",
        help="train NN1 or NN2 and save the weights and the learning curve",
        description=(
            "Train NN1 (from 12 hidden neurones with the weight-elimination penalty, "
            "then pruned and retrained) or NN2 (1-9-6 on its six classes). Prints a "
            "progress line per block of epochs, the final architecture, accuracies "
            "and stop reason; writes the weights (.npz) and a PNG of the learning "
            "curve beside them. The same seed gives the same weights; the shipped "
            "networks are 'kit train nn1 --out kit/data/nn1.npz' and "
            "'kit train nn2 --out kit/data/nn2.npz'."
        ),
    )
    p.add_argument("net", choices=("nn1", "nn2"), help="which network to train")
    add_seed_option(p, "random seed (default 0, as shipped)", default=0)
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="weights file to write (default NET.npz here); the PNG goes beside it",
    )
    p.add_argument(
        "--every",
        type=int,
        default=100,
        metavar="N",
        help="print a progress line every N epochs (default 100)",
    )
    p.set_defaults(func=run)


def plot_curve(net: Any, report: Any, path: Path) -> Path:
    """Save the learning curve (E_G per epoch, log scale) as a PNG."""
    # The Agg canvas, without pyplot: no window, no change of anyone's backend.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 3.5), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.semilogy(range(1, len(net.loss_curve_) + 1), net.loss_curve_, lw=1)
    ax.axhline(net.eg0, color="grey", ls="--", lw=0.8, label=f"EG0 = {net.eg0:g}")
    i, h, o = report.architecture
    ax.set(
        xlabel="epoch",
        ylabel="global error $E_G$",
        title=f"{report.name} {i}-{h}-{o}, seed {report.seed}: {report.stop_reason}",
    )
    ax.title.set_fontsize(9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    try:
        fig.savefig(path, metadata={"Software": None})
    except OSError as err:
        raise KitError(f"{path}: cannot write the figure ({err.strerror})") from None
    return path


def run(args: argparse.Namespace) -> int:
    from kit import nets

    if args.every < 1:
        raise KitError(f"--every must be >= 1, got {args.every}")
    out = args.out if args.out is not None else Path(f"{args.net}.npz")
    if out.suffix != ".npz":
        raise KitError(f"--out {out}: the weights file must end in .npz")
    if not out.parent.is_dir():
        raise KitError(f"--out {out}: no folder {out.parent}")
    train = nets.train_nn1 if args.net == "nn1" else nets.train_nn2
    print(f"training {args.net.upper()} (seed {args.seed})", flush=True)
    net, report = train(seed=args.seed, verbose=args.every)
    for line in report.lines():
        print(line)
    net.save(out)
    png = plot_curve(net, report, out.with_suffix(".png"))
    print(f"wrote {out} and {png}")
    return 0
