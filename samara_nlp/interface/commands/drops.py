"""``samara track``, ``samara kinematics``, ``samara stats``: drop videos to
trajectories, trajectories to kinematics, drops to statistics ([samara-dyn]).

    samara track --front FRAMES --bottom FRAMES --fps 1500 --scale "0.1 mm" --out traj.csv
    samara kinematics traj.csv [MORE.csv | FOLDER | "GLOB"] --mass "0.4 g" [--blades N] [--json] [--out F]
    samara stats drops.parquet --response transition_time_s --by mass_g,area_mm2 [--where psi_deg=0]

FRAMES is a video file or a folder of images. Outputs are written to a
temporary file and renamed at the end: bad input (exit 2) leaves nothing.
"""
from __future__ import annotations

import logging

import json
import sys
import math
import os
from pathlib import Path


from ...core.errors import CaseError


def register(subparsers):
    p = subparsers.add_parser("track", help="track a falling seed in front and bottom views (video or image folder)",
                              description="Track a falling seed in two orthographic views (OpenCV ellipse fits).")
    p.add_argument("--front", required=True, metavar="FRAMES", help="front view: a video file or a folder of images")
    p.add_argument("--bottom", required=True, metavar="FRAMES", help="bottom view: a video file or a folder of images")
    p.add_argument("--fps", required=True, help="camera frame rate, e.g. 1500 (or '1500 Hz')")
    p.add_argument("--scale", required=True, help='size of one pixel in both views, e.g. "0.1 mm"')
    p.add_argument("--out", required=True, metavar="TRAJ.csv", help="trajectory table (one row per frame)")
    p.add_argument("--background", choices=("median", "none"), default="median",
                   help="divide out the light behind the seed, estimated over the record (median, the default: "
                        "survives gradients, flicker and struts), or segment the raw frames (none)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (it shows on a terminal only)")
    p.add_argument("--json", action="store_true", help="print a summary as JSON")
    p.set_defaults(func=run_track)

    p = subparsers.add_parser("kinematics", help="descent speed, thrust, rotation and coning rates of tracked drops",
                              description="Kinematics, thrust and rates of one drop, or one row per drop for many.")
    p.add_argument("inputs", nargs="+", metavar="TRAJ", help="trajectory CSV files, folders of them, or glob patterns")
    p.add_argument("--mass", help='seed mass, e.g. "0.4 g" (else a mass_<unit> column of --meta; thrust needs it)')
    p.add_argument("--blades", help="number of blades (default: the number of wing-tip tracks in the file)")
    p.add_argument("--fps", help="frame rate, for tables with a frame column instead of t_<unit>")
    p.add_argument("--scale", help='size of one pixel, e.g. "0.1 mm", for pixel columns')
    p.add_argument("--meta", metavar="DROPS.csv", help="per-drop facts (a 'file' column, then e.g. mass_g, area_mm2) "
                   "copied into the rows")
    p.add_argument("--out", metavar="F", help="one row per drop (.csv or .parquet)")
    p.add_argument("--series", metavar="F.csv", help="per-frame smoothed series of a single drop")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--resume", action="store_true",
                   help="with --out and many drops: reuse the drops already in the journal OUT.parts/drops.jsonl")
    p.set_defaults(func=run_kinematics)

    p = subparsers.add_parser("stats", help="t-tests and one-way ANOVA of a drop response against factors",
                              description="Independent t-tests and one-way ANOVA with effect sizes, per factor.")
    p.add_argument("table", help="per-drop table (.parquet/.csv) or a per-configuration summary (mean/std/n columns)")
    p.add_argument("--response", required=True, help="response column, e.g. transition_time_s (or u for u_mean_m_s)")
    p.add_argument("--by", required=True, help="comma-separated factor columns, e.g. mass_g,area_mm2")
    p.add_argument("--where", help="keep rows with these values, e.g. psi_deg=0,radius_curvature_mm=65")
    p.add_argument("--bins", default="3", help="quantile groups of a continuous factor for the ANOVA (default 3)")
    p.add_argument("--max-levels", default="12", help="a factor with at most this many values is grouped by value")
    p.add_argument("--std", choices=["population", "sample"], default=None,
                   help="summary input: the std columns are population (ddof 0, default) or sample std")
    p.add_argument("--equal-var", action="store_true", help="Student's t-test instead of Welch's")
    p.add_argument("--json", action="store_true", help="print the tests as JSON")
    p.add_argument("--out", metavar="F", help="write the table of tests (.csv, .parquet or .json)")
    p.set_defaults(func=run_stats)


