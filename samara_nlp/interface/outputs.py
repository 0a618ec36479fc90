"""Output files of the ``samara`` commands: checked before the work, written atomically.

Every command that writes a file calls :func:`check_writable` for it before
it starts computing, so a directory, an unwritable place or a missing
folder is one line and exit 2, not a traceback after an hour of work. The
file is then written to a temporary file beside it and renamed onto it
(:func:`atomic_path`), so an interrupt or an error leaves either the old
file or the new one, never half of one, and no temporary file.

A sweep's output is also locked while it runs
(:class:`samara_nlp.studies.sweep.lock.OutputLock`), so two runs cannot
write the same file.
"""
from __future__ import annotations

import json
import os
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path

from ..core.errors import CaseError

TABLE_SUFFIXES = (".csv", ".parquet")


def check_writable(path, flag: str, suffixes=None) -> Path:
    """``path`` can be written: not a directory or a special file, its folder exists
    and accepts a new file (tried, then removed). CaseError naming ``flag`` if not."""
    if path is None or str(path).strip() == "":
        raise CaseError(flag, None, "a file name")
    _refuse_odd_name(str(path), flag)
    path = Path(path)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise CaseError(flag, str(path), f"a file name ending in {' or '.join(suffixes)}")
    try:
        st = os.stat(path)
    except (FileNotFoundError, NotADirectoryError):   # the folder checks below name the problem
        st = None
    except OSError as exc:
        raise CaseError(flag, str(path), f"a place a file can be written ({exc.strerror or exc})") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise CaseError(flag, str(path), "a file name, not a directory")
        if not stat.S_ISREG(st.st_mode):
            raise CaseError(flag, str(path), "a regular file (it is a device, FIFO or socket)")
        if not os.access(path, os.W_OK):
            raise CaseError(flag, str(path), "a writable file (permission denied)")
    parent = path.parent if str(path.parent) else Path(".")
    for up in [parent, *parent.parents]:
        if up.exists() and not up.is_dir():
            raise CaseError(flag, str(path), f"a file in a folder ({up} is not a folder)")
    if not parent.exists():
        raise CaseError(flag, str(path), f"a file in an existing folder ({parent} does not exist)")
    bad = next((ch for ch in path.name if ord(ch) < 32 or 127 <= ord(ch) < 160), None)
    if bad is not None:      # 'a<newline>b.csv' was written, and named on two lines ("points written to a")
        raise CaseError(flag, str(path), f"a file name without control characters (it has U+{ord(bad):04X})")
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=parent)
    except OSError as exc:
        raise CaseError(flag, str(path), f"a file in a writable folder ({parent}: {exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)
    return path


def _refuse_odd_name(text, flag):
    """A name the run would write as something else than typed: a trailing '/' (a folder; pathlib drops
    it and wrote the file), a control character (a newline or an escape, likely pasted by accident:
    the file was written under that name), a name that is not UTF-8 (tables and figures carry it)."""
    import unicodedata

    from ..core.yamlread import refuse_name_not_utf8

    if text.endswith(("/", os.sep)) or text.endswith(("/.", "/..")) or text in (".", ".."):
        raise CaseError(flag, text, "a file name, not a folder (it ends in '/')")
    refuse_name_not_utf8(text, f"{flag}: {text}")
    k = next((i for i, ch in enumerate(text) if unicodedata.category(ch) in ("Cc", "Zl", "Zp")), None)
    if k is not None:
        raise CaseError(flag, text, f"a file name without control characters (U+{ord(text[k]):04X} at position "
                        f"{k + 1})")


@contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path`` (same suffix, so writers that go by
    the suffix pick the right format); rename it onto ``path`` when the block
    finishes; remove it if the block fails."""
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix or ".tmp", dir=parent)
    os.close(fd)
    try:
        os.chmod(tmp, umask_mode())      # as open() would make it, not mkstemp's 0600
        yield Path(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, _mode_for(path))        # mkstemp's 0600 would hide the output from the group
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _mode_for(path) -> int:
    """The mode a new file gets from the umask (0666 & ~umask), or the mode of the file replaced."""
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


def write_text(path, text: str):
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text, encoding="utf-8")


def write_json(path, obj, indent=2):
    write_text(path, json.dumps(obj, indent=indent) + "\n")


def table_meta(df, *, case=None, display_units=None, notes=(), units=None, extra=None) -> dict:
    """What a table file says about itself: the schema version, the samara version, the case
    (name, model, file), each column's unit (from its name, :mod:`samara_nlp.core.names`),
    the unit the user typed for a column (``display_units``: figures and echoes show it), notes,
    and a command's own keys (``extra``, e.g. simulate's ``steady_state``)."""
    from .. import __version__
    from ..core.names import SCHEMA_VERSION, unit_of

    meta = {"schema_version": SCHEMA_VERSION, "samara_version": __version__}
    if case is not None:
        meta.update(case=case.name, model=case.model, case_path=str(case.path) if case.path else None)
    # a model's dimensionless parameters are columns too (profile_drag in the uncertainty samples)
    dimless = {p.name for p in case.spec.parameters if p.unit == ""} if case is not None else set()
    meta["units"] = {str(c): unit_of(str(c), dimless) for c in df.columns if unit_of(str(c), dimless) is not None}
    for c, u in (units or {}).items():      # columns whose unit the name cannot say (an optimiser's objective)
        if str(c) in meta["units"] or c in getattr(df, "columns", ()):
            meta["units"][str(c)] = str(u)
    if display_units:
        meta["display_units"] = {str(k): str(v) for k, v in display_units.items() if v}
    if notes:
        meta["notes"] = [str(n) for n in notes]
    for k, v in (extra or {}).items():
        meta.setdefault(str(k), v)          # added keys never replace the ones above
    return meta


def write_table(df, path, *, case=None, display_units=None, header_lines=(), units=None, extra=None):
    """A table by suffix, atomically: ``.parquet`` with :func:`table_meta` in its schema metadata
    (key ``b"samara"``), else a plain CSV (``pandas.read_csv`` reads it as it is) with the same
    metadata in the sidecar ``F.csv.json``. ``header_lines``: notes about the columns; ``extra``:
    further metadata keys."""
    from ..core.serialize import sidecar_path, write_table_file

    path = Path(path)
    meta = table_meta(df, case=case, display_units=display_units, notes=header_lines, units=units, extra=extra)
    side = sidecar_path(path) if path.suffix.lower() != ".parquet" else None
    existed = side is not None and side.exists()
    try:
        with atomic_path(path) as tmp:
            write_table_file(df, tmp, meta)
            if side is not None:     # before the table is renamed into place: a full disk left a CSV without it
                write_json(side, meta)
    except BaseException:
        if side is not None and not existed and side.exists() and not path.exists():
            side.unlink()
        raise


def annotate_table(path, *, case=None, display_units=None, notes=(), units=None):
    """Give a table another writer wrote (a sweep's) the metadata of :func:`write_table`."""
    import pandas as pd

    from ..core.serialize import read_table_meta, sidecar_path, write_table_file

    path = Path(path)
    parquet = path.suffix.lower() == ".parquet"
    df = pd.read_parquet(path) if parquet else pd.read_csv(path, nrows=0)
    meta = {**read_table_meta(path), **table_meta(df, case=case, display_units=display_units, notes=notes, units=units)}
    if parquet:
        full = pd.read_parquet(path)
        with atomic_path(path) as tmp:
            write_table_file(full, tmp, meta)
    else:
        write_json(sidecar_path(path), meta)




class Journal:
    """One JSON line per finished piece of a long command (``OUT.parts/NAME``), flushed as it comes, so an
    interrupted run keeps what it did. With ``resume`` the records already there are read back into ``done``
    (keyed by their ``key``; a line cut short by a kill, or one ``valid(rec)`` refuses, is skipped);
    otherwise an old journal is removed.
    :meth:`remove` once the output is written."""

    def __init__(self, out, name, resume, valid=None):
        import shutil

        self.dir = Path(out).with_name(Path(out).name + ".parts")
        self.path = self.dir / name
        self.done = {}
        self.began = not (resume and self.path.exists())     # this run made it (not one it resumes)
        if resume and self.path.exists():
            if not self.path.is_file():
                raise CaseError("--resume", str(out), f"a readable journal ({self.path} is not a file); "
                                "run without --resume to start again")
            for line in self.path.read_text(encoding="utf-8", errors="replace").splitlines():
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:   # a line cut short by a kill
                    continue
                # what this journal does not write (a damaged or foreign line) is computed again
                if isinstance(rec, dict) and isinstance(rec.get("key"), str) and (valid is None or valid(rec)):
                    self.done[rec["key"]] = rec
        elif self.dir.exists():
            shutil.rmtree(self.dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.path, "a", encoding="utf-8")

    def add(self, rec):
        """``rec``: a JSON-ready mapping with a ``key``."""
        self._fh.write(json.dumps(rec) + "\n")
        self._fh.flush()

    def close(self):
        self._fh.close()

    def remove(self):
        import shutil

        self._fh.close()
        shutil.rmtree(self.dir, ignore_errors=True)

    def refused(self):
        """Bad input found after the journal was opened: a journal this run began goes (a refused run
        writes nothing), one it resumes stays as it was."""
        if self.began:
            self.remove()
        else:
            self.close()



# ---------------------------------------------------------------------------- every command's files, before start-up
OUTPUT_FLAGS = ("--out", "--series", "--table", "--nodes", "--samples-table", "--history", "--fold-out")
INPUT_FLAGS = ("--meta", "--data", "--front", "--bottom")
# the files a folder given as an input stands for: the ones the command reads from it
FOLDER_INPUTS = {"validate": ("**/*.yaml",), "kinematics": ("*.csv",)}
MAX_LISTED_INPUTS = 100_000       # files looked at in the folders and patterns given as inputs
WRITE_ERRNOS = ("ENOSPC", "EFBIG", "EDQUOT", "EIO", "EROFS")


def command_files(sub, args):
    """([(flag, output path)], [(flag, input text)]) of a parsed command: the outputs are the
    options in OUTPUT_FLAGS, the inputs its positional arguments and INPUT_FLAGS."""
    outs, ins = [], []
    for a in sub._actions:
        v = getattr(args, a.dest, None)
        vals = v if isinstance(v, list) else [v]
        if not vals or not all(isinstance(x, str) for x in vals):
            continue
        flag = next((o for o in a.option_strings if o.startswith("--")), None)
        if flag in OUTPUT_FLAGS:
            outs += [(flag, x) for x in vals]
        elif not a.option_strings or flag in INPUT_FLAGS:
            ins += [(flag or a.dest, x) for x in vals]
    return outs, ins


def _identity(path):
    """(device, inode) of an existing file (through symlinks), else None."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return (st.st_dev, st.st_ino)


def _input_files(text, command=None):
    """The files an input argument names: itself, the files the command reads from a folder, a pattern's
    matches (bounded)."""
    import glob
    import itertools

    p = Path(text)
    if any(ch in text for ch in "*?[") and not p.exists():
        found = (Path(f) for f in glob.iglob(text))
    elif p.is_dir():
        found = itertools.chain.from_iterable(p.glob(g) for g in FOLDER_INPUTS.get(command, ()))
    else:
        return [p]
    return list(itertools.islice(found, MAX_LISTED_INPUTS))


def refuse_outputs_over_inputs(outs, ins, command=None):
    """No output is an input (the same file by resolved path or by device and inode, through
    symlinks and hard links), nor another output of the same command: CaseError naming both."""
    seen = {}
    for flag, text in ins:
        for f in _input_files(text, command):
            seen.setdefault(os.path.realpath(f), (flag, str(f)))
            ident = _identity(f)
            if ident is not None:
                seen.setdefault(ident, (flag, str(f)))
    for flag, out in outs:
        keys = [os.path.realpath(out), _identity(out)]
        for key in keys:
            if key is not None and key in seen:
                what, name = seen[key]
                raise CaseError(flag, out, f"a file that is not one of the command's inputs ({name}, "
                                f"{'the ' + what if what.startswith('--') else 'an input'}, is the same file)")
        for key in keys:
            if key is not None:
                seen[key] = (flag, out)


def remove_stale_temporaries(path):
    """Hidden temporaries of ``path`` (``.NAME.XXXXXXXX<suffix>``, :func:`atomic_path`; a sweep's
    ``NAME.tmp``) left by a run that was killed while writing. Called with the output's lock held, so
    none is in use."""
    import re

    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    pattern = re.compile(re.escape(f".{path.name}.") + r"[a-z0-9_]{8}" + re.escape(path.suffix or ".tmp") + "$")
    try:
        names = [n for n in os.listdir(parent) if n.startswith(f".{path.name}.") and pattern.match(n)]
    except OSError:
        return
    if os.path.lexists(parent / f"{path.name}.tmp"):       # the sweep's own temporary (studies/sweep)
        names.append(f"{path.name}.tmp")
    for n in names:
        try:
            if stat.S_ISREG(os.lstat(parent / n).st_mode):
                os.unlink(parent / n)
        except OSError:
            pass


def umask_mode(mode=0o666) -> int:
    """``mode`` as the process's umask lets it be (mkstemp makes every file 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return mode & ~mask


def is_write_error(exc) -> bool:
    """A full disk, a quota or a file-size limit, an I/O error or a read-only file system."""
    import errno

    codes = {getattr(errno, n) for n in WRITE_ERRNOS if hasattr(errno, n)}
    if isinstance(exc, OSError) and exc.errno in codes:
        return True
    text = str(exc)    # pyarrow's OSError carries the errno only in its text
    return isinstance(exc, OSError) and any(s in text for s in ("No space left", "File too large", "Disk quota"))


def metadata_files(outs):
    """[(label, F.csv.json)]: the metadata file beside each CSV table output (:func:`write_table`)."""
    from ..core.serialize import sidecar_path

    return [(f"{flag} (its metadata file)", str(sidecar_path(out))) for flag, out in outs
            if Path(out).suffix.lower() == ".csv"]


def take_outputs(sub, args):
    """Before a command starts: its outputs are not its inputs, can be written, and are locked
    (``OUT.lock``, :class:`samara_nlp.core.lock.OutputLock`) so two runs cannot write one file;
    stale hidden temporaries of a killed run are removed. Returns (locks, the ``OUT.parts``
    journals this run would create: removed again if writing fails)."""
    from ..core.lock import OutputLock

    outs, ins = command_files(sub, args)
    for flag, out in outs:         # the name as typed, before its metadata file's is looked at
        _refuse_odd_name(out, flag)
    # a CSV table's metadata F.csv.json is written too (write_table): `simulate d.csv.json --out d.csv` once
    # overwrote its case with it, and a folder there was a traceback after the table was written
    sidecars = metadata_files(outs)
    refuse_outputs_over_inputs(outs + sidecars, ins, getattr(args, "command", None))
    for flag, out in sidecars:
        check_writable(out, flag)
    for flag, out in outs:
        check_writable(out, flag)
        # beside it, a journal folder and the sweep's temporary: what the run would empty, write or
        # replace must be what it seems (a link there once made the sweep call rmtree on a symlink)
        for end, kind, test in ((".parts", "folder", stat.S_ISDIR), (".tmp", "file", stat.S_ISREG)):
            try:
                st = os.lstat(f"{out}{end}")
            except FileNotFoundError:
                continue
            except OSError as exc:
                raise CaseError(flag, out, f"an output whose {out}{end} can be used ({exc.strerror or exc})") \
                    from None
            if not test(st.st_mode):
                raise CaseError(flag, out, f"an output whose {out}{end} is a {kind} of this run, not a link or "
                                "another kind of file (remove it)")
    locks = []
    try:
        for flag, out in outs:
            locks.append(OutputLock(out, flag, shared=True).acquire())
            remove_stale_temporaries(out)
        for _, out in sidecars:            # under its table's lock
            remove_stale_temporaries(out)
    except BaseException:
        release(locks)
        raise
    # what a failed write must not leave: the journals (OUT.parts) and the sweep's OUT.tmp this run begins
    journals = [Path(f"{out}{end}") for _, out in outs for end in (".parts", ".tmp")
                if not os.path.lexists(f"{out}{end}")]
    return locks, journals, [out for _, out in outs]


def release(locks):
    for lock in reversed(locks):
        lock.release()
