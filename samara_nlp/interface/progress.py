"""Progress bars for the ``samara`` command (tqdm), on a terminal only.

:class:`Bar` is the callback the library's long calls take
(:mod:`samara_nlp.core.progress`): one tqdm bar per stage on stderr,
showing what runs, how far, the rate and an ETA where the total is known.
It draws nothing unless stderr is a terminal, so pipes, logs and captured
output never see a carriage return; ``--no-progress`` turns it off on a
terminal too.
"""
from __future__ import annotations

import sys
import time


def wanted(args=None, stream=None) -> bool:
    """A bar on a terminal unless the command was given ``--no-progress``."""
    stream = stream or sys.stderr
    if args is not None and getattr(args, "no_progress", False):
        return False
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


class Bar:
    """``progress(stage, done, total, note)`` -> a tqdm bar per stage on a terminal."""

    def __init__(self, enabled=None, stream=None, args=None):
        self.stream = stream or sys.stderr
        self.enabled = wanted(args, self.stream) if enabled is None else bool(enabled)
        self._bar = None
        self._stage = None
        self._total = None
        self._last_note = ""
        self._shown = 0.0
        self.events = 0

    @property
    def active(self) -> bool:
        return self._bar is not None

    def __call__(self, stage, done=None, total=None, note=""):
        self.events += 1
        if not self.enabled:
            return
        from tqdm import tqdm

        if stage != self._stage or total != self._total:
            self.close()
            self._stage, self._total = stage, total
            fmt = ("{desc}: {percentage:3.0f}%|{bar:20}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}]{postfix}"
                   if total else "{desc}: {elapsed}{postfix}")
            self._bar = tqdm(total=total, desc=stage, file=self.stream, leave=False, ncols=self._size()[0], nrows=self._size()[1],
                             bar_format=fmt, mininterval=0.2, smoothing=0.1)
            self._shown = 0.0
        bar = self._bar
        if done is not None and total:
            bar.n = min(done, total)
        if note != self._last_note:
            bar.set_postfix_str(note, refresh=False)
            self._last_note = note
        now = time.monotonic()
        if now - self._shown >= 0.1 or (total and done is not None and done >= total):
            bar.refresh()
            self._shown = now

    def _size(self):
        """The terminal's columns and rows; a fresh pseudo-terminal reports 0 x 0, with
        which tqdm draws nothing at all: then 100 x 24."""
        import os

        try:
            size = os.get_terminal_size(self.stream.fileno())
            cols, rows = size.columns, size.lines
        except (AttributeError, OSError, ValueError):
            cols = rows = 0
        return (cols if cols >= 40 else 100), (rows if rows >= 5 else 24)

    def close(self):
        if self._bar is not None:
            self._bar.close()
        self._bar = None
        self._stage = self._total = None
        self._last_note = ""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class Ticker:
    """A bar over an iterable the interface itself loops over (e.g. many trajectory files)."""

    def __init__(self, items, stage, bar: Bar):
        self.items, self.stage, self.bar = list(items), stage, bar

    def __iter__(self):
        n = len(self.items)
        t0 = time.perf_counter()
        for k, item in enumerate(self.items):
            self.bar(self.stage, k, n, str(getattr(item, "name", item)))
            yield item
        self.bar(self.stage, n, n, f"{time.perf_counter() - t0:.1f} s")


__all__ = ["Bar", "Ticker", "wanted"]
