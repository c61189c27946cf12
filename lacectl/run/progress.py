"""A one-line progress report for long runs: done, successes, rate and ETA."""
from __future__ import annotations

import sys
import time


class Progress:
    """Call as progress(done, total, successes, elapsed_s); redraws in place on a terminal,
    prints a line every `every_s` seconds (and at the end) otherwise, as in CI logs."""

    def __init__(self, label: str = "episodes", stream=None, every_s: float = 10.0, width: int = 24):
        self.label, self.stream, self.every_s, self.width = label, stream or sys.stderr, every_s, width
        self._last = -1e9

    def __call__(self, done: int, total: int, successes: int, elapsed: float) -> None:
        tty = self.stream.isatty()
        now = time.monotonic()
        if not tty and done < total and now - self._last < self.every_s:
            return
        self._last = now
        rate = done / elapsed if elapsed > 0 else 0.0
        eta = (total - done) / rate if rate > 0 else float("nan")
        fill = int(self.width * done / max(total, 1))
        bar = "#" * fill + "." * (self.width - fill)
        line = (f"[{bar}] {done}/{total} {self.label} | {successes} successes | "
                f"{rate:.2f}/s | ETA {eta:.0f} s")
        end = "\n" if (not tty or done == total) else ""
        print(("\r" if tty else "") + line, end=end, file=self.stream, flush=True)
