"""An exclusive lock on an output file, so two runs cannot write the same one.

Two sweeps writing the same ``out`` with different grids once both
reported success while one grid's rows were lost (each deleted the other's
journal). The lock is a file ``OUT.lock`` beside the output, created with
``O_CREAT | O_EXCL`` and held with ``flock`` for the whole run; a lock
file nobody holds the flock of is stale (its run was killed: the kernel
drops a dead process's flock) and is taken over.
"""
from __future__ import annotations

import json
import os
import socket
from pathlib import Path

from .errors import CaseError


# lock path -> holders in this process of a lock taken with shared=True (the command's, taken before
# start-up; the sweep it runs takes it again); a lock taken without shared=True refuses every other taker
_HELD: dict = {}


class OutputLock:
    """An exclusive lock on an output file: ``OUT.lock`` beside it.

    The lock file holds the owner's pid and host; a second run refuses with
    one line naming them. A lock file nobody holds the ``flock`` of is stale
    (its run was killed: the kernel drops the flock of a dead process) and
    is taken over.
    """

    def __init__(self, out, flag: str = "out", shared: bool = False):
        self.out = Path(out)
        self.shared = shared
        self.path = self.out.with_name(self.out.name + ".lock")
        self.flag = flag
        self.fd = None

    def acquire(self):
        import fcntl
        import stat

        key = os.path.realpath(self.path)
        if _HELD.get(key):            # this process holds it already (the command took it before start-up)
            _HELD[key] += 1
            self.fd, self._nested = -1, True
            return self
        try:
            st = os.lstat(self.path)
        except OSError:
            st = None
        if st is not None and not stat.S_ISREG(st.st_mode):
            raise CaseError(self.flag, str(self.out), f"an output whose lock {self.path} can be a file "
                            "(a directory, link or special file is there; remove it)")
        for _ in range(3):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_RDWR | os.O_NOFOLLOW, 0o644)
            except FileExistsError:
                if self._stale():
                    try:
                        os.unlink(self.path)
                    except FileNotFoundError:
                        pass
                    continue
                raise CaseError(self.flag, str(self.out), f"an output no other run is writing ({self._owner()} "
                                f"holds {self.path}; wait for it, or remove the lock file if that run is gone)") \
                    from None
            except OSError as exc:
                raise CaseError(self.flag, str(self.out), f"a place the lock {self.path} can be written "
                                f"({exc.strerror or exc})") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except OSError:   # another run judged it stale between our create and lock
                same = False
            if not same:
                os.close(fd)
                continue
            try:
                os.write(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname()}).encode())
                os.fsync(fd)
            except OSError as exc:      # a full disk: the empty lock was left and the message named no file
                os.close(fd)
                try:
                    os.unlink(self.path)
                except OSError:
                    pass
                raise OSError(exc.errno, exc.strerror, str(self.path)) from None
            self.fd, self._nested = fd, False
            if self.shared:
                _HELD[key] = 1
            return self
        raise CaseError(self.flag, str(self.out), f"an output no other run is writing (could not take {self.path})")

    def _info(self):
        try:
            return json.loads(self.path.read_text() or "{}")
        except (OSError, ValueError):
            return {}

    def _owner(self):
        info = self._info()
        return f"process {info.get('pid', '?')} on {info.get('host', '?')}"

    def _stale(self) -> bool:
        """Nobody holds the lock file's flock: its run is gone (the kernel drops a
        flock when its process dies, however it died)."""
        import fcntl

        try:
            fd = os.open(self.path, os.O_RDWR | os.O_NOFOLLOW)
        except FileNotFoundError:
            return True
        except OSError as exc:
            raise CaseError(self.flag, str(self.out), f"an output whose lock {self.path} can be taken "
                            f"({exc.strerror or exc})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return False       # held: a live run
        else:
            fcntl.flock(fd, fcntl.LOCK_UN)
            return True
        finally:
            os.close(fd)

    def release(self):
        key = os.path.realpath(self.path)
        if self.fd is not None and getattr(self, "_nested", False):
            _HELD[key] -= 1
            self.fd = None
            return
        if self.fd is not None:
            _HELD.pop(key, None)
            try:
                os.unlink(self.path)
            except FileNotFoundError:
                pass
            os.close(self.fd)
            self.fd = None

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()
        return False