# ---------------------------------------------------------------------------- option parsing
# plausible ranges of the options (docs/limits.md): a seed or a decelerator, a lab camera
LIMITS = {"--mass": (1e-7, 100.0, "kg"), "--scale": (1e-9, 1.0, "m"), "--fps": (1e-3, 1e7, "frames/s")}
MAX_BLADES = 64


def _scale(text):
    """The size of one pixel: "0.1 mm", or as it is often written, "0.1 mm/px" ("mm/px" was refused as "not a
    bare number": pint reads px as a dimensionless count)."""
    import re

    body = re.sub(r"\s*(/|\bper\b)\s*(px|pixels?)\s*$", "", str(text), flags=re.I)
    return _quantity(body, "m", "--scale") if body != str(text) and body.strip() else _quantity(text, "m", "--scale")


_NOT_PLAIN = None


def _plain_units(text, flag, expected):
    """A camera's frame rate and pixel size are plain times and lengths: pint reads ``300 rad/s`` as a rate
    (47.7 frames/s), ``300 percent/s`` as 3 and ``0.5 px`` as a CSS pixel (0.13 mm); refused (by name:
    pint is not imported for this)."""
    import re

    global _NOT_PLAIN
    if _NOT_PLAIN is None:
        _NOT_PLAIN = re.compile(r"(?<![a-z])(rad|radians?|deg|degrees?|turns?|rev|revolutions?|cycles?|rpm|percent|"
                                r"permille|ppm|ppb|count|px|pixels?|dots?|arcmin|arcsec)(?![a-z])|[%°‰]", re.I)
    m = _NOT_PLAIN.search(str(text))
    if m is not None:
        raise CaseError(flag, str(text), f"{expected}, without {m.group()!r} in its unit")


def _quantity(text, unit, flag, *, positive=True):
    from ...core.units import UnitError, to_si
    _plain_units(text, flag, {"Hz": "a frame rate in frames per second (Hz, 1/s)",
                              "m": "the size of one pixel as a length (e.g. '0.1 mm')"}.get(unit, f"a quantity in {unit}"))
    try:
        v, _ = to_si(text, unit)
    except UnitError as exc:
        raise CaseError(flag, str(text), str(exc)) from None
    if positive and not v > 0:
        raise CaseError(flag, str(text), "a positive value")
    _plausible(v, flag, text)
    return v


def _plausible(v, flag, text):
    lo, hi, unit = LIMITS.get(flag, (-math.inf, math.inf, ""))
    if not lo <= v <= hi:
        raise CaseError(flag, str(text), f"a value from {lo:g} to {hi:g} {unit} (got {v:.6g} {unit})")


def _fps(text, flag="--fps"):
    from ...core.limits import plain_float

    import re

    # "300 fps" and "300 frames/s", as the tool itself writes a rate, are 300 Hz
    text = re.sub(r"\s*(fps|frames?\s*/\s*s(ec(ond)?)?|frames?\s+per\s+second)\s*$", " Hz", str(text), flags=re.I)
    v = plain_float(str(text))               # "1_500" was read as 1500
    if not math.isfinite(v) and any(ch.isalpha() for ch in str(text)) and str(text).strip().lower() not in (
            "nan", "inf", "-inf", "+inf", "infinity"):
        v = _quantity(text, "Hz", flag)      # "1500 Hz": frames per second (a frame rate counts frames)
    if not (math.isfinite(v) and v > 0):
        raise CaseError(flag, str(text), "a positive frame rate in frames per second, e.g. 1500")
    _plausible(v, "--fps", text)
    return v


