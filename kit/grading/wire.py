"""What crosses between a grader and a student's worker: plain data only.

A message is a tree of ``None``, booleans, numbers, strings, bytes, lists,
tuples, dicts, slices, NumPy arrays and scalars of plain dtypes (no objects,
no structured dtypes), NumPy random generators (their state) and the kit's
own plain objects named in :data:`KIT_TYPES` (rebuilt from their attributes).
Nothing is ever unpickled, and nothing the other side sends can run code
here: the decoder builds only those types.  A message is bounded in size
(:data:`MAX_BYTES`), depth and number of items.

Framing: an 8-byte length, then a JSON header and the raw array buffers.

Examples
--------
>>> import numpy as np
>>> decode(encode({"x": (1, 2.5, np.arange(3))}))
{'x': (1, 2.5, array([0, 1, 2]))}
"""

from __future__ import annotations

import base64
import json
import math
import os
import select
import struct
import time
from collections.abc import Callable
from typing import Any, TypedDict

import numpy as np

#: The largest message either side accepts, in bytes.
MAX_BYTES = 64 * 2**20
#: The deepest nesting and the most items a message may hold.
MAX_DEPTH, MAX_ITEMS = 32, 200_000
#: The kit's plain objects that may cross, rebuilt from their attributes.
KIT_TYPES = ("kit.grid:OccupancyGrid",)
_BITGENS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")
_KINDS = "biufcSU"


class Config(TypedDict):
    """The first message to a worker, its set-up (:mod:`kit.grading.worker`)."""

    root: str  # the student's writable folder, the worker's current one
    src: str | None  # the read-only copy to fill ``root`` from (sandbox only)
    uid: int | None  # the unprivileged user to become (grader run as root)
    limits: dict[str, float]  # :class:`kit.grading.sandbox.Limits` as a dict
    preload: list[str]  # modules to import before any student code
    reference: bool  # KIT_GRADE=reference: the stubs give the kit's functions


class WireError(ValueError):
    """A value that cannot cross, or a message that is not one."""


def _budget() -> Callable[[int], None]:
    """A guard that counts the items of one message as they are encoded or
    decoded, and fails past :data:`MAX_DEPTH` or :data:`MAX_ITEMS`."""
    count = 0

    def tick(depth: int) -> None:
        nonlocal count
        count += 1
        if depth > MAX_DEPTH or count > MAX_ITEMS:
            raise WireError("the value is nested too deeply or holds too many items")

    return tick


def _kit_type_name(obj: object) -> str | None:
    name = f"{type(obj).__module__}:{type(obj).__qualname__}"
    return name if name in KIT_TYPES else None


def _kit_type(name: str) -> type[object]:
    from kit.grading.checks import resolve

    if name not in KIT_TYPES:
        raise WireError(f"{name} may not cross")
    cls = resolve(name)
    if not isinstance(cls, type):
        raise WireError(f"{name} is not a class")
    return cls


def _describe(x: object) -> str:
    return f"a {type(x).__module__}.{type(x).__qualname__}"


