"""What every lesson's notebook shares: its setup line, its sliders, its
figures, and going on with the kit's reference where an exercise is not
written yet.

A notebook imports the student's functions from its ``exercise.py`` and passes
them through :func:`student_or_reference`: a call to a function still a stub
(one that raises ``NotImplementedError``) prints one friendly line, once per
cell, and returns what the kit's reference returns, so that Run All always
reaches the end and every figure shows.  Any other error of the student's code
is the student's to see, and is raised as usual.

``KIT_FAST=1`` (the tests' mode) asks the notebooks for small computations and
one static plot per slider; ``KIT_GRADE=reference`` (:mod:`kit.grading`) makes
``exercise.py`` hand back the kit's own functions.
"""

from __future__ import annotations

import functools
import io
import os
import pkgutil
import sys
import traceback
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar, overload

if TYPE_CHECKING:
    from matplotlib.figure import Figure

F = TypeVar("F", bound=Callable[..., Any])

#: The tests' mode: small sizes, one static plot per slider (``KIT_FAST=1``).
FAST = os.environ.get("KIT_FAST") == "1"
#: One static plot per slider at full size (``KIT_STATIC=1``: the book's pages).
STATIC = FAST or os.environ.get("KIT_STATIC") == "1"


#: What a notebook says after a stub's message, as it goes on.
USING_REFERENCE = "the output below uses the kit's reference"


def setup() -> None:
    """Say which functions the notebook runs on (the first cell of a lesson)."""
    print("grading mode:", os.environ.get("KIT_GRADE") or "your exercise.py")


#: How many times a slider has redrawn its plot (each redraw is a new output).
_REDRAWS = [0]


def _cell() -> tuple[object, int]:
    """Which output is being written: the notebook cell being run (None
    outside IPython) and the slider redraw within it."""
    shell = sys.modules.get("IPython")
    ip = shell.get_ipython() if shell else None
    return getattr(ip, "execution_count", None), _REDRAWS[0]


@overload
def student_or_reference(fn: F, /) -> F: ...
@overload
def student_or_reference(
    first: Callable[..., Any], second: Callable[..., Any], /, *more: Callable[..., Any]
) -> tuple[Callable[..., Any], ...]: ...
def student_or_reference(
    *functions: Callable[..., Any],
) -> Callable[..., Any] | tuple[Callable[..., Any], ...]:
    """The student's ``functions``, each falling back on the kit's reference
    while it is still a stub.

    Each returned function calls the student's function of that name in its
    module at call time (so an edited and reloaded ``exercise.py`` is used at
    once).  If that raises ``NotImplementedError``, it prints one line, once
    per notebook cell, and returns the result of the kit function the stub's
    ``@reference`` line names.  One function in, one out; several in, a tuple.

    Examples
    --------
    >>> from kit.grading import reference
    >>> @reference("kit.equations:certainty")
    ... def certainty(p):
    ...     raise NotImplementedError("`certainty` is not written yet: exercise 0.1")
    >>> certainty.__module__ = __name__
    >>> globals()["certainty"] = certainty
    >>> v = student_or_reference(certainty)
    >>> float(v(0.75))  # doctest: +ELLIPSIS
    `certainty` is not written yet: exercise 0.1; the output below uses the kit's ...
    0.5
    """
    out = tuple(_fallback(fn) for fn in functions)
    return out[0] if len(out) == 1 else out


def _fallback(fn: Callable[..., Any]) -> Callable[..., Any]:
    if not hasattr(fn, "__kit_reference__"):  # KIT_GRADE=reference: the kit's own
        return fn
    module, name = sys.modules.get(fn.__module__), fn.__name__
    told: set[tuple[object, int]] = set()

    @functools.wraps(fn)
    def call(*args: Any, **kwargs: Any) -> Any:
        student = getattr(module, name, fn) if module else fn
        try:
            return student(*args, **kwargs)
        except NotImplementedError as exc:
            ref = pkgutil.resolve_name(fn.__kit_reference__)
            cell = _cell()
            if cell not in told:
                told.add(cell)
                print(_not_written(name, exc) + "; " + USING_REFERENCE)
            return ref(*args, **kwargs)

    return call


def _not_written(name: str, exc: NotImplementedError) -> str:
    """The stub's own message (it names the stub: this one, or one it calls),
    else a plain one."""
    why = str(exc).strip()
    if " is not written yet: " in why:
        return why
    return f"`{name}` is not written yet: " + (why or "it raises NotImplementedError")


def sliders(
    plot: Callable[..., Any], **ranges: tuple[float, float, float, float]
) -> None:
    """Draw ``plot(**values)`` with one slider per ``(min, max, step, value)``.

    Once, at the given values, when ipywidgets is missing or in fast or
    static mode (``KIT_FAST=1``, ``KIT_STATIC=1``).
    With sliders, an error in ``plot`` prints its traceback from ``plot``
    down (the student's code), never the frames of ipywidgets around it.
    """
    try:
        import ipywidgets as widgets
    except ImportError:  # no widgets: one static plot
        widgets = None
    start = {name: r[3] for name, r in ranges.items()}
    if widgets is None or STATIC:
        plot(**start)
        return
    controls = {
        name: widgets.FloatSlider(
            min=a, max=b, step=s, value=v, continuous_update=False
        )
        for name, (a, b, s, v) in ranges.items()
    }

    @functools.wraps(plot)
    def redraw(**values: float) -> None:
        _REDRAWS[0] += 1  # a new output: a stub says so again
        try:
            plot(**values)
        except Exception as exc:  # shown, without ipywidgets' frames
            tb = exc.__traceback__.tb_next if exc.__traceback__ else None
            traceback.print_exception(type(exc), exc, tb, file=sys.stdout)

    widgets.interact(redraw, **controls)


def show(fig: Figure) -> None:
    """Display a Matplotlib Figure made without pyplot (kit.report's figures)."""
    from IPython.display import Image, display

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    display(Image(buf.getvalue()))
