"""Progress of long steps, with tqdm: a bar widget in a notebook, a bar on a terminal, a few lines
in a log, and nothing at all for work that ends within the delay.

Every long step of the package reports through :func:`progress_bar` (the derivation's tasks,
sequential or parallel; the demo's study), so that none runs for minutes without a word. The bar
itself is made only once the work has taken :data:`SHOW_AFTER_S` (tqdm's notebook widget would
otherwise appear, and stay in the notebook's metadata, for every quick derivation).
"""

from __future__ import annotations

import sys
import time

from tqdm.auto import tqdm

SHOW_AFTER_S = 2.0  # quick work prints nothing


class LazyBar:
    """A tqdm bar that comes into being only after ``delay`` seconds of work (see :func:`progress_bar`).

    So quick work, and the lessons' stored outputs, show no bar at all.

    Parameters
    ----------
    total : int or None
        Steps in all (None: unknown).
    label : str
        What the bar says.
    enabled : bool
        False never shows a bar.
    delay : float
        Seconds of work before it appears.
    unit : str
        What a step is.

    Examples
    --------
    >>> bar = LazyBar(10, "tasks", enabled=True, delay=60.0, unit="task")
    >>> bar.update(4); bar.n
    4
    >>> bar.close()
    """

    def __init__(self, total: int | None, label: str, enabled: bool, delay: float, unit: str):
        self.total, self.label, self.enabled, self.delay, self.unit = total, label, enabled, delay, unit
        self.n, self.postfix = 0, ""
        self._start, self._bar = time.monotonic(), None

    def _shown(self):
        if self._bar is None and self.enabled and time.monotonic() - self._start >= self.delay:
            interactive = getattr(sys.stderr, "isatty", lambda: False)()
            in_notebook = tqdm.__module__ == "tqdm.notebook"  # what tqdm.auto chose: a widget, closed when done
            self._bar = tqdm(total=self.total, desc=self.label, unit=self.unit, initial=self.n, file=sys.stderr,
                             mininterval=0.2 if interactive or in_notebook else 15.0, dynamic_ncols=True,
                             leave=not in_notebook, postfix=self.postfix or None)
        return self._bar

    def update(self, steps: int = 1):
        self.n += steps
        if self._bar is not None:
            self._bar.update(steps)
        else:
            self._shown()  # made now if it is time, starting at self.n

    def set_postfix_str(self, text: str, refresh: bool = True):
        self.postfix = text
        bar = self._shown()
        if bar is not None:
            bar.set_postfix_str(text, refresh=refresh)

    def write(self, line: str):
        """Print ``line`` above the bar (or plainly while there is none)."""
        if self._bar is not None:
            self._bar.write(line)
        else:
            print(line, flush=True)

    def close(self):
        if self._bar is not None:
            self._bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def progress_bar(total: int | None, label: str, enabled: bool = True, delay: float | None = None,
                 unit: str = "task") -> LazyBar:
    """A progress bar of ``total`` steps called ``label``, made (with tqdm) only once the work has
    taken ``delay`` seconds; ``enabled=False``: never. Use it as a context manager and call
    ``advance_to(bar, done)`` or ``bar.update(1)``.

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
    LazyBar
        On stderr; in a notebook, tqdm's widget.

    Examples
    --------
    >>> with progress_bar(3, "demo") as bar:  # quick work: nothing is shown
    ...     advance_to(bar, 3)
    >>> bar.n
    3
    """
    return LazyBar(total, label, enabled, SHOW_AFTER_S if delay is None else delay, unit)


def advance_to(bar, done: int):
    """Set a bar to ``done`` steps (runners know how many are done, not how many more).

    Parameters
    ----------
    bar : LazyBar
        From :func:`progress_bar`.
    done : int
        Steps done so far.

    Returns
    -------
    None

    Examples
    --------
    >>> with progress_bar(3, "demo") as bar:
    ...     advance_to(bar, 2)
    >>> bar.n
    2
    """
    if done > bar.n:
        bar.update(done - bar.n)


__all__ = ["advance_to", "LazyBar", "progress_bar", "SHOW_AFTER_S"]
