"""Reading drop records: image frames (a video file or a folder of images)
and trajectory tables; writing outputs atomically.

Trajectory table convention (CSV, ``#`` lines are comments)
----------------------------------------------------------
Every column is named ``<quantity>_<unit>``; columns that do not follow the
convention are ignored.

- time: ``t_<unit>`` or ``time_<unit>`` (``s``, ``ms``, ...), finite and
  strictly increasing; or a ``frame`` column together with ``fps``.
- positions: ``<axis>[_<point>]_<unit>`` with axis ``x``, ``y`` or ``z``,
  point ``seed`` (the default when omitted) or ``tip1``, ``tip2``, ...
  (one column pair per wing tip), unit a length (``m``, ``mm``, ...) or
  ``px`` (uncalibrated image pixels; converted with ``scale`` if given).
- vertical axis: ``z`` when the seed has a ``z`` column, else ``y`` (one
  side camera, image convention), unless ``vertical`` names it. The record
  fixes its sign: a drop goes down, so a vertical coordinate that grows
  over the record is a depth and is negated (height up inside).
- orientation (optional): ``alpha_<angle unit>`` (azimuth of the body axis
  x1, bottom view) and ``beta_<angle unit>`` (its elevation), as written by
  ``samara track``.
- lost frames: a ``lost`` column (0/1); a lost row may have empty
  positions. An empty (NaN) position in a row not flagged lost is an error.
"""
from __future__ import annotations

from contextlib import contextmanager

import logging
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..core.case import CaseError
from ..core.units import to_si
from ..core.yamlread import listed, refuse_name_not_utf8, shown

log = logging.getLogger(__name__)

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".pgm", ".ppm")
# names case-insensitive, units not (mm is not Mm): Z_mm was ignored and y read as the height; height_mm is z
_POSITION = re.compile(r"^(?P<axis>(?i:[xyz]|height))(?:_(?P<point>(?i:seed|tip\d+)))?_(?P<unit>[A-Za-z]+)$")
_TIME = re.compile(r"^(?i:t|time)_(?P<unit>[A-Za-z]+)$")
_VERTICAL_LIKE = re.compile(r"^(?:z|height|depth|alt|altitude|elevation)(?:[^a-z]|$)", re.IGNORECASE)
_ANGLE = re.compile(r"^(?P<name>alpha|beta)_(?P<unit>[A-Za-z]+)$")     # any angle unit (alpha_grad was ignored)


class DropDataError(CaseError):
    """A drop record (frames or trajectory) that cannot be used as it is."""


# Limits of a drop record (docs/limits.md), checked before the record is read or decoded: a 1 M-row
# trajectory needed more than 3 GB (200 000 rows: 61 s and 0.8 GB, measured), a PNG claiming
# 60000 x 60000 pixels reached OpenCV's own limit as a traceback.
MAX_TABLE_BYTES = 64 * 1024 ** 2         # a trajectory or per-drop table (200 000 rows of 7 columns: 21 MB)
MAX_TRAJECTORY_ROWS = 200_000            # frames of one drop (133 s at 1500 frames/s; the shipped one has 77)
MAX_FRAME_PIXELS = 40_000_000            # pixels of one frame (an 8K frame has 33 M)
MAX_FRAMES = MAX_TRAJECTORY_ROWS         # frames of one video or image folder
MAX_POSITION_M = 1_000.0                 # |position| of a tracked seed (a drop is metres, not kilometres)
MAX_PIXELS_COORDINATE = 1e6              # |position| in image pixels
MAX_TIME_S = 1e6                         # |time| in a trajectory
MAX_ANGLE_RAD = 1e7                      # |alpha|, |beta| (unwrapped angles grow by 2 pi a turn)
MIN_DROP_M = 1e-3                        # how far a record must fall to be a drop


