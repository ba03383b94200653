"""A progress bar over the steps of a reduction, drawn on stderr only when it is a terminal."""

from __future__ import annotations

import sys
from contextlib import contextmanager


class Steps:
    """Counts named steps; ``step("factorise K_ii")`` ends the step before (if any) and
    starts the next one."""

    def __init__(self, progress=None, task=None):
        self._progress, self._task = progress, task
        self._started = False

    def step(self, description: str) -> None:
        if self._progress is not None:
            if self._started:
                self._progress.advance(self._task)
            self._progress.update(self._task, description=description)
        self._started = True

    def finish(self) -> None:
        if self._progress is not None and self._started:
            self._progress.advance(self._task)
            self._started = False


@contextmanager
def steps(total: int, title: str, show: bool | None = None):
    """Yield a :class:`Steps` over ``total`` steps; a rich progress bar on stderr if
    ``show`` (default: stderr is a terminal), else nothing is drawn."""
    if show is None:
        show = sys.stderr.isatty()
    if not show:
        yield Steps()
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(TextColumn(f"{title}: " + "{task.description}"), BarColumn(),
                  TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                  console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task("start", total=total)
        st = Steps(bar, task)
        yield st
        st.finish()
