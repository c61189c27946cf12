"""Progress bars for long runs, from tqdm: done/total, rate, ETA and the run's running figure.

On a terminal a tqdm bar redraws in place; where the output is not a terminal (a CI log, a
file, a pipe) the same tqdm meter is written as a plain line every `every_s` seconds and at
the end, so a log holds readable lines instead of carriage returns. Every long run reports
through one of these: `evaluate` (benchmark, cost), `generate_dataset`, the CMA-ES search,
training and the replay export (the last three from the command line).

    progress = Progress("episodes", "successes")
    progress(done, total, successes, elapsed_s)     # the call evaluate() and generate_dataset() make
"""
from __future__ import annotations

import sys
import time

from tqdm import tqdm


class Progress:
    """Call as progress(done, total, value, elapsed_s=None): `value` is the running figure, shown as
    '<value> <figure>' (figure 'successes': '23 successes'; a float is shown with `fmt`).

    label: what is counted (episodes, generations, epochs, frames). stream: default sys.stderr.
    every_s: seconds between plain lines where the stream is not a terminal. The bar closes itself
    when done reaches total; close() ends it early (a search stopped by its evaluation budget)."""

    def __init__(self, label: str = "episodes", figure: str = "successes", stream=None, every_s: float = 10.0,
                 fmt: str = "{:g}"):
        self.label, self.figure, self.fmt = label, figure, fmt
        self.stream = stream if stream is not None else sys.stderr
        self.every_s = float(every_s)
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._bar = None
        self._t0 = None
        self._last = -float("inf")
        self._pending = None
        self.line = ""          # the last plain line written (not on a terminal)

    def _postfix(self, value) -> str:
        if value is None:
            return ""
        text = self.fmt.format(value) if isinstance(value, float) else str(value)
        return f"{text} {self.figure}" if self.figure else text

    def __call__(self, done: int, total: int | None, value=None, elapsed: float | None = None) -> None:
        now = time.monotonic()
        if self._t0 is None:
            self._t0 = now - (elapsed or 0.0)
        elapsed = now - self._t0 if elapsed is None else float(elapsed)
        postfix = self._postfix(value)
        finished = total is not None and done >= total
        if self.tty:
            if self._bar is None:
                self._bar = tqdm(total=total, unit=f" {self.label}", file=self.stream, dynamic_ncols=True,
                                 initial=0, leave=True)
            self._bar.total = total
            self._bar.set_postfix_str(postfix, refresh=False)
            self._bar.update(done - self._bar.n)
            if finished:
                self.close()
            return
        self._pending = (done, total, postfix, elapsed)
        if not finished and done > 0 and now - self._last < self.every_s:
            return
        self._last = now
        self._print_line()

    def _print_line(self) -> None:
        done, total, postfix, elapsed = self._pending
        self._pending = None
        self.line = tqdm.format_meter(n=done, total=total, elapsed=elapsed, ncols=100, unit=f" {self.label}",
                                      postfix=postfix or None, ascii=True)
        print(self.line, file=self.stream, flush=True)

    def write(self, line: str) -> None:
        """Print `line` above the bar (a generation's or an epoch's details) without breaking it."""
        if self._bar is not None:
            self._bar.write(line, file=self.stream)
        else:
            print(line, file=self.stream, flush=True)

    def close(self) -> None:
        if self._pending is not None:          # the last state, where it was not written yet
            self._print_line()
        if self._bar is not None:
            self._bar.close()
            self._bar = None