def encode(obj: object) -> bytes:
    """``obj`` as one message (:class:`WireError` if it holds anything else)."""
    buffers: list[bytes] = []
    tick = _budget()

    def enc(x: object, depth: int) -> object:
        tick(depth)
        if x is None or isinstance(x, (bool, str)):
            return x
        if type(x) is int:
            return x if abs(x) < 2**63 else {"$int": str(x)}
        if type(x) is float:
            return x if np.isfinite(x) else {"$f": repr(x)}
        if type(x) is complex:
            return {"$c": [enc(x.real, depth + 1), enc(x.imag, depth + 1)]}
        if isinstance(x, (np.ndarray, np.generic)):
            a = np.asarray(x)
            if a.dtype.kind not in _KINDS or a.dtype.fields is not None:
                raise WireError(f"an array of dtype {a.dtype} cannot be sent")
            data = np.ascontiguousarray(a).tobytes()
            buffers.append(data)
            return {
                "$nd": len(buffers) - 1,
                "dtype": a.dtype.str,
                "shape": list(a.shape),
                "scalar": isinstance(x, np.generic),
            }
        if isinstance(x, (bytes, bytearray)):
            return {"$b": base64.b64encode(bytes(x)).decode()}
        if type(x) is list or type(x) is tuple:  # not their subclasses
            items = [enc(v, depth + 1) for v in x]
            return items if type(x) is list else {"$t": items}
        if type(x) is dict:
            return {
                "$d": [[enc(k, depth + 1), enc(v, depth + 1)] for k, v in x.items()]
            }
        if type(x) is slice:
            return {"$sl": [enc(v, depth + 1) for v in (x.start, x.stop, x.step)]}
        if isinstance(x, np.random.Generator):
            bg = x.bit_generator
            if type(bg).__name__ not in _BITGENS:
                raise WireError("this random generator cannot be sent")
            return {"$rng": type(bg).__name__, "state": enc(bg.state, depth + 1)}
        kit_name = _kit_type_name(x)
        if kit_name is not None:
            return {"$kit": kit_name, "state": enc(dict(vars(x)), depth + 1)}
        raise WireError(
            f"{_describe(x)} cannot be sent: use numbers, strings, arrays, "
            "lists, tuples and dicts"
        )

    head = json.dumps({"v": enc(obj, 0), "n": [len(b) for b in buffers]}).encode()
    body = struct.pack(">I", len(head)) + head + b"".join(buffers)
    if len(body) > MAX_BYTES:
        raise WireError(f"the value is larger than {MAX_BYTES // 2**20} MiB")
    return body


def decode(body: bytes) -> object:
    """The value of one message (:class:`WireError` if it is not a valid one).

    Its type is whatever the other side sent: a caller checks it
    (``isinstance``) before it relies on it.
    """
    try:
        (n,) = struct.unpack(">I", body[:4])
        doc = json.loads(body[4 : 4 + n].decode())
        sizes = [int(s) for s in doc["n"]]
        value = doc["v"]
    except (struct.error, ValueError, KeyError, TypeError, RecursionError) as exc:
        raise WireError(f"not a message: {type(exc).__name__}") from None
    offsets: list[tuple[int, int]] = []
    at = 4 + n
    for s in sizes:
        if s < 0:
            raise WireError("not a message: a negative size")
        offsets.append((at, at + s))
        at += s
    if at != len(body):
        raise WireError("not a message: its buffers do not add up")
    tick = _budget()

    def dec(x: object, depth: int) -> object:
        tick(depth)
        if x is None or isinstance(x, (bool, int, float, str)):
            return x
        if isinstance(x, list):
            return [dec(v, depth + 1) for v in x]
        if not isinstance(x, dict) or len(x) == 0:
            raise WireError("not a message: an unknown item")
        if "$nd" in x:
            return _array(x, offsets, body)
        if "$t" in x:
            return tuple(dec(v, depth + 1) for v in _list(x["$t"]))
        if "$d" in x:
            out = {}
            for pair in _list(x["$d"]):
                k, v = _list(pair)
                k = dec(k, depth + 1)
                try:
                    out[k] = dec(v, depth + 1)
                except TypeError:
                    raise WireError(
                        "not a message: a key that is not hashable"
                    ) from None
            return out
        if "$b" in x:
            return base64.b64decode(str(x["$b"]), validate=True)
        if "$int" in x:
            return int(str(x["$int"])[:80])
        if "$f" in x:
            v = float(str(x["$f"]))
            return v
        if "$c" in x:
            re_, im = (_number(dec(v, depth + 1)) for v in _list(x["$c"]))
            return complex(re_, im)
        if "$sl" in x:
            parts = [dec(v, depth + 1) for v in _list(x["$sl"])]
            if len(parts) != 3 or not all(p is None or type(p) is int for p in parts):
                raise WireError("not a message: a bad slice")
            return slice(*parts)
        if "$rng" in x:
            name = x["$rng"]
            if name not in _BITGENS:
                raise WireError("not a message: an unknown random generator")
            bg = getattr(np.random, name)()
            try:
                bg.state = dec(x["state"], depth + 1)
            except (TypeError, ValueError, KeyError, OverflowError):
                raise WireError("not a message: a bad generator state") from None
            return np.random.Generator(bg)
        if "$kit" in x:
            cls = _kit_type(str(x["$kit"]))
            state = dec(x["state"], depth + 1)
            if not isinstance(state, dict) or not all(
                isinstance(k, str) and not k.startswith("__") for k in state
            ):
                raise WireError("not a message: a bad object state")
            obj = cls.__new__(cls)
            obj.__dict__.update(state)
            return obj
        raise WireError("not a message: an unknown item")

    try:
        return dec(value, 0)
    except WireError:
        raise
    except (ValueError, TypeError, KeyError, RecursionError, OverflowError) as exc:
        raise WireError(f"not a message: {type(exc).__name__}") from None


