"""Progress bars from tqdm: done/total, rate, ETA and the running figure; plain lines off a terminal."""
import fcntl
import io
import os
import re
import select
import struct
import termios

from lacectl.run.progress import Progress


def test_off_a_terminal_it_writes_plain_lines_with_the_figure():
    out = io.StringIO()
    p = Progress("episodes", "successes", stream=out, every_s=0)
    for done in range(1, 5):
        p(done, 4, done - 1, 0.5 * done)
    lines = out.getvalue().splitlines()
    assert len(lines) == 4 and "\r" not in out.getvalue()
    assert re.search(r"2/4 \[00:01<00:01,\s+2\.00 episodes/s, 1 successes\]", lines[1]), lines[1]
    assert lines[-1].startswith("100%") and "4/4" in lines[-1] and "3 successes" in lines[-1]


def test_off_a_terminal_lines_are_spaced_but_the_last_state_is_written():
    out = io.StringIO()
    p = Progress("generations", "best fitness", stream=out, every_s=1e9)
    for gen in range(1, 6):
        p(gen, 10, 1.0 / gen)
    assert len(out.getvalue().splitlines()) == 1          # the first, then nothing within every_s
    p.close()                                             # a search stopped early: its last state
    last = out.getvalue().splitlines()[-1]
    assert "5/10" in last and "0.2 best fitness" in last


def test_on_a_terminal_it_is_a_tqdm_bar_redrawn_in_place():
    master, slave = os.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0))     # a 120-column terminal
    tty = os.fdopen(slave, "w")
    try:
        p = Progress("epochs", "best validation loss", stream=tty, fmt="{:.3g}")
        assert p.tty
        for epoch in range(1, 4):
            p(epoch, 3, 0.5 / epoch)
        tty.flush()
        text = b""
        while select.select([master], [], [], 0.5)[0]:      # everything written so far
            text += os.read(master, 1 << 16)
        text = text.decode()
    finally:
        tty.close()
        os.close(master)
    assert "\r" in text and "3/3" in text and "epochs/s" in text and "0.167 best validation loss" in text
