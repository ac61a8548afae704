"""The runs of a sweep on Dask: an embedded local cluster or a real one.

:func:`execute` is what a Dask worker runs for one :class:`kit.sweep.spec.Run`:
it builds the scenario from the resolved mapping, runs :func:`kit.sim.run` with
the run's seed and returns the row of the results table (and, when the sweep
keeps maps, ``map.npz``'s bytes, written by the process that owns the output
folder: workers on other machines need not share its disk).  A run that raises
comes back as a row with ``status: failed`` and its one-line error.

:func:`cluster` gives a :class:`dask.distributed.Client`: by default on an
embedded :class:`~dask.distributed.LocalCluster` (worker processes, one per
core, one thread each, bound to 127.0.0.1, the dashboard only when bokeh is
installed), or connected to ``tcp://host:8786``, a cluster started with
``dask scheduler`` / ``dask worker`` or dask-jobqueue (README, "Sweeps").
:func:`run_all` submits the runs and hands each row over as it arrives.
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import time
from collections.abc import Callable, Iterable, Iterator
from typing import TYPE_CHECKING, Any

from kit.errors import KitError
from kit.sweep.table import MAX_ERROR, Row, flatten

if TYPE_CHECKING:
    from dask.distributed import Client

    from kit.sweep.spec import Run

__all__ = ["execute", "job_of", "row_of", "cluster", "run_all"]

#: Keys of ``metrics.json`` that the row sets itself (from the worker's clock
#: and version) rather than copies.
_OWN = ("seed", "wall_time_s", "kit_version")
#: Settings of the embedded cluster's workers.  A run is one long task: Dask's
#: statistical profiler (100 samples a second), its event-loop tick (every
#: 20 ms) and its memory and system monitors each take the GIL from the run,
#: and on a busy machine every hand-over waits for the OS to schedule the run's
#: thread again.  Without the profiler and with the others once a second or
#: two, a run of the divided room costs about a fifth less CPU on a worker.
WORKER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
}
#: Dask's setting of how long to try reaching a scheduler.
_CONNECT = "distributed.comm.timeouts.connect"


def job_of(run: Run, keep_map: bool = False) -> dict[str, Any]:
    """What a worker needs for one run: plain data, cheap to send."""
    return {
        "scenario": run.scenario,
        "seed": run.seed,
        "raw": run.raw,
        "hash": run.hash,
        "keep_map": keep_map,
    }


def one_line(err: BaseException) -> str:
    """``Type: message`` on one line, at most MAX_ERROR characters."""
    text = " ".join(f"{type(err).__name__}: {err}".split())
    return text if len(text) <= MAX_ERROR else text[: MAX_ERROR - 3] + "..."


def execute(job: dict[str, Any]) -> dict[str, Any]:
    """Run one job on this process; ``{"metrics", "error", "wall_time_s",
    "cpu_time_s", "kit_version", "map"}`` (``error`` None on success)."""
    import kit
    from kit import scenario as ks
    from kit import sim

    t0, c0 = time.perf_counter(), time.process_time()
    out: dict[str, Any] = {
        "metrics": {},
        "error": None,
        "map": None,
        "kit_version": kit.__version__,
    }
    try:
        scenario = ks.from_dict(job["raw"], source=job["scenario"])
        result = sim.run(scenario, seed=job["seed"])
        out["metrics"] = {
            k: v for k, v in flatten(result.metrics).items() if k not in _OWN
        }
        if job.get("keep_map"):
            import numpy as np

            buf = io.BytesIO()
            np.savez_compressed(
                buf,
                p=np.asarray(result.grid.p),
                v=np.asarray(result.grid.v),
                state=np.asarray(result.grid.state),
                classes=result.classes,
                truth=result.truth,
                cell=float(scenario.grid.cell),
            )
            out["map"] = buf.getvalue()
    except Exception as err:  # noqa: BLE001 - a failed run is a row, not a stop
        out["error"] = one_line(err)
    out["wall_time_s"] = time.perf_counter() - t0
    out["cpu_time_s"] = time.process_time() - c0
    return out


def row_of(run: Run, result: dict[str, Any]) -> Row:
    """The table row of ``run`` from :func:`execute`'s result."""
    row = {"scenario": run.scenario, "seed": run.seed, **run.params}
    row["status"] = "failed" if result.get("error") else "ok"
    if result.get("error"):
        row["error"] = result["error"]
    row.update(result.get("metrics") or {})
    row["wall_time_s"] = result.get("wall_time_s")
    row["cpu_time_s"] = result.get("cpu_time_s")
    row["kit_version"] = result.get("kit_version")
    row["scenario_hash"] = run.hash
    return row


def _has_bokeh() -> bool:
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return False
    return True


def cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def cluster(
    scheduler: str | None = None, workers: int | None = None
) -> Iterator[tuple[Client, str | None]]:
    """A :class:`dask.distributed.Client` on a real cluster or an embedded one.

    Yields ``(client, dashboard)``, the dashboard's address or None.  The
    embedded cluster and its worker processes end with the block.
    """
    try:
        import dask
        from dask.distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - a dependency of the kit
        raise KitError(
            "kit sweep needs dask[distributed]: pip install the kit"
        ) from None
    if scheduler:
        try:
            client = Client(scheduler, timeout=dask.config.get(_CONNECT, "10s"))
        except (OSError, TimeoutError, ValueError) as err:
            raise KitError(
                f"--scheduler {scheduler}: cannot reach a Dask scheduler there ({err})"
            ) from None
        try:
            yield client, client.dashboard_link if _has_bokeh() else None
        finally:
            client.close()
        return
    n = workers or cores()
    try:
        with dask.config.set(WORKER_CONFIG):  # the nannies pass it to the workers
            local = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                # the scheduler's HTTP server (the dashboard, when bokeh is there)
                dashboard_address="127.0.0.1:0",
                silence_logs=logging.ERROR,
            )
    except (OSError, RuntimeError, TimeoutError) as err:
        raise KitError(
            f"cannot start the embedded Dask cluster of {n} worker(s) ({err}); "
            "fewer --workers, or a running cluster with --scheduler"
        ) from None
    client = Client(local)
    try:
        yield client, client.dashboard_link if _has_bokeh() else None
    finally:
        client.close()
        local.close()


def run_all(
    client: Client,
    runs: Iterable[Run],
    keep_map: bool,
    on_row: Callable[[Run, Row, bytes | None], None],
    fn: Callable[[dict[str, Any]], dict[str, Any]] | None = None,
) -> None:
    """Submit every run to ``client``; call ``on_row(run, row, map_bytes)`` for
    each as it finishes (in the order they finish).  ``fn`` replaces
    :func:`execute` (the benchmark times the engine with a job doing nothing)."""
    from dask.distributed import as_completed

    runs = list(runs)
    futures = {}
    for run in runs:
        fut = client.submit(fn or execute, job_of(run, keep_map), pure=False)
        futures[fut] = run
    for fut in as_completed(futures):
        run = futures.pop(fut)
        try:
            result = fut.result()
        except Exception as err:  # noqa: BLE001 - a lost worker, an unpicklable job
            result = {"error": one_line(err), "wall_time_s": None}
        on_row(run, row_of(run, result), result.get("map"))
        fut.release()
