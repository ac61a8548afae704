"""``kit rig simavr [SCENARIO]``: the rig's real firmware on simavr, in a room.

Builds the harness of ``hardware/sim/`` and the firmware (``make sim``),
starts it, prints ``port: /dev/pts/N`` as its first line (as ``kit rig
emulate`` does) and answers the simulated sensor's pings from SCENARIO's
world until Ctrl-C (or SIGTERM).  ``kit run SCENARIO --rig /dev/pts/N`` then
scans the room through the firmware.  See :mod:`kit.rig.simavr`.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from kit.cli import ECHO_SEED, add_seed_option
from kit.errors import KitError

TINY = Path(__file__).resolve().parents[2] / "scenarios" / "tiny_room.yaml"


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``simavr`` to ``kit rig``'s sub-commands."""
    p = sub.add_parser(
        "simavr",
        help="run the rig's real firmware on simavr, in a scenario's room",
        description=(
            "Build the firmware and the simavr harness (make sim in "
            "hardware/firmware/sonar_rig; needs simavr libsimavr-dev "
            "libsimavrparts1 libelf-dev gcc-avr avr-libc arduino-core-avr), run "
            "the firmware on a simulated ATmega328P at full speed, print "
            "'port: /dev/pts/N' as the first line and answer its sensor's pings "
            "from SCENARIO's world (default: the tiny room). Drive it with "
            "'kit run SCENARIO --rig /dev/pts/N'. Stop with Ctrl-C."
        ),
    )
    p.add_argument("scenario", type=Path, nargs="?", default=TINY, metavar="SCENARIO")
    add_seed_option(p, ECHO_SEED)
    p.add_argument(
        "--no-base",
        action="store_true",
        help="run the firmware as config.h builds it (no base: the rig stays put)",
    )
    p.add_argument(
        "--elf", type=Path, default=None, metavar="FILE", help="run this firmware"
    )
    p.add_argument(
        "--build",
        type=Path,
        default=None,
        metavar="DIR",
        help="where make sim builds (default: the firmware's build/)",
    )
    p.add_argument(
        "--trace",
        type=Path,
        default=None,
        metavar="FILE",
        help="write the harness's events (coils, wheels, pings, serial lines) here",
    )
    p.set_defaults(func=cmd_simavr)


def cmd_simavr(args: argparse.Namespace) -> int:
    from kit import scenario as ks
    from kit.rig.simavr import SimavrRig

    sc = ks.load(args.scenario)
    if args.elf is not None and not args.elf.is_file():
        raise KitError(f"--elf: {args.elf}: no such file")

    def _terminate(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _terminate)  # kill: stop as Ctrl-C does
    print("kit rig simavr: building the firmware and the harness ...", file=sys.stderr)
    rig = SimavrRig(
        sc,
        seed=args.seed,
        base=not args.no_base,
        build_dir=args.build,
        trace=args.trace,
        elf=args.elf,
    )
    try:
        print(f"port: {rig.port}", flush=True)
        print(
            f"kit rig simavr: {sc.name} on {rig.port} (the firmware "
            f"{'with' if not args.no_base else 'without'} a base); Ctrl-C stops",
            file=sys.stderr,
            flush=True,
        )
        rig.proc.wait()
    except KeyboardInterrupt:
        pass
    finally:
        status = rig.stop()
    print(
        f"kit rig simavr: {len(rig.pings)} pings answered; {rig.summary}",
        file=sys.stderr,
        flush=True,
    )
    if rig.error is not None:
        raise KitError(f"answering the pings failed: {rig.error}")
    return 0 if status in (0, -signal.SIGTERM) else 1