def _whole(text, flag, low=1, high=None):
    from ...core.limits import whole_number

    return whole_number(str(text), flag, low, high)


def _json_ready(v):
    import numpy as np
    if isinstance(v, dict):
        return {k: _json_ready(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_ready(x) for x in v]
    if isinstance(v, (np.floating, float)):
        return float(v) if math.isfinite(float(v)) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


# ---------------------------------------------------------------------------- track
def run_track(args) -> int:
    from ...drops.io import FrameSource
    from ..outputs import write_table
    from ...drops.tracking import TrackOptions, track

    fps = _fps(args.fps)
    scale = _scale(args.scale)
    from ..outputs import check_writable

    check_writable(args.out, "--out", (".csv",))
    front = FrameSource(args.front, what="--front")
    bottom = FrameSource(args.bottom, what="--bottom")
    same = [os.stat(v) for v in (args.front, args.bottom) if os.path.exists(v)]
    if len(same) == 2 and (same[0].st_dev, same[0].st_ino) == (same[1].st_dev, same[1].st_ino):
        # one recording read as both views gave a trajectory whose height is its own sideways motion (exit 0)
        raise CaseError("--bottom", str(args.bottom), f"the bottom view: another recording than the --front "
                        f"{args.front} (the same file is given for both views)")
    header_rates = []
    for view, src in (("--front", front), ("--bottom", bottom)):
        if src.fps is not None and abs(src.fps - fps) > 0.01 * fps:     # a wrong --fps scales every rate
            header_rates.append(f"{view} {src.path}: its header gives {src.fps:.6g} frames/s, --fps {fps:.6g} (used)")
            logging.getLogger(__name__).warning("%s", header_rates[-1])
    df = track(front, bottom, fps=fps, scale=scale, progress=args.progress,
               opts=TrackOptions(background=args.background))
    header = [f"samara track: front {args.front}, bottom {args.bottom}; {fps:g} frames/s; one pixel = {scale:g} m",
              "world x, y horizontal, z up; bottom view (col, row) = (x, y), front view (col, row) = (y, -z)",
              "lost = 1 where the seed was not found in a view, or was partly behind a static object "
              "(its positions left empty)",
              f"background: {args.background}"] + header_rates
    stopped = df.attrs.get("interrupted")
    if stopped:
        done, total = stopped
        header.append(f"interrupted after {done} of {total if total is not None else 'the'} frames: "
                      "the frames tracked up to then only")
    write_table(df, args.out, header_lines=header)
    if stopped:
        from ...numerics.interrupt import consume

        consume()
        print(f"samara track: interrupted after {done}{f' of {total}' if total is not None else ''} frames; the "
              f"frames tracked are written to {args.out} (the notes of its .json sidecar say so); run the command again for the "
              "whole record", file=sys.stderr)
        return 130
    lost = int(df["lost"].sum())
    from ...core.names import SCHEMA_VERSION
    lossy = len(df) > 0 and lost > LOST_FRAMES_LIMIT * len(df)
    summary = {"schema_version": SCHEMA_VERSION, "out": args.out, "frames": len(df), "frames_lost": lost, "fps": fps,
               "scale_m": scale, "complete": not lossy and not (front.short_by() or bottom.short_by())}
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"tracked {len(df)} frames ({lost} lost) -> {args.out}")
    short = [why for why in (front.short_by(), bottom.short_by()) if why]
    if short:
        summary_note = "; ".join(short)
        print(f"samara track: {summary_note}: the frames read are written, the rest of the record is missing "
              "(exit 3)", file=sys.stderr)
        return 3
    if lossy:
        print(f"samara track: {lost} of {len(df)} frames lost (more than {100 * LOST_FRAMES_LIMIT:g} %): the record "
              "is written, but its kinematics rest on the frames found (exit 3)", file=sys.stderr)
        return 3
    return 0


LOST_FRAMES_LIMIT = 0.5    # more frames lost than this share makes a track incomplete: exit 3