def regular_file(path, what: str, where: str | None = None):
    """``path`` is an existing regular file of at most MAX_TABLE_BYTES, checked before it is opened
    (a FIFO would block the read forever, a device never end): DropDataError otherwise."""
    import stat

    where = str(path) if where is None else where
    refuse_name_not_utf8(path, where)
    try:
        st = Path(path).stat()
    except FileNotFoundError:
        raise DropDataError(where, None, "no such file") from None
    except OSError as exc:
        raise DropDataError(where, None, f"a readable {what} ({exc.strerror or exc})") from None
    if not stat.S_ISREG(st.st_mode):
        kind = ("a directory" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode)
                else "a device or socket")
        raise DropDataError(where, None, f"a {what} that is a regular file, not {kind}")
    if st.st_size > MAX_TABLE_BYTES:
        raise DropDataError(where, None, f"a {what} of at most {MAX_TABLE_BYTES} bytes, not {st.st_size}")
    return st


def check_csv_shape(path, where):
    """Rows (lines) at most MAX_TRAJECTORY_ROWS + comments, and no column named twice (pandas would
    rename the second ``x_mm`` to ``x_mm.1`` silently): read before pandas parses the table."""
    import csv

    with open(path, "rb") as fh:
        data = fh.read(MAX_TABLE_BYTES + 1)
    lines = data.count(b"\n")
    text = data.decode("utf-8", errors="replace")
    header = next((ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")), None)
    if header is None:
        return
    comments = sum(1 for ln in text.splitlines() if ln.lstrip().startswith("#"))
    if lines - comments > MAX_TRAJECTORY_ROWS + 1:
        raise DropDataError(where, None, f"a table of at most {MAX_TRAJECTORY_ROWS} rows, not {lines - comments - 1}")
    try:
        names = [c.strip() for c in next(csv.reader([header]))]
    except csv.Error:           # a name beyond the csv module's field limit (131072 characters)
        raise DropDataError(where, None, f"column names of at most 131072 characters (the header is "
                            f"{len(header)} characters)") from None
    if len(names) == 1 and (";" in names[0] or "\t" in names[0]):     # pandas read one column, named by the header
        sep = "';'" if ";" in names[0] else "tabs"
        raise DropDataError(where, None, f"a table with comma-separated columns (its header is separated by {sep})")
    seen = set()
    for i, c in enumerate(names):
        # a NUL or another control character in a name: the column was ignored silently (a tip lost)
        bad = next((ch for ch in c if ch < " " or "\x7f" <= ch <= "\x9f"), None)
        if bad is not None:
            raise DropDataError(where, f"column {i + 1}", f"a column name without control characters (U+{ord(bad):04X} "
                                f"in {shown(c)})")
        if c in seen and c:
            raise DropDataError(where, c, "column names given once (this one is given twice)")
        seen.add(c)
    # a row with fewer cells than the header: pandas fills the rest with NaN, so a file cut off mid-line
    # (a copy that stopped, a full disk) lost its last values without a word
    rows = (ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#"))
    try:
        for i, cells in enumerate(csv.reader(rows)):
            if len(cells) < len(names):
                state = "the last row: the file may be cut off" if i and not text.endswith(("\n", "\r")) else \
                    "a short row"
                raise DropDataError(where, None, f"row {i} has {len(cells)} of the header's {len(names)} cells "
                                    f"({state}); every row gives every column (an empty cell for a missing value)")
    except csv.Error:       # a cell beyond the csv module's field limit: the table reader's own check says which
        pass


def read_table(path) -> pd.DataFrame:
    """A per-drop table (Parquet or CSV with ``#`` comments)."""
    import stat

    path = Path(path)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise DropDataError(str(path), None, "no such file") from None
    except OSError as exc:
        raise DropDataError(str(path), None, f"a readable table ({exc.strerror or exc})") from None
    if not stat.S_ISREG(st.st_mode):
        raise DropDataError(str(path), None, "a table file (CSV or Parquet), not a directory or special file")
    regular_file(path, "table")
    if path.suffix != ".parquet":
        check_csv_shape(path, str(path))
    try:
        if path.suffix == ".parquet":
            df = pd.read_parquet(path)
            if len(df) > MAX_TRAJECTORY_ROWS:
                raise DropDataError(str(path), None, f"a table of at most {MAX_TRAJECTORY_ROWS} rows, not {len(df)}")
            return df
        return pd.read_csv(path, comment="#")
    except DropDataError:
        raise
    except Exception as exc:  # pandas/pyarrow raise many kinds
        raise DropDataError(str(path), None, f"a readable CSV or Parquet table ({type(exc).__name__}: "
                            f"{str(exc).splitlines()[0] if str(exc) else ''})") from None


# ============================================================================ frames
@contextmanager
def _quiet_stderr():
    """The C libraries under OpenCV write to the process's stderr themselves (libpng's "Not enough image
    data", the AVI parser's "Unexpected element"), a second line beside a refusal: muted while they run."""
    import os
    import sys

    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):
        yield
        return
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(null, 2)
        finally:
            os.close(null)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


class FrameSource:
    """Greyscale frames from a video file or a folder of images, in order.

    Checks on opening that frames exist and (for a folder) that every image
    has the size of the first; a video's frames are checked as they are read.
    """

    def __init__(self, path, *, what="frames"):
        import os
        import stat

        self.fps = None         # a video's frame rate from its header (None: a folder, or not given)

        # OpenCV checks the pixels an image's header claims against this before it decodes anything
        os.environ.setdefault("OPENCV_IO_MAX_IMAGE_PIXELS", str(MAX_FRAME_PIXELS))
        # FFmpeg's own messages ("moov atom not found") went to stderr beside the one line of a refusal
        os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
        os.environ.setdefault("OPENCV_LOG_LEVEL", "OFF")    # its own ("IHDR chunk shall be first") too
        import cv2

        if os.environ["OPENCV_LOG_LEVEL"] == "OFF":          # cv2 may have been imported before
            cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)

        self.path = Path(path)
        self.what = what
        self._cv2 = cv2
        if not self.path.exists():
            raise DropDataError(what, str(self.path), "a video file or a folder of images (no such path)")
        mode = self.path.stat().st_mode
        if not (stat.S_ISDIR(mode) or stat.S_ISREG(mode)):   # a FIFO would block OpenCV's read forever
            raise DropDataError(what, str(self.path), "a video file or a folder of images, not a FIFO, "
                                "device or socket")
        self.decoded = None     # frames a full pass read (a video's header may claim more)
        if self.path.is_dir():
            self.files = sorted(p for p in self.path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
            if not self.files:
                raise DropDataError(what, str(self.path), f"a folder with images ({', '.join(IMAGE_SUFFIXES)}); "
                                    "it has none")
            if len(self.files) > MAX_FRAMES:
                raise DropDataError(what, str(self.path), f"at most {MAX_FRAMES} frames, not {len(self.files)}")
            first = self._read_image(self.files[0])
            self.shape = first.shape
            self.count = len(self.files)
            self._first = first
        else:
            self.files = None
            with _quiet_stderr():
                cap = cv2.VideoCapture(str(self.path))
            try:
                rate = float(cap.get(cv2.CAP_PROP_FPS)) if cap.isOpened() else 0.0
                self.fps = rate if rate > 0 and rate == rate else None
                size = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)) * int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
                n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) if cap.isOpened() else 0
                if size > MAX_FRAME_PIXELS or n > MAX_FRAMES:
                    raise DropDataError(what, str(self.path), f"a video of at most {MAX_FRAMES} frames of at most "
                                        f"{MAX_FRAME_PIXELS} pixels ({n} frames of {size} pixels)")
                ok, frame = cap.read() if cap.isOpened() else (False, None)
            except cv2.error as exc:
                raise DropDataError(what, str(self.path), f"a video file OpenCV can read ({str(exc).strip()[:80]})") \
                    from None
            finally:
                cap.release()
            if not ok or frame is None:
                raise DropDataError(what, str(self.path), "a video file OpenCV can read (or a folder of images)")
            self._first = self._grey(frame)
            self.shape = self._first.shape
            self.count = n if n > 0 else None

    def _grey(self, frame):
        if frame.ndim == 3:
            return self._cv2.cvtColor(frame, self._cv2.COLOR_BGR2GRAY)
        return frame

    def _read_image(self, p):
        import stat

        try:
            st = Path(p).stat()
        except OSError as exc:
            raise DropDataError(self.what, str(p), f"a readable image ({exc.strerror or exc})") from None
        if not stat.S_ISREG(st.st_mode):
            raise DropDataError(self.what, str(p), "an image that is a regular file, not a FIFO or device")
        try:
            with _quiet_stderr():
                img = self._cv2.imread(str(p), self._cv2.IMREAD_GRAYSCALE)
        except self._cv2.error:   # OpenCV refuses a header claiming more than MAX_FRAME_PIXELS pixels
            raise DropDataError(self.what, str(p), f"an image of at most {MAX_FRAME_PIXELS} pixels that OpenCV "
                                "can read") from None
        if img is None:
            raise DropDataError(self.what, str(p), "an image file OpenCV can read")
        return img

    def frame(self, i: int):
        """Image ``i`` of a folder (checked like the others)."""
        p = self.files[i]
        img = self._first if i == 0 else self._read_image(p)
        if img.shape != self.shape:
            raise DropDataError(self.what, str(p), f"frames of one size ({self.shape[1]}x{self.shape[0]} px "
                                f"as {self.files[0].name}); this one is {img.shape[1]}x{img.shape[0]}")
        return img

    def __iter__(self):
        if self.files is not None:
            for i, p in enumerate(self.files):
                img = self._first if i == 0 else self._read_image(p)
                if img.shape != self.shape:
                    raise DropDataError(self.what, str(p), f"frames of one size ({self.shape[1]}x{self.shape[0]} px "
                                        f"as {self.files[0].name}); this one is {img.shape[1]}x{img.shape[0]}")
                yield img
            return
        with _quiet_stderr():
            cap = self._cv2.VideoCapture(str(self.path))
        try:
            i = 0
            while True:
                with _quiet_stderr():
                    ok, frame = cap.read()
                if not ok:
                    break
                img = self._grey(frame)
                if img.shape != self.shape:
                    raise DropDataError(self.what, str(self.path), f"frames of one size; frame {i} is "
                                        f"{img.shape[1]}x{img.shape[0]}, the first {self.shape[1]}x{self.shape[0]}")
                yield img
                i += 1
            self.decoded = i
        finally:
            cap.release()

    def short_by(self) -> str | None:
        """Why a video a full pass read is incomplete: fewer frames decoded than its header gives
        (a truncated or damaged file), or None. Headers may round the count: 1 % and one frame pass."""
        if self.files is not None or self.count is None or self.decoded is None:
            return None
        if self.decoded >= 0.99 * self.count - 1:
            return None
        return (f"{self.path}: {self.decoded} of the {self.count} frames its header gives could be decoded "
                "(a truncated or damaged video)")


