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
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=parent)
    except OSError as exc:
        raise CaseError(flag, str(path), f"a file in a writable folder ({parent}: {exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)
    return path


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


def table_meta(df, *, case=None, display_units=None, notes=()) -> dict:
    """What a table file says about itself: the schema version, the samara version, the case
    (name, model, file), each column's unit (from its name, :mod:`samara_nlp.core.names`),
    the unit the user typed for a column (``display_units``: figures and echoes show it), notes."""
    from .. import __version__
    from ..core.names import SCHEMA_VERSION, unit_of

    meta = {"schema_version": SCHEMA_VERSION, "samara_version": __version__}
    if case is not None:
        meta.update(case=case.name, model=case.model, case_path=str(case.path) if case.path else None)
    meta["units"] = {str(c): unit_of(str(c)) for c in df.columns if unit_of(str(c)) is not None}
    if display_units:
        meta["display_units"] = {str(k): str(v) for k, v in display_units.items() if v}
    if notes:
        meta["notes"] = [str(n) for n in notes]
    return meta


def write_table(df, path, *, case=None, display_units=None, header_lines=()):
    """A table by suffix, atomically: ``.parquet`` with :func:`table_meta` in its schema metadata
    (key ``b"samara"``), else a plain CSV (``pandas.read_csv`` reads it as it is) with the same
    metadata in the sidecar ``F.csv.json``. ``header_lines``: notes about the columns."""
    from ..core.serialize import sidecar_path, write_table_file

    path = Path(path)
    meta = table_meta(df, case=case, display_units=display_units, notes=header_lines)
    with atomic_path(path) as tmp:
        write_table_file(df, tmp, meta)
    if path.suffix.lower() != ".parquet":
        write_json(sidecar_path(path), meta)


def annotate_table(path, *, case=None, display_units=None, notes=()):
    """Give a table another writer wrote (a sweep's) the metadata of :func:`write_table`."""
    import pandas as pd

    from ..core.serialize import read_table_meta, sidecar_path, write_table_file

    path = Path(path)
    parquet = path.suffix.lower() == ".parquet"
    df = pd.read_parquet(path) if parquet else pd.read_csv(path, nrows=0)
    meta = {**read_table_meta(path), **table_meta(df, case=case, display_units=display_units, notes=notes)}
    if parquet:
        full = pd.read_parquet(path)
        with atomic_path(path) as tmp:
            write_table_file(full, tmp, meta)
    else:
        write_json(sidecar_path(path), meta)




class Journal:
    """One JSON line per finished piece of a long command (``OUT.parts/NAME``), flushed as it comes, so an
    interrupted run keeps what it did. With ``resume`` the records already there are read back into ``done``
    (keyed by their ``key``; a line cut short by a kill is skipped); otherwise an old journal is removed.
    :meth:`remove` once the output is written."""

    def __init__(self, out, name, resume):
        import shutil

        self.dir = Path(out).with_name(Path(out).name + ".parts")
        self.path = self.dir / name
        self.done = {}
        if resume and self.path.exists():
            for line in self.path.read_text(encoding="utf-8").splitlines():
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:
                    continue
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