# ---------------------------------------------------------------------------- kinematics
def _meta_table(path):
    from ...drops.io import read_table

    meta = read_table(path)
    if "file" not in meta.columns:
        raise CaseError(str(path), "file", "a 'file' column naming each trajectory")
    meta = meta.reset_index(drop=True).copy()
    seen = {}
    for i, name in enumerate(meta["file"]):   # two rows for one drop: meta.loc gave both, and one was used
        key = _path_parts(name)
        if key in seen:
            raise CaseError(str(path), str(name), f"one row per trajectory file (rows {seen[key] + 1} and {i + 1} "
                            "both name it)")
        seen[key] = i
    return meta


def _path_parts(name):
    return tuple(q for q in Path(str(name).strip()).parts if q not in (".", ""))


def _meta_rows(meta, files, where):
    """The --meta row of each trajectory: the row whose 'file' is the longest tail of the trajectory's path
    (``drop1.csv``, or ``psi0/drop1.csv`` where two folders hold a drop1.csv; by file name alone, two drops
    of one name got one row's facts, or both rows as one); every drop its own row."""
    import os

    keys = [_path_parts(n) for n in meta["file"]]
    rows, owner = {}, {}
    for f in files:
        full = Path(os.path.abspath(f)).parts
        hits = [i for i, k in enumerate(keys) if k and full[len(full) - len(k):] == k]
        if not hits:
            raise CaseError(where, f.name, f"a row for every trajectory (column 'file'; none names {f})")
        i = max(hits, key=lambda i: len(keys[i]))
        if i in owner:
            raise CaseError(where, str(meta["file"][i]), f"a row for each trajectory; this one is the row of both "
                            f"{owner[i]} and {f} (name their folders, e.g. a/{f.name})")
        owner[i], rows[f] = f, meta.iloc[i]
    return rows


def _refuse_repeated(files):
    """Each drop once (a file named twice, or by a folder and a pattern, was two rows of one drop)."""
    import os

    seen = {}
    for f in files:
        real = os.path.realpath(f)
        if real in seen:
            raise CaseError(str(f), None, f"each trajectory once (it is given twice, as {seen[real]} and {f})")
        seen[real] = str(f)


def _mass_from(row, where):
    """The mass of a --meta row from its mass_<unit> column(s), in kg (None without one)."""
    cols = [c for c in row.index if str(c).startswith("mass_")]
    masses = [_one_mass(row, c, where) for c in cols]
    for c, m in zip(cols[1:], masses[1:]):        # mass_g and mass_kg: the first was read, whatever the second held
        if abs(m - masses[0]) > 1e-6 * masses[0]:
            raise CaseError(where, c, f"one mass column, or columns that agree ({cols[0]} gives another mass)")
    return masses[0] if masses else None


def _one_mass(row, c, where):
    from ...core.units import UnitError, to_si

    unit = c[5:]
    try:
        factor = to_si(f"1 {unit}", "kg")[0]
    except (UnitError, ValueError):
        raise CaseError(where, c, f"a mass with a unit in the column name (e.g. mass_g); {unit!r} is none") from None
    try:
        v = float(row[c])
    except (TypeError, ValueError, OverflowError):
        v = float("nan")
    lo, hi, _ = LIMITS["--mass"]
    if not (math.isfinite(v) and lo <= v * factor <= hi):
        raise CaseError(where, c, f"a mass from {lo:g} to {hi:g} kg for {row.get('file', row.name)}, "
                        f"not {str(row[c])!r} {unit}")
    return v * factor


