"""samara: steady autorotation of bodies that fall spinning (maple-seed wings,
samara-wing decelerators, ...), each model one CasADi graph of its
equilibrium r(x, p) = 0: solve, continue, sweep, optimise, differentiate.

Exit codes: 0 success (converged), 2 bad input (one line on stderr naming
the file, the key and what was expected), 3 not converged or incomplete
(the JSON, if asked for, is still printed) or an output that could not be
written, 130 interrupted (Ctrl-C; what was computed is kept).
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
  3    not converged or incomplete (the JSON, if asked for, is still printed), or an
       output could not be written (a full disk, a file-size limit: one line naming it)
  130  interrupted (Ctrl-C): what was computed is kept, and the message says where
"""


class _Parser(argparse.ArgumentParser):
    """argparse's parser, except that help or a version that cannot be written is an error (argparse
    ignores the failed write and exits 0: ``samara fit -h > /dev/full`` said nothing and succeeded)."""

    def _print_message(self, message, file=None):
        if not message:
            return
        if file is None and sys.stdout is None:     # help or a version to a closed stdout (``>&-``)
            import errno

            raise OSError(errno.EBADF, "it is closed")
        file = file or sys.stderr
        if file is sys.stderr:
            super()._print_message(message, file)
            return
        file.write(message)
        file.flush()


    def error(self, message):
        """One line (argparse printed its usage first: three to six lines for one mistake)."""
        self.exit(2, f"{self.prog}: error: {message} ({self.prog} --help lists the options)\n")


class _StoreOnce(argparse._StoreAction):
    """An option that takes one value, refused when it is given twice: ``--tol 1e-8 --tol 1e-9``,
    ``--out a.csv --out b.csv`` or ``--mass "0.4 g" --mass "0.5 g"`` ran with the last (exit 0), the
    first silently dropped. Repeatable options (``--set``, ``--grid``, ...) append and are not these."""

    def __call__(self, parser, namespace, values, option_string=None):
        seen = self.__dict__.setdefault("_seen", {})
        if id(namespace) in seen:
            parser.error(f"{option_string}: one value; it is given twice ({seen[id(namespace)]!r} and {values!r})")
        seen[id(namespace)] = values
        super().__call__(parser, namespace, values, option_string)


def parser(command: str | None = None) -> argparse.ArgumentParser:
    """The whole command line; for a known ``command`` only its own module is imported and registered
    (importing every command's module is a tenth of a seed-001 solve)."""
    from .. import __version__

    ap = _Parser(prog="samara", description=__doc__.split("\n\n")[0], epilog=EPILOG,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=f"samara {__version__}")
    _log_options(ap, argparse.SUPPRESS)
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    from .commands import register
    register(sub, command)
    for p in sub.choices.values():       # every command: progress on a terminal unless told not to
        for a in p._actions:             # an option of one value given twice: argparse kept the last silently
            if type(a) is argparse._StoreAction and a.option_strings:
                a.__class__ = _StoreOnce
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
        self.failed = None            # the OSError that stopped output (not a closed pipe)

    closed = False                    # started with no stdout at all (``samara ... >&-``)

    def write(self, text):
        if self.bar.active:
            self.bar.close()
        if self.closed and text and not self.broken:
            import errno

            self._broke(OSError(errno.EBADF, "it is closed"))
        if self.broken:
            return len(text)
        try:
            return self.stream.write(text)
        except BrokenPipeError:
            self._broke()
            return len(text)
        except OSError as exc:        # a full device (> /dev/full), a file-size limit
            self._broke(exc)
            return len(text)

    def flush(self):
        if self.broken:
            return
        try:
            self.stream.flush()
        except BrokenPipeError:
            self._broke()
        except OSError as exc:
            self._broke(exc)

    def _broke(self, exc=None):
        import os

        self.broken = True
        self.failed = self.failed or exc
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