def _list(x: object) -> list[object]:
    if not isinstance(x, list):
        raise WireError("not a message: a list was expected")
    return x


def _number(x: object) -> float:
    if type(x) is not int and type(x) is not float:
        raise WireError("not a message: a number was expected")
    return x


def _array(
    x: dict[str, Any], offsets: list[tuple[int, int]], body: bytes
) -> np.ndarray | np.generic:
    """The array an ``$nd`` item describes (``x`` is JSON as ``json.loads``
    gives it: each field is checked here)."""
    try:
        dtype = np.dtype(str(x["dtype"]))
        shape = tuple(int(s) for s in x["shape"])
        start, stop = offsets[int(x["$nd"])]
    except (TypeError, ValueError, KeyError, IndexError):
        raise WireError("not a message: a bad array") from None
    if dtype.kind not in _KINDS or dtype.fields is not None or dtype.hasobject:
        raise WireError(f"not a message: an array of dtype {dtype}")
    if any(s < 0 for s in shape) or len(shape) > 32:
        raise WireError("not a message: a bad array shape")
    if math.prod(shape) * dtype.itemsize != stop - start:
        raise WireError("not a message: an array's size does not match its shape")
    a = np.frombuffer(
        body, dtype=dtype, count=(stop - start) // max(dtype.itemsize, 1), offset=start
    )
    a = a.reshape(shape).copy()
    return a[()] if x.get("scalar") else a


# --- Frames on file descriptors -------------------------------------------------


def send(fd: int, obj: object) -> None:
    """Write ``obj`` as one frame to the file descriptor ``fd``."""
    write_frame(fd, encode(obj))


def write_frame(fd: int, body: bytes) -> None:
    """Write the encoded message ``body`` as one frame to ``fd``."""
    data = memoryview(struct.pack(">Q", len(body)) + body)
    while data:
        n = os.write(fd, data)
        data = data[n:]


def recv(fd: int, deadline: float | None = None) -> object:
    """Read one frame from ``fd`` and decode it.

    Raises :class:`EOFError` if the other side closed it, :class:`WireError`
    for a frame that is not a message, :class:`TimeoutError` past
    ``deadline`` (a ``time.monotonic()`` value).
    """
    (n,) = struct.unpack(">Q", _read(fd, 8, deadline))
    if n > MAX_BYTES + 8:
        raise WireError(f"a message larger than {MAX_BYTES // 2**20} MiB")
    return decode(_read(fd, n, deadline))


def _read(fd: int, n: int, deadline: float | None) -> bytes:
    chunks: list[bytes] = []
    left = n
    while left:
        if deadline is not None:
            wait = deadline - time.monotonic()
            if wait <= 0 or not select.select([fd], [], [], wait)[0]:
                raise TimeoutError
        chunk = os.read(fd, min(left, 2**20))
        if not chunk:
            raise EOFError
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)