class _DropJournal:
    """One JSON line per analysed drop beside ``--out`` (``OUT.parts/drops.jsonl``), so an interrupted batch keeps
    its drops; ``--resume`` reuses those whose file (path, size, modification time), per-drop facts and options are
    unchanged. Removed once the table is written."""

    def __init__(self, out, resume, options):
        from ..outputs import Journal

        self._j = Journal(out, "drops.jsonl", resume, valid=lambda r: isinstance(r.get("row"), dict))
        self.path = self._j.path
        self.options = json.dumps([_json_ready(o) for o in options])

    def _key(self, f, extra):
        st = Path(f).stat()
        facts = json.dumps({str(k): _json_ready(v) for k, v in extra.items()}, sort_keys=True)
        return f"{Path(f).resolve()}|{st.st_size}|{st.st_mtime_ns}|{facts}|{self.options}"

    def get(self, f, extra):
        rec = self._j.done.get(self._key(f, extra))
        return None if rec is None else rec["row"]

    def add(self, f, extra, row):
        self._j.add({"key": self._key(f, extra),
                     "row": {k: _json_ready(str(v) if isinstance(v, Path) else v) for k, v in row.items()}})

    def close(self):
        self._j.close()

    def refused(self):
        self._j.refused()

    def remove(self):
        self._j.remove()


def run_kinematics(args) -> int:
    import pandas as pd
    from ...drops.io import expand_inputs, read_trajectory
    from ..outputs import write_table
    from ...drops.kinematics import analyse

    mass = _quantity(args.mass, "kg", "--mass") if args.mass is not None else None
    blades = _whole(args.blades, "--blades", 1, MAX_BLADES) if args.blades is not None else None
    fps = _fps(args.fps) if args.fps is not None else None
    scale = _scale(args.scale) if args.scale is not None else None
    files = expand_inputs(args.inputs)
    from ...drops.io import regular_file

    for f in files:     # a missing one among many was a traceback of the journal's, after the drops before it
        regular_file(f, "trajectory table")
    _refuse_repeated(files)
    many = len(files) > 1 or any(Path(i).is_dir() or any(ch in i for ch in "*?[") for i in args.inputs)
    if args.series and many:
        raise CaseError("--series", args.series, "a single trajectory (the per-frame series of one drop)")
    from ..outputs import check_writable

    for flag, out, ok in (("--out", args.out, (".csv", ".parquet")), ("--series", args.series, (".csv",))):
        if out is not None:
            check_writable(out, flag, ok)
    meta = _meta_table(args.meta) if args.meta else None
    meta_rows = _meta_rows(meta, files, str(args.meta)) if meta is not None else None   # before any work
    if args.resume and not (args.out and many):
        raise CaseError("--resume", None, "--out F and several trajectories (the journal is kept beside F)")
    journal = _DropJournal(args.out, args.resume, (mass, blades, fps, scale)) if args.out and many else None
    rows, results = [], []
    from ..progress import Ticker
    from ...numerics import interrupt
    try:
        for f in (Ticker(files, "kinematics", args.progress) if len(files) > 1 else files):
            interrupt.check()           # Ctrl-C: stop between drops, the finished ones are in the journal
            extra = {}
            m = mass
            if meta is not None:
                r = meta_rows[f]
                extra = {k: v for k, v in r.items() if k != "file"}
                own = _mass_from(r, str(args.meta))
                if m is None:
                    m = own
                elif own is not None and abs(own - m) > 1e-6 * m:     # --mass was used, the row's mass_g kept
                    raise CaseError("--mass", args.mass, f"the mass of every drop or none: {args.meta} gives "
                                    f"{f.name} {own * 1e3:.6g} g (leave --mass out, or the mass column)")
            done = journal.get(f, extra) if journal is not None else None
            if done is not None:
                rows.append(done)
                continue
            traj = read_trajectory(f, fps=fps, scale=scale)
            if blades is not None and traj.tips and blades > len(traj.tips):
                raise CaseError("--blades", str(args.blades), f"at most the {len(traj.tips)} wing tips tracked in "
                                f"{f} (its tip columns)")
            k = analyse(traj, m, blades=blades)
            results.append(k)
            rows.append({**k.values, **extra})
            if journal is not None:
                journal.add(f, extra, rows[-1])
    except CaseError:                   # a drop refused: OUT.parts this run began was left beside OUT
        if journal is not None:
            journal.refused()
        raise
    except KeyboardInterrupt:
        interrupt.consume()
        if journal is not None:
            journal.close()
            print(f"samara kinematics: interrupted after {len(rows)} of {len(files)} drops; they are in "
                  f"{journal.path}: rerun with --resume for the rest", file=sys.stderr)
        else:
            print(f"samara kinematics: interrupted after {len(rows)} of {len(files)} drops", file=sys.stderr)
        return 130
    if args.out:
        df = pd.DataFrame(rows)
        df["file"] = df["file"].astype(str)
        write_table(df, args.out)
        if journal is not None:
            journal.remove()
    if args.series:
        write_table(results[0].series, args.series)
    if args.json:
        from ...core.names import SCHEMA_VERSION
        out = [_json_ready(r) for r in rows]
        print(json.dumps({"schema_version": SCHEMA_VERSION, "drops": out} if many else out[0], indent=2))
    else:
        for r in rows:
            _print_drop(r)
        if args.out:
            print(f"{len(rows)} drop{'s' if len(rows) != 1 else ''} -> {args.out}")
    return 0