# ============================================================================ trajectories
@dataclass
class Trajectory:
    """A tracked drop in SI: time [s], height [m, up positive], horizontal
    seed position [m] (or [px]), wing-tip offsets, orientation [rad]."""

    path: str
    t: np.ndarray
    height: np.ndarray | None                   # m, NaN where lost
    horizontal: dict = field(default_factory=dict)      # axis -> (values, "m" | "px")
    tips: list = field(default_factory=list)            # per tip: axis -> (values, unit), horizontal only
    alpha: np.ndarray | None = None
    beta: np.ndarray | None = None
    lost: np.ndarray | None = None
    vertical_axis: str = "z"
    notes: list = field(default_factory=list)
    time_column: str = "time"                           # the table's column the times were read from

    @property
    def n(self) -> int:
        return self.t.size

    @property
    def valid(self) -> np.ndarray:
        ok = np.isfinite(self.height) if self.height is not None else np.ones(self.n, bool)
        if self.lost is not None:
            ok &= ~self.lost
        return ok

    @property
    def fps(self) -> float:
        return 1.0 / float(np.median(np.diff(self.t)))


def _unit_factor(unit: str, kind: str, where: str, column: str, scale: float | None = None) -> float:
    if unit == "px":
        if scale is None:
            return float("nan")
        return float(scale)
    try:   # the unit table first, pint for anything else (core.units.to_si)
        return to_si(f"1 {unit}", {"time": "s", "length": "m", "angle": "rad"}[kind])[0]
    except Exception:
        example = {"time": "a time unit in the column name (e.g. t_s)", "length": "a length unit in the column name "
                   "(e.g. y_mm)", "angle": "an angle unit in the column name (e.g. alpha_deg)"}[kind]
        raise DropDataError(where, column, f"{example}; {unit!r} is not one") from None


