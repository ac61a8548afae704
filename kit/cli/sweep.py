"""``kit sweep FILE``: many runs over scenarios, settings and seeds, on Dask.

The sweep file (:mod:`kit.sweep.spec`) is checked whole first: a bad value is
one message naming its line, exit status 2, and nothing runs.  Then every run
not yet in ``DIR/results.csv`` goes to a Dask cluster (an embedded local one by
default, ``--scheduler tcp://host:8786`` for a real one); each row is written as
it arrives.  At the end: the summary table with the best setting by
``--best``, ``results.parquet`` when pyarrow is installed, the pictures
``sweep_<axis>.png``, and with ``--report FILE.md`` a Markdown report.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from collections.abc import Callable
from pathlib import Path

from kit.cli import add_folder_option
from kit.errors import KitError


def _workers(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 1 <= value <= 1024:
        raise argparse.ArgumentTypeError(
            f"must be an integer in [1, 1024], got {text!r}"
        )
    return value


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "sweep",
        help="run a scenario over many settings and seeds (on Dask) into one table",
        description=(
            "Run every combination of a sweep file's scenarios, axes, variants and "
            "seeds, on an embedded Dask cluster (one worker process per core) or on "
            "a real one (--scheduler), writing one row per run to DIR/results.csv "
            "as it finishes. Rerunning skips the rows already there, so a killed "
            "sweep goes on where it stopped."
        ),
        epilog=(
            "A real cluster: 'dask scheduler' on one machine, 'dask worker "
            "tcp://HOST:8786' on each other (with the kit installed), then "
            "'kit sweep FILE --scheduler tcp://HOST:8786'; on a batch system, "
            "dask-jobqueue (see the README, Sweeps)."
        ),
    )
    p.add_argument("file", type=Path, metavar="FILE", help="a sweep file (YAML)")
    add_folder_option(p, "--out", "output folder (default: runs/sweep_<file stem>/)")
    p.add_argument(
        "--workers",
        type=_workers,
        default=None,
        metavar="N",
        help="worker processes of the embedded cluster (default: one per core)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="a running Dask scheduler, tcp://host:8786 (default: an embedded one)",
    )
    p.add_argument(
        "--best",
        default=None,
        metavar="METRIC",
        help="the metric the summary ranks settings by (default: the file's best:, "
        "else occupied_f1)",
    )
    p.add_argument(
        "--retry-failed",
        action="store_true",
        help="run the failed rows of the table again (they are skipped otherwise)",
    )
    p.add_argument(
        "--report",
        type=Path,
        default=None,
        metavar="FILE.md",
        help="also write a Markdown report (table, best settings, figures copied "
        "next to it), e.g. docs/ablation.md",
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="check the sweep file and count its runs; run nothing (and import "
        "no world module: the runs do)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from kit.sweep import spec, summary
    from kit.sweep.table import Table, write_parquet

    sweep = spec.load(args.file, progress=not args.quiet)
    metric = args.best or sweep.best
    n_sc = len({r.scenario for r in sweep.runs})
    print(
        f"{args.file}: {len(sweep.runs)} runs ({n_sc} scenario(s), "
        f"{len({r.hash for r in sweep.runs})} settings, "
        f"{len({r.seed for r in sweep.runs})} seed(s)); every override checked"
    )
    if args.check:
        return 0
    out = args.out or Path("runs") / f"sweep_{args.file.stem}"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise KitError(
            f"--out {out}: cannot create it ({err.strerror or err})"
        ) from None
    with Table(out / "results.csv", sweep.columns) as table:
        if table.malformed:
            print(f"{out / 'results.csv'}: ignored {table.malformed} malformed row(s)")
        if args.retry_failed:
            n = table.drop_failed()
            print(f"{n} failed run(s) will run again")
        done = table.done()
        todo = [r for r in sweep.runs if r.key not in done]
        skipped = len(sweep.runs) - len(todo)
        mine = {r.key for r in sweep.runs}
        failed_before = sum(
            1
            for r in table.rows
            if r.get("status") == "failed"
            and (str(r["scenario_hash"]), r["seed"]) in mine
        )
        if skipped:
            note = f" ({failed_before} of them failed; --retry-failed runs them again)"
            print(
                f"{skipped} run(s) already in {out / 'results.csv'}, skipped"
                + (note if failed_before else "")
            )
        if todo:
            _run(args, sweep, todo, table, out)
        rows = list(table.rows)
    parquet = write_parquet(out / "results.csv", out / "results.parquet")
    # This sweep's rows, in its own order (the first setting is the baseline).
    order = {r.key: i for i, r in enumerate(sweep.runs)}
    rows = [r for r in rows if (str(r["scenario_hash"]), r["seed"]) in order]
    rows.sort(key=lambda r: order[str(r["scenario_hash"]), r["seed"]])
    axes = (["variant"] if "variant" in sweep.columns else []) + sweep.axes
    show = list(dict.fromkeys([*sweep.show, metric]))
    grouped = summary.groups(rows, sweep.columns, show)
    print()
    print(summary.text(grouped, sweep.columns, show, metric))
    from kit.sweep.figures import draw_all

    figures = draw_all(rows, axes, show, metric, out)
    written = ["results.csv"] + (["results.parquet"] if parquet else [])
    written += [f.name for f in figures]
    print(f"\nwrote into {out}/: {', '.join(written)}")
    if args.report:
        _report(args, sweep, grouped, show, metric, figures)
    failed = sum(1 for r in rows if r.get("status") == "failed")
    return 1 if failed else 0


def _run(args, sweep, todo, table, out) -> None:
    from tqdm import tqdm

    from kit.report import atomic_write
    from kit.sweep import engine

    where = args.scheduler or (
        f"an embedded Dask cluster ({args.workers or engine.cores()} worker processes)"
    )
    print(f"running {len(todo)} run(s) on {where}")
    t_start = time.perf_counter()
    with engine.cluster(args.scheduler, args.workers) as (client, dashboard):
        t0 = time.perf_counter()
        print(f"cluster ready in {t0 - t_start:.1f} s")
        if dashboard:
            print(f"Dask dashboard: {dashboard}")
        bar = tqdm(total=len(todo), unit="run", disable=args.quiet, file=sys.stderr)
        failures = 0

        def on_row(run, row, map_bytes):
            nonlocal failures
            if map_bytes is not None:
                folder = out / "maps" / run.scenario
                folder.mkdir(parents=True, exist_ok=True)
                atomic_write(
                    folder / f"{run.hash}_seed{run.seed}.npz", _writer(map_bytes)
                )
            table.append(row)
            failures += row["status"] == "failed"
            bar.update(1)
            if failures:
                bar.set_postfix(failed=failures)

        try:
            engine.run_all(client, todo, sweep.keep_map, on_row)
        finally:
            bar.close()
        minutes = (time.perf_counter() - t0) / 60
    print(
        f"{len(todo)} run(s) in {minutes * 60:.1f} s "
        f"({len(todo) / minutes:.1f} runs/min, from the cluster ready to the last row)"
    )


def _report(args, sweep, grouped, show, metric, figures) -> None:
    import shutil

    from kit.report import atomic_write
    from kit.sweep import summary

    report = args.report
    pictures = report.parent / report.stem
    pictures.mkdir(parents=True, exist_ok=True)
    links = []
    for fig in figures:
        shutil.copyfile(fig, pictures / fig.name)
        links.append(f"{report.stem}/{fig.name}")
    command = "kit sweep " + " ".join(
        shlex.quote(str(a))
        for a in [args.file, *(["--out", args.out] if args.out else [])]
        + ["--report", report]
    )
    text = summary.markdown(
        grouped,
        sweep.columns,
        show,
        metric,
        title=f"Sweep: {sweep.name}",
        command=command,
        figures=links,
    )
    atomic_write(report, _writer(text.encode("utf-8")))
    print(f"wrote {report} (figures in {pictures}/)")


def _writer(data: bytes) -> Callable[[str], None]:
    """``atomic_write``'s writer of ``data`` into its temporary file."""

    def write(tmp: str) -> None:
        Path(tmp).write_bytes(data)

    return write