def _fmt(v, sd=None, scale=1.0, digits=4):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    s = f"{v * scale:.{digits}g}"
    if sd is not None and math.isfinite(sd):
        s += f" ± {sd * scale:.2g}"
    return s


def _print_drop(r):
    print(f"{r['file']}: {r['frames']} frames ({r['frames_lost']} lost), {r['fps']:.6g} frames/s")
    print(f"  descent speed      {_fmt(r['descent_speed_m_s'], r['descent_speed_sd_m_s'])} m/s"
          f"{'' if r['steady_state_reached'] else '  (no steady state reached: last frames)'}")
    print(f"  acceleration       {_fmt(r['acceleration_m_s2'], r['acceleration_sd_m_s2'])} m/s^2 (downward)")
    print(f"  thrust             {_fmt(r['thrust_n'], r['thrust_sd_n'], 1e3)} mN   "
          f"specific {_fmt(r['specific_thrust_n_per_kg'], r['specific_thrust_sd_n_per_kg'], 1.0)} N/kg")
    rot = _fmt(r["rotation_rate_hz"], r["rotation_rate_sd_hz"])
    line = r.get("rotation_line") or f"harmonic {r['rotation_harmonic']}"
    src = f"  [{r['rotation_source']}: {line}]" if r["rotation_source"] else ""
    print(f"  rotation rate      {rot} Hz{src}")
    if r.get("rotation_sense"):
        print(f"  rotation sense     {r['rotation_sense']}")
    if r.get("rotation_evidence"):
        print(f"  rotation evidence  {r['rotation_evidence']}")
    print(f"  cone angle         {_fmt(r['cone_angle_deg'], r['cone_angle_sd_deg'])} deg   "
          f"coning rate {_fmt(r['coning_rate_hz'], r['coning_rate_sd_hz'])} Hz")
    if r.get("coning_reason"):
        print(f"  coning rate n/a    {r['coning_reason']}")
    rad = (f"{_fmt(r['precession_radius_m'], None, 1e3)} mm" if r["precession_radius_m"] is not None else
           f"{_fmt(r['precession_radius_px'])} px" if r["precession_radius_px"] is not None else "n/a")
    print(f"  precession radius  {rad}" + (f"   ({r['precession_reason']})" if r.get("precession_reason") else ""))
    tt = "none (the record starts in steady descent)" if r["transition_time_s"] is None else \
        f"{r['transition_time_s']:.4g} s (free fall until {_fmt(r['free_fall_end_s'])} s)"
    print(f"  transition time    {tt}")


# ---------------------------------------------------------------------------- stats
def _where(text):
    out = {}
    if not text:
        return out
    for part in text.split(","):
        if "=" not in part:
            raise CaseError("--where", text, "NAME=VALUE pairs separated by commas, e.g. psi_deg=0")
        from ...core.limits import plain_float

        k, v = part.split("=", 1)
        x = plain_float(v)                 # "6_5" was read as 65
        if not math.isfinite(x):
            raise CaseError("--where", part, "a number after = (plain digits, e.g. 65)")
        if k.strip() in out:               # "psi_deg=0,psi_deg=6" matched no row, said as no match
            raise CaseError("--where", text, f"one value per column ({k.strip()} is given twice)")
        out[k.strip()] = x
    return out