def read_trajectory(path, *, fps: float | None = None, scale: float | None = None,
                    vertical: str | None = None) -> Trajectory:
    """Read a trajectory table following the module's column convention."""
    path = Path(path)
    where = str(path)
    regular_file(path, "trajectory table")
    check_csv_shape(path, where)
    try:        # a track cut short says so in its sidecar; the kinematics then rest on part of the record
        from ..core.serialize import read_table_meta

        for note in read_table_meta(path).get("notes", []) or []:
            if str(note).startswith("interrupted after"):
                log.warning("%s: %s", where, note)
    except Exception:      # a missing or unreadable sidecar is the table's own business (checked elsewhere)
        pass
    try:
        df = pd.read_csv(path, comment="#", skip_blank_lines=True)
    except pd.errors.EmptyDataError:
        raise DropDataError(where, None, "a trajectory table with a header row and one row per frame; the file is empty") \
            from None
    except Exception as exc:
        raise DropDataError(where, None, f"a CSV trajectory table ({type(exc).__name__})") from None
    df.columns = [str(c).strip() for c in df.columns]
    notes = []
    # time -----------------------------------------------------------------
    tcols = [c for c in df.columns if _TIME.match(c)]
    for c in tcols[1:]:         # t_s beside t_ms: the first was read, the second ignored, whatever it held
        a = _numeric(df[tcols[0]], where, tcols[0]) * _unit_factor(_TIME.match(tcols[0]).group("unit"), "time",
                                                                     where, tcols[0])
        b = _numeric(df[c], where, c) * _unit_factor(_TIME.match(c).group("unit"), "time", where, c)
        if not _agree(a, b):
            raise DropDataError(where, c, f"one time column, or time columns that agree ({c} is not the time "
                                f"{tcols[0]} gives)")
    if tcols:
        c = tcols[0]
        f = _unit_factor(_TIME.match(c).group("unit"), "time", where, c)
        t = _numeric(df[c], where, c) * f
    elif "frame" in df.columns:
        if fps is None:
            raise DropDataError(where, "frame", "a time column t_<unit>, or the frame rate (fps) for the frame column")
        frames = _numeric(df["frame"], where, "frame")
        odd = np.flatnonzero(np.isfinite(frames) & (frames != np.round(frames)))
        if odd.size:
            raise DropDataError(where, "frame", f"whole frame numbers; row {odd[0] + 1} holds {frames[odd[0]]:g}")
        t = frames / float(fps)
    else:
        raise DropDataError(where, None, "a time column named t_<unit> (e.g. t_s) or a frame column; "
                            f"columns are {listed(df.columns)}")
    if t.size == 0:
        raise DropDataError(where, None, "at least one row of data; the table has none")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise DropDataError(where, tcols[0] if tcols else "frame", f"a time in every row; row {bad[0] + 1} has none")
    big = np.flatnonzero(np.abs(t) > MAX_TIME_S)
    if big.size:
        raise DropDataError(where, tcols[0] if tcols else "frame", f"times of at most {MAX_TIME_S:g} s; row "
                            f"{big[0] + 1} has {t[big[0]]:.6g} s")
    step = np.diff(t)
    if tcols and fps is not None and step.size and np.all(step > 0):    # the frame rate was ignored beside t_s
        own = 1.0 / float(np.median(step))
        if abs(own / float(fps) - 1.0) > 0.01:
            raise DropDataError(where, "fps", f"the record's own frame rate or none ({tcols[0]} gives the times, "
                                f"{own:.6g} frames/s; {float(fps):g} frames/s would not be used)")
    if np.any(step <= 0):
        k = int(np.flatnonzero(step <= 0)[0])
        raise DropDataError(where, tcols[0] if tcols else "frame",
                            f"strictly increasing times; row {k + 2} ({t[k + 1]:.6g} s) is not after row {k + 1} "
                            f"({t[k]:.6g} s)")
    # lost flags ---------------------------------------------------------
    lost = None
    if "lost" in df.columns:
        raw = df["lost"]
        flags = raw.map(lambda v: str(v).strip().lower())
        odd = ~flags.isin(("1", "1.0", "true", "yes", "0", "0.0", "false", "no", "nan", ""))
        if odd.any():                  # "maybe" was read as not lost
            k = int(np.flatnonzero(odd.to_numpy())[0])
            raise DropDataError(where, "lost", f"0/1 flags; row {k + 1} holds {shown(str(raw.iloc[k]))}")
        lost = flags.isin(("1", "1.0", "true", "yes")).to_numpy(bool)
    # positions ----------------------------------------------------------
    pos, named = {}, {}
    for c in df.columns:
        m = _POSITION.match(c)
        if not m:
            continue
        point = (m.group("point") or "seed").lower()
        axis = m.group("axis").lower()
        key = (point, "z" if axis == "height" else axis)
        unit = m.group("unit")
        factor = _unit_factor(unit, "length", where, c, scale)
        vals = _numeric(df[c], where, c)
        nan = ~np.isfinite(vals)
        if np.any(nan & (~lost if lost is not None else True)):
            k = int(np.flatnonzero(nan & (~lost if lost is not None else np.ones_like(nan)))[0])
            raise DropDataError(where, c, f"a number in row {k + 1} (empty or NaN there, and the row is not "
                                "flagged lost in a 'lost' column)")
        cap, unit_shown = (MAX_PIXELS_COORDINATE, "px") if np.isnan(factor) else (MAX_POSITION_M, "m")
        scaled = np.abs(vals if np.isnan(factor) else vals * factor)
        big = np.flatnonzero(np.isfinite(scaled) & (scaled > cap))
        if big.size:
            raise DropDataError(where, c, f"positions of at most {cap:g} {unit_shown}; row {big[0] + 1} holds "
                                f"{vals[big[0]]:.6g} ({scaled[big[0]]:.6g} {unit_shown})")
        new = (vals, "px") if np.isnan(factor) else (vals * factor, "m")
        if key in pos:          # y_mm beside y_seed_mm, z_m beside z_mm: the last one was read, whatever it held
            old = pos[key]
            if old[1] != new[1]:                # pixels beside a calibrated length: the length is the coordinate
                pos[key] = old if old[1] == "m" else new
                continue
            if not _agree(old[0], new[0]):
                raise DropDataError(where, c, f"one column per coordinate, or columns that agree ({named[key]} "
                                    f"gives another {key[1]} of the {point})")
            continue
        named[key] = c
        pos[key] = new
    seed_axes = {a for (p, a) in pos if p == "seed"}
    read = set(named.values()) | set(tcols) | {"frame", "lost"}
    if vertical is None:
        vertical = "z" if "z" in seed_axes else "y"
        ignored = [c for c in df.columns if c not in read and _VERTICAL_LIKE.match(c)]
        if ignored and vertical == "y":        # a height column not recognised: y (sideways) was read as the height
            raise DropDataError(where, ignored[0], "a position named <axis>[_<point>]_<length unit> (e.g. z_mm); "
                                f"it is not read, and without a z column y would be taken as the vertical "
                                f"(rename it, or drop it from the table)")
    if ("seed", vertical) not in pos:
        raise DropDataError(where, None, f"a vertical seed position column {vertical}_<unit> or {vertical}_seed_<unit> "
                            f"(columns: {listed(df.columns)})")
    hv, hu = pos[("seed", vertical)]
    if hu == "px":
        raise DropDataError(where, f"{vertical} (vertical)", "a calibrated length unit (e.g. _mm), or the image scale "
                            "for pixel columns")
    ok = np.isfinite(hv)
    if ok.sum() >= 2:
        first, last = hv[ok][0], hv[ok][-1]
        # which way the seed goes, from the medians of the record's first and last quarters: a wild first or
        # last point (a tracking glitch) decided it alone and flipped the descent (-0.160 m/s, exit 0)
        q = max(1, int(ok.sum()) // 4)
        rise = float(np.median(hv[ok][-q:]) - np.median(hv[ok][:q]))
        if rise != 0.0 and (rise > 0) != (last > first):
            log.warning("%s: the %s column's first or last value goes against the rest of the record (a tracking "
                        "glitch?); the direction of the fall is taken from the rest", where, named[("seed", vertical)])
        first, last = (first, last) if rise == 0.0 or (rise > 0) == (last > first) else (last, first)
        if last > first and vertical == "z":     # z is height (up), as `samara track` writes it
            raise DropDataError(where, f"{vertical} (vertical)", f"a seed that falls; z is height (up) and it "
                                f"rises by {last - first:.6g} m over the record (a depth goes in a y column)")
        if last > first:            # grows as the seed falls: a depth (image rows)
            hv = -hv
            notes.append(f"vertical coordinate {vertical} grows as the seed falls: read as depth (negated)")
        if abs(last - first) < MIN_DROP_M:
            raise DropDataError(where, f"{vertical} (vertical)", f"a seed that falls at least {MIN_DROP_M * 1e3:g} mm "
                                f"over the record; it moves {abs(last - first):.3g} m")
    glitch = _glitches(hv, lost)
    if glitch.size:         # one wild frame (a tracking glitch) biased the steady fit: 0.130 m/s for 0.160
        log.warning("%s: %s: row(s) %s far off their neighbours (more than %g times the record's scatter): "
                    "read as lost", where, named[("seed", vertical)], ", ".join(str(k + 1) for k in glitch[:5]) +
                    (" ..." if glitch.size > 5 else ""), GLITCH_FACTOR)
        lost = np.zeros(hv.size, bool) if lost is None else lost.copy()
        lost[glitch] = True
        hv = hv.copy()
        hv[glitch] = np.nan
    horizontal = {a: pos[("seed", a)] for a in "xyz" if a != vertical and ("seed", a) in pos}
    tip_ids = sorted({p for (p, a) in pos if p.startswith("tip")}, key=lambda s: int(s[3:]))
    tips = [{a: pos[(tp, a)] for a in "xyz" if a != vertical and (tp, a) in pos} for tp in tip_ids]
    tips = [tp for tp in tips if tp]
    # orientation ------------------------------------------------------
    ang = {}
    for c in df.columns:
        m = _ANGLE.match(c)
        if m:
            f = _unit_factor(m.group("unit"), "angle", where, c)
            a = _numeric(df[c], where, c) * f
            if m.group("name") in ang:
                if not _agree(ang[m.group("name")], a):
                    raise DropDataError(where, c, f"one column per angle, or columns that agree (another "
                                        f"{m.group('name')}_ column gives another {m.group('name')})")
                continue
            ang[m.group("name")] = a
            big = np.flatnonzero(np.abs(ang[m.group("name")]) > MAX_ANGLE_RAD)
            if big.size:
                raise DropDataError(where, c, f"angles of at most {MAX_ANGLE_RAD:g} rad (an unwrapped record of "
                                    f"1.6 million turns); row {big[0] + 1} holds {shown(df[c].iloc[big[0]])}")
    return Trajectory(path=where, t=t, height=hv, horizontal=horizontal, tips=tips, alpha=ang.get("alpha"),
                      beta=ang.get("beta"), lost=lost, vertical_axis=vertical, notes=notes,
                      time_column=tcols[0] if tcols else "frame")


GLITCH_FACTOR = 20.0     # a frame this many robust scatters off the median of its neighbours is a glitch
GLITCH_MIN_M = 1e-3      # ... and at least this far off (a record without scatter has no glitches)
GLITCH_STEPS = 10.0      # ... and more than this many frames' fall (the median step) off
GLITCH_FRACTION = 0.1    # ... and more than this fraction of the record's fall


def _glitches(h, lost):
    """Rows of the height that stand alone: off the median of the five around them by more than
    GLITCH_FACTOR times the median absolute deviation of those offsets, by more than GLITCH_STEPS
    frames' fall and GLITCH_FRACTION of the whole fall, and by at least GLITCH_MIN_M.
    The median of five follows a fall and its curvature to well below the scatter, so a real frame is
    never this far off; at most a tenth of the rows can be glitches (else it is the record, not a glitch)."""
    ok = np.isfinite(h) & (True if lost is None else ~lost)
    idx = np.flatnonzero(ok)
    if idx.size < 9:
        return np.array([], int)
    v, x = h[idx], idx.astype(float)
    med = np.empty_like(v)
    med[2:-2] = np.median(np.lib.stride_tricks.sliding_window_view(v, 5), axis=1)
    for k, (a, b) in ((0, (2, 3)), (1, (2, 3)), (-2, (-4, -3)), (-1, (-4, -3))):     # the ends: the medians
        med[k] = med[a] + (x[k] - x[a]) * (med[b] - med[a]) / (x[b] - x[a])       # beside them, extended
    r = v - med
    scale = 1.4826 * np.median(np.abs(r[2:-2] - np.median(r[2:-2])))
    # and by more than ten frames' fall: the ends' extension misses an accelerating start by a few frames' fall,
    # and a record rounded to whole pixels has hardly any scatter
    step = float(np.median(np.abs(np.diff(v) / np.diff(x))))
    # and by more than a tenth of the whole fall (a tracker's jitter of a few pixels is not a glitch: 1.3 mm in
    # a rendered 23 mm drop, tests/test_drops.py)
    floor = max(GLITCH_MIN_M, GLITCH_STEPS * step, GLITCH_FRACTION * float(np.ptp(med)))
    bad = np.flatnonzero((np.abs(r) > GLITCH_FACTOR * scale) & (np.abs(r) > floor))
    return idx[bad] if 0 < bad.size <= idx.size // 10 else np.array([], int)


def _agree(a, b) -> bool:
    """Two columns of one quantity (in SI) hold the same values: empty in the same rows, equal to 1e-6."""
    fa, fb = np.isfinite(a), np.isfinite(b)
    if not np.array_equal(fa, fb):
        return False
    scale = float(np.max(np.abs(a[fa]))) if fa.any() else 0.0
    return bool(np.allclose(a[fa], b[fb], rtol=1e-6, atol=1e-9 * max(scale, 1e-30)))


def _numeric(series, where, column) -> np.ndarray:
    try:
        vals = pd.to_numeric(series, errors="coerce").to_numpy(float)
    except OverflowError:       # an integer of 400 digits was a traceback
        big = [i for i, v in enumerate(series) if isinstance(v, int) and abs(v) > 1e300]
        k = big[0] if big else 0
        raise DropDataError(where, column, f"numbers of at most 1e300; row {k + 1} holds an integer of "
                            f"{len(str(series.iloc[k]).lstrip('-'))} digits") from None
    junk = series.notna().to_numpy() & ~np.isfinite(vals) & (series.astype(str).str.strip().str.lower() != "nan").to_numpy()
    if np.any(junk):
        k = int(np.flatnonzero(junk)[0])
        raise DropDataError(where, column, f"numbers; row {k + 1} holds {shown(str(series.iloc[k]))}")
    return vals


def expand_inputs(items) -> list[Path]:
    """Files named directly, in folders (``*.csv``) or by glob patterns."""
    import glob

    out = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(p.glob("*.csv"))
            if not found:
                raise DropDataError(str(p), None, "a folder with trajectory files (*.csv); it has none")
            out.extend(found)
        elif any(ch in str(item) for ch in "*?["):
            found = sorted(Path(f) for f in glob.glob(str(item)))
            if not found:
                raise DropDataError(str(item), None, "a pattern matching trajectory files; it matches none")
            out.extend(found)
        else:
            out.append(p)
    return out
