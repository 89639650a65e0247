"""Progress of long steps, with tqdm: a bar widget in a notebook, a bar on a terminal, a few lines
in a log, and nothing at all for work that ends within the delay.

Every long step of the package reports through :func:`progress_bar` (the derivation's tasks,
sequential or parallel; the benchmarks' stages), so that none runs for minutes without a word.
"""

from __future__ import annotations

import sys

from tqdm.auto import tqdm

SHOW_AFTER_S = 2.0  # quick work prints nothing


def progress_bar(total: int | None, label: str, enabled: bool = True, delay: float | None = None, unit: str = "task"):
    """A tqdm bar of ``total`` steps called ``label``, shown once the work has taken ``delay``
    seconds (``enabled=False``: never). Use it as a context manager and call ``advance_to(bar, done)``
    or ``bar.update(1)``.

    Parameters
    ----------
    total : int or None
        How many steps the work has (None: unknown, the bar counts).
    label : str
        What the work is, e.g. ``"parfor (trigsimp)"``.
    enabled : bool
        False shows nothing (benchmarks, tests).
    delay : float, optional
        Seconds before the bar appears (default :data:`SHOW_AFTER_S`).
    unit : str
        What a step is called.

    Returns
    -------
    tqdm.auto.tqdm
        The bar (on stderr; in a notebook, a widget).

    Examples
    --------
    >>> with progress_bar(3, "demo", delay=60) as bar:  # quick work: nothing is shown
    ...     advance_to(bar, 3)
    >>> bar.n
    3
    """
    interactive = getattr(sys.stderr, "isatty", lambda: False)()
    in_notebook = tqdm.__module__ == "tqdm.notebook"  # what tqdm.auto chose: a widget, closed when done
    return tqdm(total=total, desc=label, unit=unit, disable=not enabled,
                delay=SHOW_AFTER_S if delay is None else delay, file=sys.stderr,
                mininterval=0.2 if interactive or in_notebook else 15.0, dynamic_ncols=True, leave=not in_notebook)


def advance_to(bar, done: int):
    """Set ``bar`` to ``done`` steps (runners know how many are done, not how many more)."""
    if done > bar.n:
        bar.update(done - bar.n)


__all__ = ["advance_to", "progress_bar", "SHOW_AFTER_S"]