def run_stats(args) -> int:
    import pandas as pd
    from ...drops.io import read_table
    from ..outputs import write_table
    from ...drops.statistics import compare, filter_rows

    factors = [f.strip() for f in args.by.split(",") if f.strip()]
    if not factors:
        raise CaseError("--by", args.by, "one or more factor columns separated by commas")
    twice = next((f for i, f in enumerate(factors) if f in factors[:i]), None)
    if twice is not None:                  # every test was run and written twice
        raise CaseError("--by", args.by, f"each factor once ({twice} is given twice)")
    if args.response in factors:           # the response against itself, exit 0
        raise CaseError("--by", args.by, f"factors other than the response ({args.response})")
    bins = _whole(args.bins, "--bins", 2, 100)
    max_levels = _whole(args.max_levels, "--max-levels", 2, 1000)
    if args.out:
        from ..outputs import check_writable

        check_writable(args.out, "--out", (".csv", ".parquet", ".json"))
    df = read_table(args.table)
    df = filter_rows(df, _where(args.where), source=str(args.table))
    if args.std is not None:            # it only reads a summary's std columns: with drop rows it was ignored
        from ...drops.statistics import Data

        if not Data(df, args.response, where=str(args.table)).summary:
            raise CaseError("--std", args.std, f"a summary table (mean, std and n columns of {args.response}); "
                            f"{args.table} holds one row per drop, whose spread is computed")
    rows = compare(df, args.response, factors, where=str(args.table), std_kind=args.std or "population",
                   max_levels=max_levels, bins=bins, equal_var=args.equal_var)
    from ...core.names import SCHEMA_VERSION
    doc = {"schema_version": SCHEMA_VERSION, "response": args.response, "tests": rows}
    if args.out:
        out = Path(args.out)
        if out.suffix == ".json":
            from ..outputs import write_json

            write_json(out, _json_ready(doc))
        else:
            write_table(pd.DataFrame([_table_row(r) for r in rows]), out)
    if args.json:
        print(json.dumps(_json_ready(doc), indent=2))
    else:
        print(stats_table(rows))
    failed = [r for r in rows if "error" in r]
    if failed:    # a table whose tests all said "at least two different values" ended exit 0
        print(f"samara stats: {len(failed)} of {len(rows)} tests could not be computed ({failed[0]['factor']} "
              f"{failed[0]['test']}: {failed[0]['error']}); what was computed is written (exit 3)", file=sys.stderr)
        return 3
    return 0


def _table_row(r) -> dict:
    """A test as a table row: lists as JSON text, the ANOVA's degrees of freedom as two numbers
    (``df`` held a number for a t-test and a pair for an ANOVA: a parquet column cannot)."""
    out = {}
    for k, v in r.items():
        if k == "df" and isinstance(v, list):
            out["df"], out["df_between"], out["df_within"] = float("nan"), v[0], v[1]
        else:
            out[k] = json.dumps(v) if isinstance(v, list) else v
    return out


def stats_table(rows) -> str:
    from ..tables import table

    head = ["response", "factor", "test", "groups", "n", "statistic", "p", "effect size"]
    body = []
    for r in rows:
        if "error" in r:
            body.append([r["response"], r["factor"], r["test"], "", "", "", "", r["error"]])
            continue
        if r["test"] == "one_way_anova":
            eff = f"eta2 {r['eta_squared']:.3f}, omega2 {r['omega_squared']:.3f}"
            stat = f"F({r['df'][0]},{r['df'][1]}) = {r['statistic']:.4g}"
            groups = r["grouping"]
        else:
            eff = f"d {r['cohens_d']:+.3f}, g {r['hedges_g']:+.3f}"
            stat = f"t({r['df']:.1f}) = {r['statistic']:+.4g}"
            groups = f"{r['groups'][0]} vs {r['groups'][1]}"
        body.append([r["response"], r["factor"], r["test"], groups, "+".join(map(str, r["n"])) if len(r["n"]) <= 3
                     else str(sum(r["n"])), stat, f"{r['p_value']:.3g}", eff])
    return table(head, body)
