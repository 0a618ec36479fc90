"""samara: steady autorotation of bodies that fall spinning (maple-seed wings,
samara-wing decelerators, ...), each model one CasADi graph of its
equilibrium r(x, p) = 0: solve, continue, sweep, optimise, differentiate.

Exit codes: 0 success (converged), 2 bad input (one line on stderr naming
the file, the key and what was expected), 3 not converged or incomplete
(the JSON, if asked for, is still printed), 130 interrupted (Ctrl-C; what
was computed is kept).
"""
from __future__ import annotations

import argparse
import re
import sys

from .common import EXIT_INPUT, EXIT_INTERRUPTED, InputError, exit_code

EPILOG = """examples:
  samara solve cases/seed001/acer_palmatum_printed.yaml
  samara solve cases/seed001/acer_palmatum.yaml --set mass="0.36 g" --json
  samara show cases/decelerator/test6.yaml
  samara continue cases/seed001/acer_palmatum_printed.yaml --param mass --to "0.45 g" --out mass.csv
  samara plot mass.csv --out mass.pdf
  samara sweep cases/seed001/acer_palmatum_printed.yaml --grid "mass=0.30 g:0.38 g:9" --out sweep.parquet
  samara validate cases/seed001/

every value takes a unit ("0.45 g", "36.8 mm", "7 deg"); `samara COMMAND --help`
describes a command. Progress bars show on a terminal only (--no-progress).
Log levels, before or after COMMAND: warnings by default, -v what each step
does, -vv everything (CasADi's own messages too), --quiet errors only.

exit codes:
  0    success (converged)
  2    bad input: one line on stderr naming the file, the key and what was expected
  3    not converged or incomplete (the JSON, if asked for, is still printed)
  130  interrupted (Ctrl-C): what was computed is kept, and the message says where
"""


def parser(command: str | None = None) -> argparse.ArgumentParser:
    """The whole command line; for a known ``command`` only its own module is imported and registered
    (importing every command's module is a tenth of a seed-001 solve)."""
    from .. import __version__

    ap = argparse.ArgumentParser(prog="samara", description=__doc__.split("\n\n")[0], epilog=EPILOG,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=f"samara {__version__}")
    _log_options(ap, argparse.SUPPRESS)
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    from .commands import register
    register(sub, command)
    for p in sub.choices.values():       # every command: progress on a terminal unless told not to
        if not any("--no-progress" in a.option_strings for a in p._actions):
            p.add_argument("--no-progress", action="store_true", help="no progress bar (it shows on a terminal only)")
        _log_options(p, argparse.SUPPRESS)
    return ap


def _log_options(p, default):
    """-v / --quiet, on the command line before or after the command (SUPPRESS: the one given wins)."""
    g = p.add_argument_group("log level")
    g.add_argument("-v", "--verbose", action="count", default=default,
                   help="more messages on stderr: -v what each step does, -vv everything (CasADi's too)")
    g.add_argument("-q", "--quiet", action="store_true", default=default,
                   help="errors only on stderr (no warnings, no progress bar)")


class _Stdout:
    """stdout for a command: the progress bar is cleared before anything is printed,
    and a closed pipe (``samara ... | head``) discards the rest of the output
    without changing the command's exit code."""

    def __init__(self, stream, bar):
        self.stream, self.bar, self.broken = stream, bar, False

    def write(self, text):
        if self.bar.active:
            self.bar.close()
        if self.broken:
            return len(text)
        try:
            return self.stream.write(text)
        except BrokenPipeError:
            self._broke()
            return len(text)

    def flush(self):
        if self.broken:
            return
        try:
            self.stream.flush()
        except BrokenPipeError:
            self._broke()

    def _broke(self):
        import os

        self.broken = True
        try:   # the interpreter's last flush of stdout must not fail again
            fd = self.stream.fileno()
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, fd)
            os.close(devnull)
        except (AttributeError, OSError, ValueError):
            pass

    def __getattr__(self, name):
        return getattr(self.stream, name)


def _negative_values(argv):
    """``--omega -0.9:0.9:19`` as ``--omega=-0.9:0.9:19``: argparse takes a value that starts
    with '-' and is not a plain number for an option."""
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if (a.startswith("--") and "=" not in a and i + 1 < len(argv)
                and re.match(r"^-(\d|\.\d)", argv[i + 1])):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def main(argv=None) -> int:
    argv = _negative_values(sys.argv[1:] if argv is None else list(argv))
    ap = parser(argv[0] if argv else None)
    args = ap.parse_args(argv)
    from contextlib import redirect_stdout

    from ..numerics.errors import SamaraError
    from ..numerics.interrupt import deferred_interrupt
    from ..numerics import single_threaded_blas
    from .progress import Bar

    from contextlib import redirect_stderr

    from .logs import CasadiToLog, configured

    single_threaded_blas()
    verbose, quiet = getattr(args, "verbose", 0), getattr(args, "quiet", False)
    if quiet:
        args.no_progress = True
    bar = Bar(args=args)
    args.progress = bar
    out = _Stdout(sys.stdout, bar)
    err = CasadiToLog(sys.stderr)
    with redirect_stdout(out), redirect_stderr(err), configured(verbose, quiet, stream=sys.stderr, bar=bar), \
            deferred_interrupt():
        try:
            code = args.func(args)
        except (SamaraError, InputError) as exc:     # the exit code by the error's class: EXIT_CODES
            bar.close()
            code = exit_code(exc)
            print(f"samara: {'error: ' if code == EXIT_INPUT else ''}{exc}", file=sys.stderr)
        except KeyboardInterrupt:
            bar.close()
            print("samara: interrupted", file=sys.stderr)
            code = EXIT_INTERRUPTED
        finally:
            bar.close()
        out.flush()
        err.flush()
    return code


if __name__ == "__main__":
    sys.exit(main())