def _file_with_slash(argv):
    """An argument naming a file with a trailing '/' (``case.yaml/``): the system refuses it (not a
    directory), but Python's paths drop the '/' and the file was read; one line, exit 2."""
    import os

    for a in argv:
        v = a.split("=", 1)[1] if a.startswith("--") and "=" in a else a
        if len(v) > 1 and v.endswith("/") and os.path.isfile(v.rstrip("/")):
            print(f"samara: error: {v}: a file named without a trailing '/' (it is a file, not a folder)",
                  file=sys.stderr)
            return True
    return False


def _control_characters(argv):
    """An argument with a control, line-break or invisible format character (a case file refuses them by
    code point): '0.35\\ng' was read as 0.35 g, a tab as a space. One line naming the option, exit 2."""
    import re
    import unicodedata

    from ..core.yamlread import _LINE_OR_FORMAT, CONTROL_CHARACTERS

    # surrogates (a file name's bytes not UTF-8, escaped) are left to the check that names them as such
    bad = re.compile(f"[{CONTROL_CHARACTERS}\t]|{_LINE_OR_FORMAT.pattern}")
    for k, a in enumerate(argv):
        m = bad.search(a)
        if m is None:
            continue
        opt = a.split("=", 1)[0] if a.startswith("--") else (argv[k - 1] if k and argv[k - 1].startswith("-")
                                                              else f"argument {k + 1}")
        print(f"samara: error: {opt}: text without control characters or line breaks; "
              f"U+{ord(m.group()):04X} ({unicodedata.name(m.group(), 'a control character')}) at character "
              f"{m.start() + 1} of {a!r}", file=sys.stderr)
        return True
    return False


def _empty_values(argv):
    """An option given an empty value (``--x ''``, ``--where=``): it was taken as the option left out,
    exit 0. One line, exit 2."""
    for k, a in enumerate(argv):
        if a.startswith("--") and "=" in a and not a.split("=", 1)[1].strip():
            opt = a.split("=", 1)[0]
        elif not a.strip() and k and argv[k - 1].startswith("-") and argv[k - 1] not in ("-", "--"):
            opt = argv[k - 1]
        else:
            continue
        print(f"samara: error: {opt}: a value; it is empty", file=sys.stderr)
        return True
    return False


