"""``kit run SCENARIO``: simulate the whole rig in a room and write the map.

The run (:func:`kit.sim.run`) simulates the paper's rig scan after scan, then
``kit run`` writes into ``--out`` (default ``runs/<scenario file stem>/``) the
files of :data:`kit.report.OUTPUTS`: first into a temporary folder inside
``--out``, then each moved into place, so the previous outputs stay whole until
the new ones are complete.  A run holds an exclusive lock on the folder
(``.kit-run.lock``, with its PID): a second run into it is refused, or waits
with ``--wait``.  While it runs, a marker file ``.kit-run-in-progress`` sits in
the folder; a run killed half-way leaves it there, and the next run says so.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from kit.cli import add_folder_option, add_seed_option
from kit.errors import KitError
from kit.options import bounded

#: The marker file present while a run writes into its folder.
MARKER = ".kit-run-in-progress"
#: The lock file of a run's folder (holds the running process's PID).
LOCK = ".kit-run.lock"


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "run",
        help="simulate the rig in a scenario's room and write the map and figures",
        description=(
            "Simulate the paper's rig (SimPy: ping clock, echoes, pan and tilt "
            "steppers, robot base, NN1 navigation) in the room of SCENARIO, scan "
            "after scan, then write map.npz, trajectory.csv, events.csv, "
            "metrics.json, matrix.txt and the figures map2d.png, map3d.png, "
            "truth.png, timeline.png, hysteresis.png into DIR; a run of several "
            "scans also writes map2d_scanN.png and matrix_scanN.txt after each "
            "scan N but the last (the paper's (f))."
        ),
    )
    p.add_argument(
        "scenario",
        type=Path,
        metavar="SCENARIO",
        help=(
            "a scenario file; a world named by a dotted path (world: pkg.mod:Class) "
            "is imported, which runs that module's code"
        ),
    )
    add_folder_option(p, "--out", "output folder (default: runs/<scenario file stem>/)")
    add_seed_option(
        p, "seed of the run's random draws (default: the scenario's seed)", metavar="N"
    )
    p.add_argument(
        "--realtime",
        type=bounded(1e-6, 1e6),
        default=None,
        metavar="F",
        help=(
            "pace the simulation with the wall clock: F wall seconds per simulated "
            "second (1 = real time, 0.1 = ten times faster)"
        ),
    )
    p.add_argument(
        "--quiet", action="store_true", help="no progress bar and no summary table"
    )
    p.add_argument(
        "--wait",
        action="store_true",
        help="if another kit run writes into DIR, wait for it (default: refuse)",
    )
    p.add_argument(
        "--animate",
        action="store_true",
        help=(
            "also write run.gif (run.mp4 too when ffmpeg is present): the map "
            "filling in, the robot, its cones and NN1's decisions (kit.animation)"
        ),
    )
    from kit.cli.rig import add_run_arguments  # --rig PORT_OR_URL and its options

    add_run_arguments(p)
    p.set_defaults(func=main)


def _lock(out: Path, wait: bool):
    """Take the folder's lock (an exclusive ``flock`` on :data:`LOCK`, held
    until the process ends); a second run is refused with the holder's PID, or
    waits for it with ``wait``.  Returns the open lock file and a warning about
    an earlier run killed half-way (or None)."""
    import fcntl

    try:
        out.mkdir(parents=True, exist_ok=True)
        lock = open(out / LOCK, "a+", encoding="utf-8")  # noqa: SIM115 - held
    except OSError as err:
        raise KitError(f"{out}: cannot write the run's files there ({err})") from None
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
    except BlockingIOError:
        lock.seek(0)
        holder = lock.read(20).strip() or "?"
        lock.close()
        raise KitError(
            f"{out}: another kit run (pid {holder}) is writing there; wait for it "
            "(kit run --wait), or give another --out"
        ) from None
    lock.seek(0)
    lock.truncate()
    lock.write(f"{os.getpid()}\n")
    lock.flush()
    warning = None
    marker = out / MARKER
    try:
        if marker.exists():
            info = json.loads(marker.read_text(encoding="utf-8")[:1000])
            since = f" (started {info.get('started', '?')}, pid {info.get('pid')})"
            warning = (
                f"{out}: the previous run into this folder did not finish{since}; "
                "its files are kept until this run's are complete"
            )
    except (OSError, ValueError, AttributeError):
        warning = f"{out}: the previous run into this folder did not finish"
    try:
        for stale in out.glob(".*.tmp"):  # left by a run killed half-way
            if stale.is_dir():
                shutil.rmtree(stale, ignore_errors=True)
            else:
                stale.unlink(missing_ok=True)
        started = time.strftime("%Y-%m-%d %H:%M:%S")
        marker.write_text(json.dumps({"pid": os.getpid(), "started": started}))
    except OSError as err:
        raise KitError(f"{out}: cannot write the run's files there ({err})") from None
    return lock, warning


def _publish(result, out: Path, animate: bool = False) -> dict:
    """Write every output into a temporary folder inside ``out``, then move
    each into place: the previous outputs stay whole until the new are.
    ``animate`` adds the run's animation (:func:`kit.animation.write`)."""
    from kit import report

    stage = Path(tempfile.mkdtemp(prefix=".kit-run-", suffix=".tmp", dir=out))
    try:
        paths = report.write_outputs(result, stage)
        if animate:
            from kit import animation

            paths.update({f.name: f for f in animation.write(result, stage)})
        for name, path in paths.items():
            os.replace(path, out / name)
            paths[name] = out / name
        for pattern in report.SCAN_OUTPUTS:  # an earlier run's scans, however many
            for old in out.glob(pattern.format("[0-9]*")):
                if old.name not in paths:
                    old.unlink(missing_ok=True)
    except OSError as err:
        raise KitError(f"{out}: cannot write the run's files there ({err})") from err
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return paths


