"""``kit rig ports|doctor|emulate`` and ``kit replay``: the lab's serial rig.

- ``kit rig ports`` lists the serial ports (``serial.tools.list_ports``).
- ``kit rig doctor PORT_OR_URL`` opens the port, checks the firmware's answer
  and protocol version, homes, pings once and says what is wrong in words.
- ``kit rig emulate SCENARIO`` plays the firmware on a pseudo-terminal backed
  by the scenario's world; its first line is ``port: /dev/pts/N``.  The board
  resets each time the port is opened.
- ``kit replay SESSION.jsonl [--out DIR]`` rebuilds the map (and the figures,
  when the session's scenario can be read) from a session log.

``kit run SCENARIO --rig PORT_OR_URL`` (options added by
:func:`add_run_arguments`) drives the serial rig with the usual controller
(:func:`run_rig`).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from kit.cli import ECHO_SEED, add_folder_option, add_seed_option
from kit.errors import KitError
from kit.options import bounded, finite_float, seed

if TYPE_CHECKING:
    from kit.scenario import Scenario
    from kit.sim import RunResult


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "rig",
        help="the lab's serial sonar rig: list ports, check a rig, emulate one",
        description="The serial sonar rig of hardware/ (see hardware/PROTOCOL.md).",
    )
    sub = p.add_subparsers(dest="rig_command", metavar="RIG_COMMAND", required=True)

    ports = sub.add_parser("ports", help="list the serial ports")
    ports.set_defaults(func=cmd_ports)

    doctor = sub.add_parser(
        "doctor",
        help="check a rig: connection, firmware version, one ping",
        description=(
            "Open PORT_OR_URL (a port name such as /dev/ttyACM0 or COM3, or a "
            "pyserial URL such as socket://host:port), wait out the Arduino's "
            "reset, check the firmware and its protocol version, home, ping once, "
            "and say what is wrong in words."
        ),
    )
    doctor.add_argument("port", metavar="PORT_OR_URL")
    _link_arguments(doctor)
    doctor.set_defaults(func=cmd_doctor)

    emulate = sub.add_parser(
        "emulate",
        help="play the rig's firmware on a pseudo-terminal, backed by a scenario",
        description=(
            "Open a pseudo-terminal, print 'port: /dev/pts/N' as the first line, "
            "and answer the rig's protocol there as the Uno build does (its "
            "configuration and timings), the echoes coming from SCENARIO's world at "
            "the emulated rig's pose. Like an Uno it resets each time the port is "
            "opened (a fresh rig at the first scan's start, its V line first). "
            "Faults can be injected for teaching and tests. Stop with Ctrl-C. "
            "In a program, the port kitemu://SCENARIO?time_scale=0 does the same "
            "without a pseudo-terminal."
        ),
    )
    emulate.add_argument("scenario", type=Path, metavar="SCENARIO")
    add_seed_option(emulate, ECHO_SEED)
    emulate.add_argument(
        "--fault-seed", type=seed, default=0, help="seed of the faults (default 0)"
    )
    emulate.add_argument(
        "--garble",
        type=finite_float,
        default=0.0,
        metavar="P",
        help="probability that a line (either way) has a byte changed",
    )
    emulate.add_argument(
        "--drop",
        type=finite_float,
        default=0.0,
        metavar="P",
        help="probability a line is lost",
    )
    emulate.add_argument(
        "--delay-ms",
        type=finite_float,
        default=0.0,
        metavar="D",
        help="extra latency of every reply, ms",
    )
    emulate.add_argument(
        "--disconnect-after",
        type=int,
        default=None,
        metavar="N",
        help="close the port (a pulled cable) after N replies",
    )
    emulate.add_argument(
        "--time-scale",
        type=finite_float,
        default=1.0,
        metavar="F",
        help="multiply the firmware's timings by F (0: answer at once; default 1)",
    )
    emulate.add_argument(
        "--no-base", action="store_true", help="emulate a rig with no drive motors"
    )
    emulate.add_argument(
        "--no-switches",
        action="store_true",
        help="emulate a rig without home switches (homing zeroes in place)",
    )
    emulate.set_defaults(func=cmd_emulate)

    from kit.cli import simavr  # kit rig simavr: the real firmware on simavr

    simavr.register(sub)

    replay = subparsers.add_parser(
        "replay",
        help="rebuild the map and figures from a serial rig's session log",
        description=(
            "Rebuild the map from SESSION.jsonl (written by 'kit run --rig'), "
            "complete or cut short, and write map.npz and the figures into DIR."
        ),
    )
    replay.add_argument("session", type=Path, metavar="SESSION.jsonl")
    add_folder_option(replay, "--out", "output folder (default: the session's folder)")
    replay.set_defaults(func=cmd_replay)


def _link_arguments(p, prefix: str = "") -> None:
    p.add_argument(
        f"--{prefix}timeout",
        type=bounded(0.001, 3600),
        default=0.5,
        metavar="S",
        help="seconds to wait for a reply beyond the action's duration (default 0.5)",
    )
    p.add_argument(
        f"--{prefix}retries",
        type=int,
        default=8,
        metavar="N",
        help="times a command is sent again when its reply is lost (default 8)",
    )
    p.add_argument(
        "--handshake",
        type=bounded(0, 3600),
        default=5.0,
        metavar="S",
        help="seconds to wait for the firmware after the port opens (default 5)",
    )
    p.add_argument(
        "--baud", type=int, default=115200, help="baud rate (default 115200)"
    )


def add_run_arguments(p: argparse.ArgumentParser) -> None:
    """The options ``kit run`` takes to drive a serial rig."""
    g = p.add_argument_group("serial rig (hardware/)")
    g.add_argument(
        "--rig",
        default=None,
        metavar="PORT_OR_URL",
        help="drive the serial rig at this port or pyserial URL instead of simulating",
    )
    g.add_argument(
        "--session",
        type=Path,
        default=None,
        metavar="FILE",
        help="session log of the rig's readings (default: DIR/session.jsonl)",
    )
    g.add_argument(
        "--operator",
        choices=("prompt", "trust"),
        default="prompt",
        help=(
            "where the rig cannot move itself (no base, a scan's start): prompt the "
            "operator on the terminal, or trust that the positions of the scenario "
            "are kept (default: prompt)"
        ),
    )
    g.add_argument(
        "--start",
        type=pose_arg,
        default=None,
        metavar="X,Y,HEADING",
        help=(
            "where the rig stands now: metres from the room's origin and degrees "
            "counter-clockwise from +x (default: the operator is asked to put it "
            "at the first scan's start)"
        ),
    )
    _link_arguments(g, prefix="rig-")


def pose_arg(text: str) -> tuple[float, float, float]:
    """``X,Y,HEADING`` (m, m, degrees) to ``(x, y, heading rad)``."""
    import argparse

    try:
        x, y, h = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"want X,Y,HEADING (metres, metres, degrees), got {text!r}"
        ) from None
    if not all(math.isfinite(v) for v in (x, y, h)):
        raise argparse.ArgumentTypeError(f"not finite numbers: {text!r}")
    return (x, y, math.radians(h))


def run_on_rig(
    scenario: Scenario,
    args: argparse.Namespace,
    out: Path,
    progress: Callable[[dict[str, Any]], None] | None = None,
) -> RunResult:
    """``kit run --rig``: the controller on the serial rig; a ``RunResult``."""
    from kit.rig import operator as ko

    operator = ko.prompt_operator if args.operator == "prompt" else ko.trust_operator
    path = args.session if args.session is not None else Path(out) / "session.jsonl"
    return run_rig(
        scenario,
        args.rig,
        session_path=path,
        timeout=args.rig_timeout,
        retries=args.rig_retries,
        handshake=args.handshake,
        baudrate=args.baud,
        operator=operator,
        progress=progress,
        start=args.start,
    )


def run_rig(
    scenario: Scenario,
    port: str,
    *,
    session_path: str | Path,
    timeout: float = 0.5,
    retries: int = 8,
    handshake: float = 5.0,
    baudrate: int = 115200,
    operator: Callable[..., Any] | None = None,
    progress: Callable[[dict[str, Any]], None] | None = None,
    serial_port: Any = None,
    start: Any = None,
) -> RunResult:
    """Run the usual controller on the serial rig at ``port``; a ``RunResult``.

    The same as :func:`kit.sim.run` with a :class:`kit.rig.serial.SerialRig`
    in place of the simulated rig: the scenario gives the grid, the model, the
    plan (starts, step, safety, stop), the room the robot must stay in and the
    sensor's conversion of counts to ranges; the rig gives the readings, each
    logged as it arrives to ``session_path`` (or, when that file exists, to
    the next free ``STEM-k.jsonl``: no session log is ever overwritten).
    ``start`` is where the rig stands, ``(x, y, heading)``; without it the
    operator puts it at the first scan's start.  ``progress`` gets the rig's
    ``garbled`` and ``lost`` line counts too.  When the rig fails the session
    log ends with an ``abort`` record, and the :class:`KitError` names the log
    and the ``kit replay`` command that turns it into the map so far.
    """
    from kit import sim
    from kit.rig.operator import Room
    from kit.rig.serial import SerialRig
    from kit.rig.session import SessionLog, header_of

    session = SessionLog(session_path, header_of(scenario, port=port))
    made: list[SerialRig] = []

    def make_rig(env, plan):
        rig = SerialRig(
            env,
            port,
            sensor=scenario.sensor,
            robot=scenario.robot,
            start=start,
            room=Room.of(scenario),
            session=session,
            timeout=timeout,
            retries=retries,
            handshake=handshake,
            baudrate=baudrate,
            operator=operator,
            serial_port=serial_port,
            log=sim.EventLog(),
        )
        made.append(rig)
        session.event("device", **rig.device.to_dict(), homed=rig.homed)
        return rig

    def live(info):
        if progress is not None:
            stats = made[0].stats if made else {}
            progress(
                dict(info, garbled=stats.get("garbled", 0), lost=stats.get("lost", 0))
            )

    def release():
        for rig in made:  # the session log is closed below, with the reason
            rig.session = None
            rig.close()

    try:
        result = sim.run(scenario, progress=live, rig=make_rig)
    except BaseException as err:
        release()
        reason = str(err) or type(err).__name__
        session.close(f"error: {reason}", complete=False)
        if isinstance(err, KitError):
            raise KitError(f"{err}\n  {_where(session)}") from None
        print(f"kit: {_where(session)}", file=sys.stderr)
        raise
    release()
    session.close("done")
    rig = made[0]
    result.metrics.update(
        rig={"port": port, **rig.device.to_dict(), "homed": rig.homed, **rig.stats},
        session=str(session.path),
        session_complete=True,
    )
    return result


def _where(session) -> str:
    """Where the readings are, and how to make them into a map."""
    if session.count == 0:
        return f"no reading was received (session log {session.path})"
    return (
        f"the {session.count} readings received are in the session log "
        f"{session.path}; 'kit replay {session.path} --out DIR' rebuilds the map "
        "from them"
    )


# --- sub-commands -------------------------------------------------------------------


def cmd_ports(args: argparse.Namespace) -> int:
    from serial.tools import list_ports

    ports = sorted(list_ports.comports(), key=lambda p: p.device)
    if not ports:
        print("no serial ports found (is the rig plugged in? try 'kit rig emulate')")
        return 0
    for p in ports:
        extra = f"  [{p.hwid}]" if p.hwid and p.hwid != "n/a" else ""
        print(f"{p.device}  {p.description}{extra}")
    return 0


def cmd_doctor(args: argparse.Namespace) -> int:
    import simpy

    from kit.rig import operator as ko
    from kit.rig import protocol as pr
    from kit.rig import serial as krs
    from kit.sensor import Sensor

    say = print
    say(f"opening {args.port} at {args.baud} baud ...")
    try:
        ser = krs.open_port(args.port, args.baud)
    except KitError as err:
        text = str(err)
        if "ermission" in text:
            text += (
                "; on Linux add yourself to the 'dialout' group "
                "(sudo usermod -aG dialout $USER, then log in again)"
            )
        elif "No such file" in text or "could not open" in text:
            text += "; the port does not exist: check the name with 'kit rig ports'"
        raise KitError(text) from None
    say("  port open; waiting for the firmware (an Arduino resets when its port opens)")
    env = simpy.Environment()
    sensor = Sensor()
    try:
        rig = krs.SerialRig(
            env,
            args.port,
            sensor=sensor,
            timeout=args.timeout,
            retries=args.retries,
            handshake=args.handshake,
            serial_port=ser,
            operator=ko.trust_operator,
        )
    except KitError as err:
        raise KitError(
            f"{err}\n  the connection works, but the rig does not answer as it should"
        ) from None
    d = rig.device
    say(
        f"  firmware: {d.model} {d.firmware}, protocol {d.major} (the kit speaks 1): OK"
    )
    c = d.config
    # A rig that reports no emission period answers at once: an emulator
    # started with --time-scale 0 (its step rates are then a placeholder).
    timed = c["period_ms"] > 0
    rate = f" at {c['pan_rate']} steps/s" if timed else ""
    say(
        f"  pan: {c['pan_steps_per_rev']} steps/rev{rate}, "
        f"travel {c['pan_min']}..{c['pan_max']}; tilt: {c['tilt_steps_per_rev']} "
        f"steps/rev, travel {c['tilt_min']}..{c['tilt_max']}"
    )
    period = f", emission period {c['period_ms']} ms" if timed else ""
    say(
        f"  counter period {c['counter_period_ns']} ns{period}, "
        f"base {'fitted' if c['base'] else 'none'}"
    )
    if not timed:
        say(
            "  no delays: the rig answers at once, without the firmware's timings "
            "(an emulator started with --time-scale 0), so it has no step rates "
            "or emission period to show"
        )
    T_ns = round(sensor.counter_period * 1e9)
    if abs(c["counter_period_ns"] - T_ns) > 0.01 * T_ns:
        say(
            f"  warning: the firmware's counter period ({c['counter_period_ns']} ns) "
            f"differs from the kit's sensor at {sensor.temperature:g} degC "
            f"({T_ns} ns): ranges will be off; set the scenario's sensor temperature"
        )
    if rig.homed == pr.HOMED_SWITCHES:
        say("  homed: OK (on its home switches)")
    else:
        say(
            "  homed: NOT CHECKED: the rig has no home switches, so step 0 is "
            "wherever the sensor pointed when it homed; point it right and level "
            "by hand before each run, or fit the switches (hardware/README.md)"
        )
    holder = {}

    def one_ping():
        holder["r"] = yield from rig.ping()

    try:
        env.run(env.process(one_ping()))
    finally:
        rig.close()
    r = holder["r"]
    if r.counts is None:
        say(
            "  ping: no echo. The link works; point the sensor at a flat wall "
            "0.3 to 3 m away and check the sensor's TRIG/ECHO wiring (README.md)"
        )
        return 1
    say(f"  ping: N = {r.counts} counts -> {r.range:.2f} m: OK")
    say("the rig is ready")
    return 0


def cmd_emulate(args: argparse.Namespace) -> int:
    from kit import scenario as ks
    from kit.rig import emulator

    sc = ks.load(args.scenario)
    if args.time_scale < 0:
        raise KitError(f"--time-scale: must be >= 0, got {args.time_scale}")
    if args.disconnect_after is not None and args.disconnect_after < 1:
        raise KitError(f"--disconnect-after: must be >= 1, got {args.disconnect_after}")
    try:
        emu = emulator.from_scenario(
            sc,
            seed=args.seed,
            time_scale=args.time_scale,
            base=not args.no_base,
            switches=not args.no_switches,
            garble=args.garble,
            drop=args.drop,
            delay_ms=args.delay_ms,
            disconnect_after=args.disconnect_after,
            fault_seed=args.fault_seed,
        )
    except ValueError as err:
        raise KitError(str(err)) from None
    import signal

    def _terminate(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _terminate)  # kill: stop as Ctrl-C does
    print(f"port: {emu.port}", flush=True)
    print(
        f"kit rig emulate: {sc.name} on {emu.port}; Ctrl-C stops",
        file=sys.stderr,
        flush=True,
    )
    try:
        emu.serve()
    except KeyboardInterrupt:
        pass
    finally:
        emu.disconnect()
    print(
        f"kit rig emulate: {emu.sent} replies, {emu.model.pings} pings, "
        f"{emu.faults['garbled']} garbled, {emu.faults['dropped']} dropped"
        + (", disconnected" if emu.disconnect_after is not None else ""),
        file=sys.stderr,
        flush=True,
    )
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    import numpy as np

    from kit.rig import session

    rp = session.replay(args.session)
    out = args.out if args.out is not None else Path(args.session).parent
    h = rp.header
    print(
        f"kit replay: {len(rp.readings)} readings at {len(rp.positions)} positions"
        + ("" if rp.ended else " (the session was cut short: the map so far)")
    )
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise KitError(f"{out}: cannot write there ({err})") from None
    sc = None
    if h.get("scenario"):
        from kit import scenario as ks

        try:
            sc = ks.load(h["scenario"])
        except KitError as err:
            print(f"kit replay: no figures ({err})", file=sys.stderr)
    if sc is not None:
        result = _result_of(sc, rp)
        from kit import report

        paths = report.write_outputs(result, out)
        print(f"  files in {out}/: {'  '.join(paths)}")
        return 0
    from kit.report import literal, map3d, write_map

    grid = rp.grid
    write_map(out / "map.npz", grid)
    map3d(
        np.asarray(grid.v),
        title=literal(f"{h.get('name')}: 3D view"),
        path=out / "map3d.png",
    )
    print(f"  files in {out}/: map.npz  map3d.png")
    return 0


def _result_of(sc, rp):
    """A ``kit.sim.RunResult`` of a replayed session: :func:`kit.sim.result_of`,
    the path ``kit run`` takes, on the session's map and readings."""
    import math

    from kit import sim
    from kit.rig.session import trajectory_of

    log = sim.EventLog()
    for r in rp.readings:
        log.append(r.t, sim.EMIT, r.pan, r.tilt)
        if r.range is None:
            log.append(r.t, sim.SILENCE, math.nan)
        else:
            log.append(r.t, sim.ECHO, r.counts, r.range)
    result = sim.result_of(
        sc,
        rp.grid,
        trajectory=trajectory_of(rp.positions, rp.readings),
        events=log,
        readings=rp.readings,
        positions=len(rp.positions),
    )
    result.metrics.update(session_complete=rp.ended, seed=rp.header.get("seed"))
    return result
