"""Progress callbacks: how a long library call says what it is doing.

A long call (solve, continue, sweep, validation, uncertainty sampling,
multistart optimisation, roots, tracking) takes ``progress=None`` or a
callable ``progress(stage, done, total, note)``:

* ``stage``: what is running, e.g. ``"sweep"``, ``"continue"``, ``"solve"``;
* ``done``, ``total``: how far (``total`` None when it is not known, e.g.
  the methods of a solve chain stop as soon as one converges);
* ``note``: a short text (the case, the method, the parameter value).

The library never draws anything itself and is silent by default (it logs
with :mod:`logging`); the ``samara`` command turns the callbacks into a
progress bar on a terminal (:mod:`samara_nlp.interface.progress`).
:func:`nested` folds an inner call's reports into an outer stage, so that a
validation's bar counts cases while its note says which method is running.
"""
from __future__ import annotations


def report(progress, stage, done=None, total=None, note=""):
    """Call ``progress`` if there is one (the library's only way to show progress)."""
    if progress is not None:
        progress(stage, done, total, note)


def nested(progress, stage, done, total, prefix=""):
    """A callback for an inner call that reports as ``stage`` at ``done``/``total``, its
    own stage and note in the note (None when ``progress`` is None)."""
    if progress is None:
        return None

    def inner(st, d, t, note=""):
        how = f"{st} {d}/{t}" if (d is not None and t) else st
        text = " ".join(s for s in (prefix, how, note) if s)
        progress(stage, done, total, text)

    return inner


__all__ = ["report", "nested"]