def main(argv=None) -> int:
    entry = argv is None        # the process's own command (console script, python -m), not a caller's
    argv = _negative_values(sys.argv[1:] if argv is None else list(argv))
    if _file_with_slash(argv) or _control_characters(argv) or _empty_values(argv):
        return 2
    ap = parser(argv[0] if argv else None)
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:          # -h, --version or a usage error: argparse has written and exits
        if exc.code not in (0, None):
            raise
        try:
            sys.stdout.flush()
        except OSError as write_error:  # help to a full device or a closed pipe said nothing
            return _stdout_failed(write_error)
        raise
    except OSError as write_error:
        return _stdout_failed(write_error)
    from contextlib import redirect_stderr, redirect_stdout

    from ..numerics.errors import SamaraError
    from ..numerics.interrupt import deferred_interrupt
    from .common import EXIT_NOT_CONVERGED, refuse_unicode_digits
    from .logs import CasadiToLog, configured
    from .outputs import is_write_error, release, take_outputs

    verbose, quiet = getattr(args, "verbose", 0), getattr(args, "quiet", False)
    if quiet:
        args.no_progress = True
    locks, journals, outputs = [], [], []
    import os

    closed = sys.stdout is None           # started with stdout closed: an AttributeError traceback on None
    for stream in (sys.stdout, sys.stderr):   # a non-UTF-8 locale: 'é' of a path was a UnicodeEncodeError
        try:
            if stream is not None and (stream.encoding or "").lower().replace("-", "") != "utf8":
                stream.reconfigure(errors="backslashreplace")
        except (AttributeError, ValueError, OSError):
            pass
    if sys.stderr is None:                # nowhere to say anything; the exit code still tells
        sys.stderr = open(os.devnull, "w")
    out = _Stdout(sys.stdout if not closed else open(os.devnull, "w"), _NoBar())
    out.closed = closed
    err = CasadiToLog(sys.stderr)
    code = None
    with redirect_stdout(out), redirect_stderr(err), configured(verbose, quiet, stream=sys.stderr) as logs, \
            deferred_interrupt():
        try:
            refuse_unicode_digits(argv)
            if quiet and verbose:          # errors only, and more messages: quiet won silently
                raise InputError("--quiet and --verbose: one log level, not both")
            # outputs not inputs, writable, locked: before the start-up, so a second run waits for nothing
            locks, journals, outputs = take_outputs(_subparser(ap, args.command), args)
            from ..numerics import single_threaded_blas
            from .progress import Bar

            single_threaded_blas()
            out.bar = logs.bar = args.progress = Bar(args=args)
            code = args.func(args)
        except (SamaraError, InputError) as exc:     # the exit code by the error's class (common.exit_code)
            out.bar.close()
            code = exit_code(exc)
            if code == EXIT_INPUT:     # a bad drop after good ones left the journal of a refused run
                _remove_journals(journals)
            try:
                print(f"samara: {'error: ' if code == EXIT_INPUT else ''}{_one_line(exc)}", file=sys.stderr)
            except OSError:            # stderr to a full device: the exit code still says it (it was 1)
                pass
        except KeyboardInterrupt:
            out.bar.close()
            print("samara: interrupted", file=sys.stderr)
            code = EXIT_INTERRUPTED
        except OSError as exc:
            if not is_write_error(exc):
                raise
            out.bar.close()
            _remove_journals(journals)     # a journal this run began is not left behind half-written
            name = exc.filename or (" or ".join(outputs) if outputs else "an output file")
            print(f"samara: error: could not write {name}: {exc.strerror or exc}; nothing was kept",
                  file=sys.stderr)
            code = EXIT_NOT_CONVERGED
        finally:
            out.bar.close()
            release(locks)
            from ..numerics.interrupt import final, requested

            if entry:
                final()
            if requested() and code == 0:      # Ctrl-C after the last check: the work was done
                # still 130, as every Ctrl-C (docs/limits.md's exit codes): a script learns it was interrupted
                print("samara: interrupted after the results were complete: they are written in full",
                      file=sys.stderr)
                code = EXIT_INTERRUPTED
        out.flush()
        try:
            err.flush()
        except OSError:                # stderr on a full device (line-buffered, not PYTHONUNBUFFERED): its
            pass                       # lines are lost; the exit code still says what happened
        if out.failed is not None:
            print(f"samara: error: could not write the standard output: {out.failed.strerror or out.failed}",
                  file=sys.stderr)
            code = code if code else EXIT_NOT_CONVERGED
    try:
        sys.stderr.flush()
    except (OSError, ValueError):   # stderr on a full device: Python's own flush at exit made the code 120
        sys.stderr = open(os.devnull, "w")
    return code


def _remove_journals(journals):
    """The journals (``OUT.parts``, ``OUT.tmp``) this run began: what a refused or failed run must not leave."""
    import shutil

    for j in journals:
        if j.is_dir() and not j.is_symlink():
            shutil.rmtree(j, ignore_errors=True)
        elif j.is_file():
            j.unlink()


def _stdout_failed(exc) -> int:
    """The standard output could not be written before a command ran (its help, to a full device)."""
    import os

    from .common import EXIT_NOT_CONVERGED

    try:
        sys.stdout = open(os.devnull, "w")      # nothing more is tried at exit
    except OSError:
        pass
    print(f"samara: error: could not write the standard output: {exc.strerror or exc}", file=sys.stderr)
    return EXIT_NOT_CONVERGED


def _one_line(exc) -> str:
    """The message on one line: a newline or a control character in a file name or a value is shown
    escaped (a name like 'a<newline>b.csv' made a two-line refusal)."""
    return "".join(ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii") for ch in str(exc))


class _NoBar:
    active = False

    def close(self):
        pass


def _subparser(ap, command):
    for a in ap._actions:
        if isinstance(a, argparse._SubParsersAction):
            return a.choices[command]
    raise KeyError(command)


if __name__ == "__main__":
    sys.exit(main())
