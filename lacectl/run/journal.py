"""What a long run keeps as it goes: an append-only journal, an exclusive lock, and the interrupt that says so.

A Journal is a JSON-lines file: one header line (which run it belongs to), then one line per finished
item, each written by a single write() and fsynced before the run goes on, so a run killed at any
moment (SIGKILL, a power cut) keeps every line it finished. A last line torn by a crash (no newline,
or not JSON) is dropped on reading and cut off before the next append; a bad line before it is a
FileFormatError. A RunLock is an fcntl.flock on a lock file: a second process asking for the same lock
is refused at once, and the kernel releases it when its holder dies, even by SIGKILL, so a stale lock
never blocks. Interrupted is the KeyboardInterrupt a long run re-raises with what it kept; the CLI
prints that as its one line.
"""
from __future__ import annotations

import fcntl
import json
import os
import signal
from pathlib import Path

from lacectl.errors import CheckpointError, FileFormatError, LacectlError

_SIGNALS = {signal.SIGINT, signal.SIGTERM}


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM during a run: `kept` says what the run kept and how to continue it."""

    def __init__(self, kept: str = "", signum: int = signal.SIGINT):
        super().__init__(kept)
        self.kept, self.signum = kept, int(signum)


def interrupted(e: KeyboardInterrupt, kept: str) -> Interrupted:
    """`e` again, now saying what was kept (its signal number carried over)."""
    return Interrupted(kept, getattr(e, "signum", signal.SIGINT))


class RunLockedError(LacectlError, RuntimeError):
    """Another process holds the lock on the output this run would write."""


class RunLock:
    """An exclusive lock on `path` (created where missing, removed on release) for as long as the `with` lasts;
    `what` names what it guards in the refusal (e.g. 'benchmark-results/')."""

    def __init__(self, path, what: str):
        self.path, self.what, self.fd = Path(path), what, None

    def __enter__(self) -> "RunLock":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
                os.close(fd)
                raise RunLockedError(f"{self.what}: another lacectl (pid {holder}) is writing there now (it holds "
                                     f"{self.path}); wait for it to end, or give another --out") from None
            try:                            # the holder before us may have removed the file as we opened it
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self.fd = fd
        return self

    def __exit__(self, *exc) -> None:
        self.path.unlink(missing_ok=True)          # still holding the lock: nobody else is between open and flock
        os.close(self.fd)
        self.fd = None


def read_journal(path, what: str = "journal") -> tuple[dict, list[dict], int]:
    """(header, records, bytes of whole lines) of the journal at `path`; a torn last line is left out."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise FileFormatError(f"{what} {path}: cannot be read ({e.strerror or e})") from e
    lines, good, rows = raw.split(b"\n"), 0, []
    for i, line in enumerate(lines[:-1]):          # the last piece has no newline: torn (or empty)
        try:
            row = json.loads(line)
            if not isinstance(row, dict):
                raise ValueError(f"a {type(row).__name__}, expected an object")
        except ValueError as e:
            if i == len(lines) - 2 and not lines[-1]:
                break                                # the last whole line is cut short: a crash mid-write
            raise FileFormatError(f"{what} {path}: line {i + 1} is not a JSON object ({e})") from e
        rows.append(row)
        good += len(line) + 1
    if not rows:
        raise FileFormatError(f"{what} {path}: no header line (an empty or foreign file)")
    return rows[0], rows[1:], good


class Journal:
    """An append-only journal at `path` for the run `header` describes (plain JSON data).

    resume: continue an existing journal of the same run (its records in `records`); a journal of another run
    is a CheckpointError naming what differs. Without resume, an existing journal is replaced only where
    `finished(records)` says it holds a finished run; an unfinished one is refused (continue it with --resume)."""

    def __init__(self, path, header: dict, *, resume: bool, finished=lambda records: False, what: str = "journal"):
        self.path, self.what = Path(path), what
        self.header = json.loads(json.dumps(header))        # as it reads back
        self.records: list[dict] = []
        good = 0
        if self.path.exists():
            head, records, good = read_journal(self.path, what)
            if resume:
                if head != self.header:
                    raise CheckpointError(f"{what} {self.path}: it belongs to another run "
                                          f"({_differences(head, self.header)}); remove it, or give another --out")
                self.records = records
            elif finished(records):
                good = 0                                      # a finished run's journal: replaced, as its results are
            else:
                raise CheckpointError(f"{what} {self.path}: an unfinished run's journal ({len(records)} records kept); "
                                      f"continue it with --resume, or remove it to start again")
        if good:
            os.truncate(self.path, good)                      # a torn last line goes before the next append
            self.fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        else:
            self.fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_TRUNC, 0o644)
            self.append(self.header)
            dir_fd = os.open(self.path.parent, os.O_RDONLY)   # the new file's name, durable too
            try:
                os.fsync(dir_fd)
            finally:
                os.close(dir_fd)

    def append(self, record: dict) -> None:
        """Write `record` as one line and fsync it; SIGINT/SIGTERM wait until it is on disk."""
        line = (json.dumps(record) + "\n").encode()
        old = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
        try:
            while line:
                line = line[os.write(self.fd, line):]
            os.fsync(self.fd)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)

    def close(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None

    def __enter__(self) -> "Journal":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _differences(old: dict, new: dict) -> str:
    """What differs between two headers, as 'key: was X, now Y' (long values shortened)."""
    def short(v):
        text = json.dumps(v)
        return text if len(text) <= 60 else text[:57] + "..."
    keys = [k for k in {**old, **new} if old.get(k) != new.get(k)]
    return "; ".join(f"{k}: journal {short(old.get(k))}, now {short(new.get(k))}" for k in keys)