class _Progress:
    """A tqdm bar over the scans: scan k of n, simulated time, readings."""

    def __init__(self, n_scans: int, enabled: bool):
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(
                total=n_scans,
                unit="scan",
                file=sys.stderr,
                dynamic_ncols=True,
                mininterval=0.2,
                bar_format=(
                    "{desc} {bar} {n_fmt}/{total_fmt} scans [{elapsed}]{postfix}"
                ),
            )

    def __call__(self, info: dict) -> None:
        if self.bar is None:
            return
        k, n = info["scan"], info["scans"]
        self.bar.set_description_str(f"scan {k} of {n}", refresh=False)
        line = f"t = {info['sim_time_s']:.0f} s simulated, {info['readings']} readings"
        if "garbled" in info:  # a serial rig: its damaged and lost lines, live
            line += f", {info['garbled']} garbled, {info['lost']} lost lines"
        self.bar.set_postfix_str(line, refresh=False)
        if info["scan_done"]:
            self.bar.update(1)
        else:
            self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _summary(result, paths: dict, out: Path) -> str:
    from kit.scenario.values import text

    m = result.metrics
    rows = [
        ("scenario", text(f"{result.scenario.name} ({result.scenario.path})")),
        ("seed", m["seed"]),
        ("scans", f"{m['scans']} ({', '.join(m['scan_ends'])})"),
    ]
    for key in (
        "coverage",
        "occupied_precision",
        "occupied_recall",
        "occupied_f1",
        "strict_occupied_f1",
        "free_accuracy",
        "murphy_score",
        "cross_entropy",
    ):
        if key in m:
            v = m[key]
            rows.append((key, f"{v:.3f}" if isinstance(v, float) else v))
    if len(m.get("scan_coverage", [])) > 1:
        rows.append(
            ("coverage per scan", ", ".join(f"{c:.3f}" for c in m["scan_coverage"]))
        )
    rows += [
        ("readings", m["readings"]),
        ("events", m["events"]),
        ("simulated time", f"{m['sim_time_s']:.1f} s"),
        ("wall time", f"{m['wall_time_s']:.2f} s"),
        ("realtime factor", f"{m['realtime_factor']:.0f}x"),
        ("safety overrides", m["safety_overrides"]),
        ("collisions", m["collisions"]),
        ("state flips", f"{m.get('state_flips')} in {m.get('cells_flipped')} cells"),
    ]
    n = m.get("nn1") or {}
    if n.get("decisions"):
        rows.append(
            (
                "NN1 vs the truth",
                f"accuracy {n['accuracy']:.3f} (rule 'any input > 0': "
                f"{n['baseline_accuracy']:.3f}), {n['decisions']} decisions, "
                f"{n['distinct_inputs']} distinct inputs",
            )
        )
    if "rig" in m:  # a serial rig (kit.cli.rig.run_rig)
        rig = m["rig"]
        rows += [
            ("rig", f"{rig['model']} {rig['firmware']} on {rig['port']}"),
            ("garbled lines", rig["garbled"]),
            ("lost replies", rig["lost"]),
            ("commands resent", rig["resent"]),
            ("session log", m["session"]),
        ]
    rows += [
        ("files in", f"{out}/"),
        ("", "  ".join(paths)),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k:<{width}}  {v}" for k, v in rows)


def main(args: argparse.Namespace) -> int:
    from kit import scenario, sim

    sc = scenario.load(args.scenario)
    out = args.out if args.out is not None else Path("runs") / Path(args.scenario).stem
    if args.realtime is not None and not args.realtime > 0:
        raise KitError(f"--realtime: must be > 0, got {args.realtime}")
    lock, warning = _lock(out, args.wait)
    if warning:
        print(f"kit run: {warning}", file=sys.stderr)
    show = not args.quiet and sys.stderr.isatty()
    progress = _Progress(len(sc.robot.scans), show)
    t0 = time.perf_counter()
    try:
        if args.rig is not None:  # the serial rig (kit.cli.rig, hardware/)
            from kit.cli.rig import run_on_rig

            result = run_on_rig(sc, args, out, progress)
        else:
            result = sim.run(
                sc, seed=args.seed, realtime=args.realtime, progress=progress
            )
    finally:
        progress.close()
    paths = _publish(result, out, animate=args.animate)
    wall = time.perf_counter() - t0
    (out / MARKER).unlink(missing_ok=True)
    lock.close()
    if not args.quiet:
        print(f"kit run: done in {wall:.1f} s wall (figures included)")
        print(_summary(result, paths, out))
    return 0
