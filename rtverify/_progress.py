"""Progress bars that show from the start of a stage.

A stage whose first unit of work takes a while (a worker pool starting, a batch of 256
simulations, a multiprecision certificate) would otherwise sit at "0/N" with a frozen clock
until the first unit finishes. :func:`progress_bar` is a tqdm bar on stderr whose elapsed
time is redrawn every ``tick_s`` seconds by a daemon thread, so the stage visibly runs from
its first second.
"""

from __future__ import annotations

import sys
import threading

from tqdm.auto import tqdm

__all__ = ["progress_bar"]


class _TickingBar(tqdm):
    """tqdm bar redrawn every ``tick_s`` seconds until closed."""

    def __init__(self, *args, tick_s: float = 1.0, **kwargs):
        super().__init__(*args, **kwargs)
        self._stop = threading.Event()
        if not self.disable:
            self.refresh()
            threading.Thread(target=self._tick, args=(tick_s,), daemon=True,
                             name="progress-tick").start()

    def _tick(self, tick_s: float) -> None:
        while not self._stop.wait(tick_s):
            try:
                self.refresh()
            except Exception:       # a closed stream at interpreter exit: stop quietly
                return

    def close(self):
        stop = getattr(self, "_stop", None)
        if stop is not None:
            stop.set()
        super().close()


def progress_bar(total: int, desc: str, *, enabled: bool = True, unit: str = "it",
                 tick_s: float = 1.0):
    """A progress bar on stderr, drawn at once and ticking every ``tick_s`` seconds.

    Parameters
    ----------
    total : int
        Units of work in the stage.
    desc : str
        Stage name shown left of the bar.
    enabled : bool
        False gives a disabled bar (no output, no thread).
    unit : str
        Name of one unit ("scenario", "run", ...).
    tick_s : float
        Redraw interval (s).

    Returns
    -------
    tqdm
        Use ``update`` and ``close`` (or ``with``) as for any tqdm bar.
    """
    return _TickingBar(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False,
                       disable=not enabled, tick_s=tick_s)
