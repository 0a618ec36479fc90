"""Figures (no screen needed): a solved case's distributions, and any table the
project writes (branches, spin curves, sweeps, uncertainty samples,
distributions, node coordinates, trajectories, drops, tests, validations).

Every axis is labelled from the one map of output names
(:func:`samara_nlp.core.names.label`: ``sink_rate_m_s`` -> "sink rate
[m/s]"), in a readable unit (a mass of 3.5e-4 kg is drawn in g; ``--x-unit``
/ ``--y-unit`` choose one), without offset ticks, with a legend wherever
there is more than one series; ``.png`` at ``dpi`` (default 200), or vector
``.pdf`` / ``.svg`` by the file's suffix.
"""
from __future__ import annotations

import contextvars
import inspect
import json
import math
import warnings
from contextlib import contextmanager
from pathlib import Path


def _usable_mplconfigdir():
    """MPLCONFIGDIR, or the folders matplotlib uses without it (``$XDG_CONFIG_HOME`` or ``~/.config``, and
    ``$XDG_CACHE_HOME`` or ``~/.cache``, + ``/matplotlib``: HOME a file or read-only), that cannot be made or
    written: one warning line, and matplotlib's cache in a temporary folder removed at exit (matplotlib's own
    two-line notice, and a 'mkdir -p failed', said the same at import)."""
    import os
    import sys

    for var in ("XDG_CONFIG_HOME", "XDG_CACHE_HOME"):    # relative: invalid, to be ignored (XDG spec);
        if os.environ.get(var, "").strip() and not os.path.isabs(os.environ[var].strip()):   # matplotlib used it
            del os.environ[var]                                  # relative to the working folder
    d = os.environ.get("MPLCONFIGDIR")
    if d:
        folders = [("MPLCONFIGDIR", d)]
    elif sys.platform.startswith(("linux", "freebsd")):
        folders = [(v, str(Path(os.environ.get(v) or Path.home() / sub) / "matplotlib"))
                   for v, sub in (("XDG_CONFIG_HOME", ".config"), ("XDG_CACHE_HOME", ".cache"))]
    else:
        return
    for var, d in folders:
        try:
            Path(d).mkdir(parents=True, exist_ok=True)
            if os.access(d, os.W_OK | os.X_OK):
                continue
            why = "not writable"
        except OSError as exc:
            why = exc.strerror or str(exc)
        import atexit
        import logging
        import shutil
        import tempfile

        tmp = tempfile.mkdtemp(prefix="samara-matplotlib-")
        atexit.register(shutil.rmtree, tmp, True)
        os.environ["MPLCONFIGDIR"] = tmp
        shown = f"MPLCONFIGDIR={d}" if var == "MPLCONFIGDIR" else f"matplotlib's folder {d} ({var} or HOME)"
        logging.getLogger("samara_nlp").warning("%s: %s; matplotlib's cache is a temporary folder for this run",
                                                shown, why)
        return


_usable_mplconfigdir()

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.figure  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..core.names import label as name_label  # noqa: E402
from ..core.names import unit_of  # noqa: E402
from ..core.case import MAX_MAGNITUDE  # noqa: E402
from ..core.errors import CaseError  # noqa: E402
from ..core.yamlread import listed, shown  # noqa: E402

FORMATS = (".png", ".pdf", ".svg")
# what a reader looks for first in a table of drops or solutions
KEY_OUTPUTS = ("sink_rate_m_s", "descent_speed_m_s", "spin_rate_hz", "rotation_rate_hz", "cone_angle_deg",
               "thrust_n", "coning_rate_hz", "transition_time_s")
# what a reader looks for first along a wing: the loading, then the shape
PROFILE_OUTPUTS = ("alpha_deg", "cl", "thrust_element_n", "torque_element_n_m", "deflection_m",
                   "local_cone_angle_deg", "inflow_angle_deg", "upflow_m_s")
DPI = 200
MAX_PIXELS = 100 * 10**6      # a PNG's pixels: 100 M (about 0.4 GB of RGBA)
STYLE = {
    "axes.formatter.useoffset": False,     # no "+2.251" above an axis: the values as they are
    "axes.formatter.limits": (-4, 5),
    "axes.grid": True, "grid.alpha": 0.3,
    "font.size": 9.5, "axes.labelsize": 9.5, "axes.titlesize": 10, "legend.fontsize": 8.5,
    "xtick.labelsize": 8.5, "ytick.labelsize": 8.5, "lines.linewidth": 1.5,
    "legend.frameon": True, "legend.framealpha": 0.85,
}

# readable units for SI columns: the first whose median magnitude falls in [0.1, 1000)
_PREFIXED = {
    "kg": [("kg", 1.0), ("g", 1e3), ("mg", 1e6)],
    "m": [("m", 1.0), ("mm", 1e3), ("µm", 1e6)],
    "N": [("N", 1.0), ("mN", 1e3), ("µN", 1e6)],
    "N·m": [("N·m", 1.0), ("mN·m", 1e3), ("µN·m", 1e6), ("nN·m", 1e9)],
    "Pa": [("Pa", 1.0), ("kPa", 1e-3), ("MPa", 1e-6), ("GPa", 1e-9)],
    "s": [("s", 1.0), ("ms", 1e3)],
}
_PINT = {"N·m": "N*m", "kg·m²": "kg*m^2", "m²": "m^2", "mm²": "mm^2", "m/s²": "m/s^2", "kg/m³": "kg/m^3",
         "kg/m²": "kg/m^2", "N·m·s": "N*m*s", "µm": "um", "µN": "uN", "µN·m": "uN*m", "mN·m": "mN*m",
         "nN·m": "nN*m", "%": "percent"}


class PlotError(ValueError):
    """A table or an option the figures cannot use (the CLI reports it as bad input)."""


def check_out(out) -> Path:
    out = Path(out)
    if out.suffix.lower() not in FORMATS:
        raise PlotError(f"--out: {out}: a figure file ending in {', '.join(FORMATS)} (.pdf and .svg are vector)")
    return out


def _save(fig, out, dpi):
    out = check_out(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    finish(fig)
    # the same figure, the same file: no creation date (PDF, SVG) and no random clip-path ids (SVG)
    suffix = str(out).lower().rsplit(".", 1)[-1]
    meta = {"pdf": {"CreationDate": None}, "svg": {"Date": None}}.get(suffix)
    w, h = fig.get_size_inches()
    d = dpi or DPI
    if suffix == "png" and w * h * d * d > MAX_PIXELS:
        # 2400 dpi on a 13 x 7 in figure was 534 M pixels, 4.8 GB (a MemoryError traceback under 3 GB)
        plt.close(fig)
        top = int((MAX_PIXELS / (w * h)) ** 0.5)
        raise PlotError(f"--dpi: {d}: at most {top} for this {w:.3g} x {h:.3g} in figure (a PNG of at most "
                        f"{MAX_PIXELS // 10**6} M pixels; PDF and SVG have no pixels)")
    with plt.rc_context({"svg.hashsalt": "samara"}):
        fig.savefig(out, dpi=dpi or DPI, bbox_inches="tight", **({"metadata": meta} if meta else {}))
    plt.close(fig)
    return out


# ---------------------------------------------------------------------------- units on axes
# the units the user typed for a table's columns while it is drawn (its metadata's display_units)
_TYPED = contextvars.ContextVar("typed_units", default={})


def axis(name, values, unit=None):
    """(values in the unit shown, axis label) for a column: ``unit`` (any unit pint converts
    the column's to), else the unit the user typed for it (the table's metadata), else its
    own unit or a readable prefixed one."""
    v = np.asarray(values, float)
    factor, shown_unit = _scale(name, v, unit)
    return v * factor, name_label(name, shown_unit)


def _scale(name, v, unit=None):
    """(factor, unit shown or None for the column's own) of :func:`axis`: a line drawn beside the
    column's values (a steady state) is converted by the same factor."""
    unit = unit or _TYPED.get().get(name)
    col_unit = unit_of(name)
    if unit:
        if col_unit is None:
            raise PlotError(f"{name}: the column carries no unit to convert to {unit!r}")
        from ..core.units import Quantity, UnitError, magnitude_in, parse_quantity

        try:
            parse_quantity(f"1 {unit}")
            factor = magnitude_in(Quantity(1.0, _PINT.get(col_unit, col_unit) or "dimensionless"), unit)
        except (UnitError, Exception):
            raise PlotError(f"{name}: cannot show {col_unit or 'a dimensionless number'} in {unit!r}") from None
        return factor, unit
    options = _PREFIXED.get(col_unit or "")
    finite = np.abs(v[np.isfinite(v) & (v != 0)])
    if options and finite.size:
        med = float(np.median(finite))
        for u, f in options:
            if 0.1 <= med * f < 1000:
                return f, u
    return 1.0, None


def finish(fig):
    """What every figure gets before it is written: an x label on each panel whose data
    another panel of the figure labels (same x limits), so no column is left unlabelled."""
    axes = [a for a in fig.axes if a.name == "rectilinear" and a.xaxis.get_visible()]
    labelled = [a for a in axes if a.get_xlabel()]
    added = False
    for a in axes:
        if a.get_xlabel() or not a.get_visible() or not a.axison:
            continue
        x0 = a.get_position().x0
        if any(abs(b.get_position().x0 - x0) < 1e-3 for b in labelled):
            continue            # its column is labelled under its lowest panel
        lo, hi = a.get_xlim()
        for b in labelled:
            blo, bhi = b.get_xlim()
            if abs(blo - lo) + abs(bhi - hi) <= 0.02 * max(abs(hi - lo), 1e-300):
                a.set_xlabel(b.get_xlabel())
                added = True
                break
    if added:
        import warnings

        with warnings.catch_warnings():       # 3-D axes: tight_layout may say it cannot do better
            warnings.simplefilter("ignore")
            fig.tight_layout()


@contextmanager
def _finishing(dpi):
    """While a model's own plot function runs, its ``savefig`` writes a finished figure
    (:func:`finish`) at the command's resolution."""
    from matplotlib.figure import Figure

    real = Figure.savefig

    def savefig(self, fname, *args, **kwargs):
        finish(self)
        kwargs["dpi"] = dpi
        kwargs.setdefault("bbox_inches", "tight")
        return real(self, fname, *args, **kwargs)

    Figure.savefig = savefig
    try:
        yield
    finally:
        Figure.savefig = real


def _panel_grid(n, ncol=3, width=3.4, height=2.5):
    ncol = min(ncol, max(n, 1))
    nrow = int(math.ceil(max(n, 1) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(width * ncol, height * nrow), squeeze=False)
    return fig, axes, nrow, ncol


def _finish_grid(axes, n, nrow, ncol, xlabel):
    for ax in axes.flat[n:]:
        ax.axis("off")
    for c in range(ncol):           # an x label under the lowest panel of every column
        rows = [r for r in range(nrow) if r * ncol + c < n]
        if rows:
            axes[rows[-1], c].set_xlabel(xlabel)


# ---------------------------------------------------------------------------- a solved case
def plot_solution(case, system, sol, out, *, dpi=None):
    """One panel per distribution against the model's station coordinate; a model
    may supply its own ``plot(case, system, sol, out[, dpi])`` in its spec."""
    custom = case.spec.plot
    if custom is not None:
        kw = {"dpi": dpi} if dpi and "dpi" in inspect.signature(custom).parameters else {}
        with plt.rc_context(STYLE), _finishing(dpi or DPI):
            fig = custom(case, system, sol, out, **kw)
        if isinstance(fig, matplotlib.figure.Figure):       # a model that draws and leaves the saving to us
            finish(fig)
            return _save(fig, out, dpi)
        return out
    table = system.profile_table(sol.x_vec, sol.p_vec)
    if table is None:
        raise PlotError(f"model '{case.model}' has no distributions to plot")
    xcol = case.spec.profile_x or table.columns[0]
    o = sol.outputs
    shown = [k for k in ("sink_rate_m_s", "spin_rate_hz", "cone_angle_deg") if k in o]
    head = ", ".join(f"{name_label(k).split(' [')[0]} {o[k]:.4g} {unit_of(k)}" for k in shown)
    ys = _key_columns(table, 6, exclude=(xcol, "arm_m") if _arm_series(table, xcol) else (xcol,),
                      first=PROFILE_OUTPUTS)
    return _panels(table, xcol, ys, out, title=f"{case.name}: {head}", dpi=dpi)


def _panels(df, xcol, ycols, out, *, title="", dpi=None, xunit=None, yunit=None, stages=None, steady=None):
    """One panel per column against ``xcol``: the columns asked for, else a few key ones
    (:func:`_key_columns`, at most 4); ``stages`` a text column whose changes are marked; ``steady``
    the table's steady state (:func:`_steady_state`), a dashed line per panel. Along a radius with
    a signed arm (``arm_m``) the annuli behind the mass centre are a series of their own."""
    series = _arm_series(df, xcol)
    ycols = ycols or _key_columns(df, 4, exclude=(xcol, "arm_m") if series else (xcol,))
    n = len(ycols)
    return _column_panels(df, xcol, ycols, out, dict(ncol=1 if n == 1 else (3 if n > 4 else 2),
                                                      width=4.0 if n > 4 else 4.6, height=3.0),
                          dict(fmt="-", marker="." if len(df) <= 40 else None, ms=4),
                          dpi=dpi, xunit=xunit, yunit=yunit, title=title, stages=stages, series=series,
                          steady=steady)


def _arm_series(df, xcol):
    """[(legend text, row mask, marks)] where ``xcol`` is the radius ``r_m`` and a signed arm ``arm_m``
    puts some annuli behind the mass centre (arm < 0) and some ahead: the radius of those behind runs
    back towards the axis, so one line through all rows doubled back. None otherwise."""
    if xcol != "r_m" or "arm_m" not in df.columns or df["arm_m"].dtype.kind not in "fiu":
        return None
    behind = df["arm_m"].to_numpy(float) < 0
    if not behind.any() or behind.all():
        return None
    return [("behind the mass centre", behind, dict(color="C1", ls="--", marker="s", mfc="w", ms=4)),
            ("ahead of it", ~behind, dict(color="C0", ls="-", marker="o", ms=3))]


def _steady_state(df, xcol):
    """A time history's steady state from its metadata (``samara simulate`` writes it): (values by
    column, stable True/False/None), or None (no time axis, no such key, or nothing usable)."""
    st = (df.attrs.get("samara") or {}).get("steady_state")
    if xcol != "t_s" or not isinstance(st, dict) or not isinstance(st.get("values"), dict):
        return None
    vals = {c: float(v) for c, v in st["values"].items() if c in df.columns and isinstance(v, (int, float))
            and not isinstance(v, bool) and math.isfinite(v)}
    stable = st.get("stable")
    return (vals, stable if isinstance(stable, bool) else None) if vals else None


def _column_panels(df, x, ys, out, grid, marks, *, dpi=None, xunit=None, yunit=None, title="", stages=None,
                   series=None, steady=None):
    """One panel per column of ``ys`` against ``x``: ``grid`` for :func:`_panel_grid`, ``marks`` for
    ``ax.plot`` (its ``fmt`` the format string); ``series`` [(label, row mask, marks)] drawn apart, each
    in ``x`` order; ``steady`` (values by column, stable) a dashed line on the panels it has a value for."""
    from matplotlib.lines import Line2D

    marks = dict(marks)
    fmt = marks.pop("fmt")
    with plt.rc_context(STYLE):
        fig, axes, nrow, ncol = _panel_grid(len(ys), **grid)
        xv, xl = axis(x, df[x].to_numpy(float), xunit)
        drawn_steady = False
        for ax, c in zip(axes.flat, ys):
            raw = df[c].to_numpy(float)
            yv, yl = axis(c, raw, yunit)
            if series is None:
                ax.plot(xv, yv, fmt, **marks)
            else:
                for lab, m, style in series:
                    order = np.flatnonzero(m)[np.argsort(xv[m], kind="stable")]
                    style = dict(style) if marks.get("marker") else {k: v for k, v in style.items()
                                                                      if k not in ("marker", "mfc")}
                    ax.plot(xv[order], yv[order], **dict(marks, **style), label=lab)
            if steady is not None and c in steady[0]:
                f, _ = _scale(c, raw, yunit)
                ax.axhline(steady[0][c] * f, color="C3", ls="--", lw=1.2, zorder=3)
                drawn_steady = True
            ax.set_ylabel(yl)
            _zero_line(ax, yv)
        if stages is not None:
            _mark_stages(axes.flat[:len(ys)], xv, df[stages].astype(str).to_numpy())
        if series is not None:
            axes.flat[0].legend(loc="best", title="annuli")
        elif drawn_steady:
            what = {True: "stable", False: "unstable", None: "stability not known"}[steady[1]]
            axes.flat[0].legend(handles=[Line2D([], [], color="C0", label="simulation"),
                                         Line2D([], [], color="C3", ls="--", lw=1.2, label=f"steady state ({what})")],
                                loc="best")
        _finish_grid(axes, len(ys), nrow, ncol, xl)
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        return _save(fig, out, dpi)


def _mark_stages(axes, x, stage):
    """A dotted vertical line where the stage changes, named on the first panel."""
    change = np.flatnonzero(stage[1:] != stage[:-1]) + 1
    for k, ax in enumerate(axes):
        for i in change:
            ax.axvline(x[i], color="0.4", ls=":", lw=1.0)
            if k == 0:
                ax.annotate(f"{stage[i - 1]} -> {stage[i]}".replace("_", " "), (x[i], 1.0),
                            xycoords=("data", "axes fraction"), xytext=(3, -10), textcoords="offset points",
                            fontsize=7.5, color="0.3", bbox=dict(fc="w", ec="none", alpha=0.8, pad=1.0))


def _numeric(df):
    return [c for c in df.columns if df[c].dtype.kind in "fiu" and df[c].dtype.kind != "b"]


# ---------------------------------------------------------------------------- tables
def read_table(path):
    """A table the project wrote: CSV (``#`` header lines allowed), parquet, or a JSON
    document holding rows (validate's ``results``, stats' list of tests, ...)."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():          # a FIFO or a folder was "no such file"
        raise PlotError(f"{path}: " + ("a table that is a regular file, not a folder, FIFO or device"
                                       if path.exists() else "a symbolic link to a table; it leads nowhere (a "
                                       "loop, or its target is missing)" if path.is_symlink() else "no such file"))
    from ..drops.io import regular_file

    regular_file(path, "table")      # at most 64 MB, as every other table reader (a table of any size was read)
    df = _read_rows(path)
    if df.empty:
        raise PlotError(f"{path}: a table with rows to plot (it has none)")
    from ..core.serialize import read_table_meta

    df.attrs["samara"] = read_table_meta(path)       # schema version, case, units, the units the user typed
    return df


def _read_rows(path):
    import pandas as pd

    from ..drops.io import MAX_TRAJECTORY_ROWS

    suffix = path.suffix.lower()
    try:
        if suffix == ".parquet":
            import pyarrow.parquet as pq

            rows = pq.ParquetFile(path).metadata.num_rows      # counted from the footer, before the columns
            if rows > MAX_TRAJECTORY_ROWS:                      # are read (a compressed column is small on disk)
                raise PlotError(f"{path}: a table of at most {MAX_TRAJECTORY_ROWS} rows, not {rows}")
            return _numbers_checked(pd.read_parquet(path), path)
        if suffix == ".csv":
            from ..drops.io import check_csv_shape

            check_csv_shape(path, str(path))       # a column named twice, a row cut off
            with open(path, encoding="utf-8") as fh:
                first = fh.readline()
            comment = "#" if first.startswith("#") else None
            # pandas renames a second 'mass_g' to 'mass_g.1' silently: a table samara wrote names each once
            head = [str(c).strip() for c in pd.read_csv(path, comment=comment, header=None, nrows=1).iloc[0]]
            twice = next((c for i, c in enumerate(head) if c in head[:i]), None)
            if twice is not None:
                raise PlotError(f"{path}: {shown(twice)}: column names given once (this one is given twice)")
            return _numbers_checked(pd.read_csv(path, comment=comment), path)
        if suffix == ".json":
            doc = json.loads(path.read_text(encoding="utf-8"))
            rows = doc if isinstance(doc, list) else next(
                (doc[k] for k in ("results", "points", "roots", "sensitivities", "outputs") if
                 isinstance(doc.get(k), list) and doc[k]), None)
            if not rows or not all(isinstance(r, dict) for r in rows):
                raise PlotError(f"{path}: a JSON document with rows to plot (e.g. samara validate --out)")
            if len(rows) > MAX_TRAJECTORY_ROWS:
                raise PlotError(f"{path}: a table of at most {MAX_TRAJECTORY_ROWS} rows, not {len(rows)}")
            return pd.json_normalize(rows)
    except (PlotError, CaseError):
        raise
    except Exception as exc:   # pandas and pyarrow raise many kinds for a file that is not a table
        raise PlotError(f"{path}: not a readable table ({type(exc).__name__}: {str(exc)[:120]})") from None
    raise PlotError(f"{path}: a table (.csv, .parquet) or a JSON document the project wrote")


def _numbers_checked(df, path):
    """A table's columns of quantities hold numbers: a cell of text among them (``fast``, ``1,2``) made
    the column text, drawn as bars or left out (exit 0); a value beyond 1e30 (the project's magnitudes,
    docs/limits.md) was a traceback of matplotlib's transforms."""
    import pandas as pd

    for c in df.columns:
        col = df[c]
        if col.dtype.kind == "O" and unit_of(str(c)):    # a quantity (its name carries a unit); stats' df
            # column holds a number for a t-test and a pair for an ANOVA
            cells = col.dropna().astype(str).str.strip()
            cells = cells[cells != ""]
            num = pd.to_numeric(cells, errors="coerce")
            if num.notna().any() and num.isna().any():
                row = int(num.index[num.isna()][0]) + 1
                raise CaseError(str(path), f"{c} row {row}", f"a number like the column's others, not "
                                f"{cells[num.isna()].iloc[0]!r}")
        elif col.dtype.kind == "f":
            v = col.to_numpy(float)
            big = np.isinf(v) | (np.isfinite(v) & (np.abs(v) > MAX_MAGNITUDE))    # inf was drawn as a gap
            if big.any():
                row = int(np.flatnonzero(big)[0]) + 1
                raise CaseError(str(path), f"{c} row {row}", "a number of magnitude at most 1e30, "
                                f"not {v[big][0]:g}")
    return df


def kind_of(df) -> str:
    cols = set(df.columns)
    if {"point", "key", "converged"} <= cols:
        return "sweep"
    if {"sample", "inside_bounds", "converged"} <= cols:
        return "samples"
    if {"branch", "parameter", "label"} <= cols:
        return "branch"
    if {"spin_rate_rad_s", "torque_n_m"} <= cols:
        return "spin"
    if {"case", "output", "reference", "deviation_pct"} <= cols:
        return "validation"
    if {"run", "iteration", "objective", "constraint_violation"} <= cols:
        return "history"
    if {"strip", "chord_node"} <= cols and any(c in cols for c in NODE_COORDINATES):
        return "nodes"
    return "table"


def palette(n):
    """``n`` colours a reader tells apart: tab10 up to 10, tab20 (dark shades first) up to 20,
    evenly spaced viridis beyond (then the order, not the hue, is what one reads)."""
    n = max(int(n), 1)
    if n <= 10:
        return [plt.get_cmap("tab10")(k) for k in range(n)]
    if n <= 20:
        order = list(range(0, 20, 2)) + list(range(1, 20, 2))
        return [plt.get_cmap("tab20")(k) for k in order[:n]]
    return [plt.get_cmap("viridis")(v) for v in np.linspace(0.0, 0.95, n)]


# special points of a branch: marker, face ("w": open), legend text
SPECIAL = {"start": ("o", "k", "start (the case)"), "fold": ("D", "w", "fold"),
           "branch_point": ("s", "w", "branch point"), "hopf": ("^", "w", "Hopf"), "cusp": ("X", "w", "cusp"),
           "bound": ("|", "k", "end (range or bound)")}


def plot_table(df, out, *, x=None, y=None, dpi=None, xunit=None, yunit=None, title=""):
    """The figure for a table, by what it is (:func:`kind_of`); ``x``/``y`` choose the
    columns (``y`` may be several: one panel each). Columns the user typed in another unit
    (the table's metadata, ``df.attrs["samara"]["display_units"]``) are drawn in it."""
    token = _TYPED.set(dict((df.attrs.get("samara") or {}).get("display_units") or {}))
    try:
        return _plot_table(df, out, x=x, y=y, dpi=dpi, xunit=xunit, yunit=yunit, title=title)
    finally:
        _TYPED.reset(token)


def _plot_table(df, out, *, x=None, y=None, dpi=None, xunit=None, yunit=None, title=""):
    kind = kind_of(df)
    case = (df.attrs.get("samara") or {}).get("case")
    at = f"{case}: " if case else ""           # the case the table is of (its metadata), in the title
    ys = [c.strip() for c in y.split(",") if c.strip()] if isinstance(y, str) else (list(y) if y else None)
    if isinstance(y, str) and not ys:          # "--y ," drew the default columns
        raise PlotError(f"--y: {y!r}: one or more column names separated by commas")
    if ys and (len(set(ys)) < len(ys) or x in ys):      # a panel drawn twice, a column against itself
        raise PlotError(f"--y: {y}: each column once, and not the --x column" if x in ys else
                        f"--y: {y}: each column once")
    for flag, c in ([("--x", x)] if x else []) + [("--y", c) for c in ys or []]:
        if c not in df.columns:
            raise PlotError(f"no column {shown(c)} (columns: {listed(df.columns)})")
        if df[c].dtype.kind not in "fiub":    # a text column (a stage, a label) was a ValueError traceback
            raise PlotError(f"{flag}: {shown(c)}: a numeric column (it holds text)")
    if kind == "branch":
        xcol = x or _parameter_column(df)
        return plot_branches(df, xcol, ys or _key_columns(df, 3, exclude=(xcol,)), out, dpi=dpi,
                             xunit=xunit, yunit=yunit,
                             title=title or f"{at}equilibria against {name_label(xcol).split(' [')[0]}")
    if kind == "spin":
        return plot_spin_curve(df, x or "spin_rate_rad_s", ys or ["torque_n_m"], out, dpi=dpi, xunit=xunit,
                               yunit=yunit,
                               title=title or f"{at}torque against prescribed spin rate (zeros: equilibria)")
    if kind == "sweep":
        swept = [c for c in df.columns[2:list(df.columns).index("converged")] if c not in ("branch", "stable")]
        xcol = x or swept[0]
        n_ok = int(df["converged"].astype(bool).sum())
        return plot_sweep(df, xcol, ys or [_first(df, ("sink_rate_m_s", "descent_speed_m_s"))],
                          [c for c in swept if c != xcol], out, dpi=dpi, xunit=xunit, yunit=yunit,
                          title=title or f"{at}sweep, {n_ok} of {len(df)} points converged")
    if kind == "samples":
        params = list(df.columns[1:list(df.columns).index("inside_bounds")])
        ok = int(df["converged"].astype(bool).sum())
        return _samples(df, [x] if x else params[:3], ys or [_first(df, ("sink_rate_m_s",))], out, dpi=dpi,
                        xunit=xunit, yunit=yunit, title=title or f"{at}uncertainty samples, {ok} of {len(df)} converged")
    if kind == "validation":
        return _validation(df, out, dpi=dpi, title=title)
    if kind == "nodes":
        return _nodes(df, out, x=x, ys=ys, dpi=dpi, xunit=xunit, yunit=yunit,
                      title=title or f"{at}fabric nodes, centerbody axes")
    if kind == "history":
        fixed = {"run", "formulation", "iteration", "objective", "constraint_violation", "equilibrium_residual"}
        design = [c for c in df.columns if c not in fixed and not str(c).startswith("constraint_")]
        return _history(df, ys or ["objective", "constraint_violation"] + design[:2], out, dpi=dpi, yunit=yunit,
                        title=title or f"{at}optimisation iterates, {df['run'].nunique()} run(s)")
    num = _numeric(df)
    if not num:
        raise PlotError("the table has no numeric column to plot")
    from ..core.names import BOOKKEEPING

    with np.errstate(invalid="ignore"), warnings.catch_warnings():   # a column of NaN has no spread
        warnings.simplefilter("ignore", RuntimeWarning)
        quantities = [c for c in num if c not in BOOKKEEPING and np.nanstd(df[c].to_numpy(float)) > 0]
    xcol = x or next((c for c in ("r_m", "span_position_m", "t_s", "frame", "strip") if c in df.columns), None)
    text = [c for c in df.columns if df[c].dtype.kind == "O"]
    if xcol is None and text and xunit:        # a bar per row has no x axis: --x-unit was ignored
        raise PlotError(f"--x-unit: {xunit}: an option of a table with an x column (this one is drawn as one bar "
                        "per row)")
    if xcol is None and text:          # rows that are things (drops, tests, cases): one bar per row
        return _categorical(df, ys or [c for c in num if c not in BOOKKEEPING] or num, out, dpi=dpi, yunit=yunit,
                            title=title)
    if xcol is None:
        with_unit = [c for c in quantities if unit_of(c)]
        xcol = (with_unit or quantities or num)[0]
    if df[xcol].dtype.kind not in "fiu":
        return _categorical(df, ys or quantities or num, out, dpi=dpi, yunit=yunit, title=title)
    xv = df[xcol].to_numpy(float)
    if np.unique(xv[np.isfinite(xv)]).size < 2:    # an all-empty or constant x drew empty panels, vertical lines
        raise PlotError(f"{'--x: ' if x else ''}{xcol}: an x column with at least two different values (it has "
                        f"{np.unique(xv[np.isfinite(xv)]).size})")
    if not title and case and xcol == "t_s":
        title = f"{case}: time history"
    if ys is None and xcol in ("r_m", "span_position_m"):       # distributions along the wing (solve --table)
        ys = _key_columns(df, 6, exclude=(xcol, "arm_m") if _arm_series(df, xcol) else (xcol,),
                          first=PROFILE_OUTPUTS)
    return _panels(df, xcol, ys, out, dpi=dpi, xunit=xunit, yunit=yunit, title=title or at.rstrip(": "),
                   stages="stage" if xcol == "t_s" and "stage" in df.columns else None,
                   steady=_steady_state(df, xcol))


def _key_columns(df, n, exclude=(), first=KEY_OUTPUTS):
    """The ``n`` columns a reader looks at first: the key outputs in :data:`KEY_OUTPUTS` order, then the
    others that vary; one column per quantity (spin rate in Hz, not also in rad/s; angles in deg);
    no element-indexed columns (``inflow_3_m_s``) and no bookkeeping."""
    import re

    from ..core.names import BOOKKEEPING, split

    def varies(c):
        v = df[c].to_numpy(float)
        v = v[np.isfinite(v)]
        return v.size > 0 and np.ptp(v) > 1e-12 * max(np.max(np.abs(v)), 1e-300)

    num = [c for c in _numeric(df) if c not in exclude and c not in BOOKKEEPING and unit_of(c) is not None
           and not re.search(r"_\d+$", split(c)[0]) and varies(c)]
    preferred = {"rad": "deg", "rad_s": "hz"}         # of two columns of one quantity, the readable one

    def stem(c):
        return split(c)[0]

    stems = {}
    for c in num:
        stems.setdefault(stem(c), []).append(c)

    def pick(cols):
        for c in cols:
            if split(c)[1] in preferred.values() or not any(split(o)[1] == preferred.get(split(c)[1]) for o in cols):
                return c
        return cols[0]

    chosen = {q: pick(cols) for q, cols in stems.items()}
    ordered = [c for c in first if c in num and chosen.get(stem(c)) == c]
    if "spin_rate_hz" not in ordered and "spin_rate_rad_s" in num and chosen.get("spin_rate") == "spin_rate_rad_s":
        ordered.insert(1, "spin_rate_rad_s")
    rest = [c for c in num if chosen[stem(c)] == c and c not in ordered]
    out = (ordered + rest)[:n]
    if not out:
        # say which: numbers that vary but whose names carry no unit (foo, bar) were said not to vary
        nameless = [c for c in _numeric(df) if c not in exclude and unit_of(c) is None and varies(c)]
        if nameless:
            raise PlotError(f"no column whose name gives its unit (as samara's tables do: t_s, sink_rate_m_s); "
                            f"these vary but carry none: {', '.join(map(str, nameless[:5]))} (name them with --x "
                            "and --y)")
        raise PlotError("the table has no numeric column that varies")
    return out


def _first(df, names):
    for n in names:
        if n in df.columns:
            return n
    num = [c for c in _numeric(df) if unit_of(c) not in (None, "") or c not in ("point", "branch", "step")]
    if not num:
        raise PlotError("the table has no numeric column to plot")
    return num[-1]


def _parameter_column(df):
    name = str(df["parameter"].iloc[0]) if len(df) else ""
    for c in df.columns:
        if c == name or (c.startswith(name + "_") and unit_of(c) is not None):
            return c
    raise PlotError(f"the branch table has no column for its parameter {name!r}")


def _stable_mask(df, sel=None):
    """True stable, False unstable, None where the table says nothing (no column or a missing value)."""
    if "stable" not in df.columns:
        return None
    import pandas as pd

    col = df["stable"] if sel is None else df["stable"][sel]
    return [None if pd.isna(v) else bool(v) for v in col]        # None, NaN or pandas' NA: not known


def _draw_stability(ax, xs, ys, stable, color, lw=1.6):
    """One line in runs: solid where both ends are stable, dashed where one is unstable, dotted where the
    table does not say; a run keeps its last point so the line has no holes."""
    n = len(xs)
    if n == 0:
        return
    if stable is None:
        stable = [True] * n

    def style(i):       # the style of the segment from point i to i + 1
        a, b = stable[i], stable[i + 1]
        if a is False or b is False:
            return "--"
        return "-" if (a and b) else ":"

    if n == 1:
        ax.plot(xs, ys, "o", color=color, ms=3)
        return
    start = 0
    for i in range(1, n):
        if i == n - 1 or style(i) != style(start):
            ax.plot(xs[start:i + 1], ys[start:i + 1], style(start), color=color, lw=lw)
            start = i


def plot_branches(df, x, y, out, title="", *, dpi=None, xunit=None, yunit=None):
    """Bifurcation diagram from a points table (``samara continue --out``): one panel per ``y``
    (a name or several), a colour per branch, stable parts solid, unstable dashed, special points
    marked and their parameter value written beside them, all in the legend."""
    from matplotlib.lines import Line2D

    ys = [y] if isinstance(y, str) else list(y)
    branches = sorted(df["branch"].unique()) if "branch" in df else [0]
    colors = dict(zip(branches, palette(len(branches))))
    stab_all = _stable_mask(df)
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(len(ys), 1, figsize=(6.4, 1.0 + 2.5 * len(ys)), sharex=True, squeeze=False)
        axes = axes[:, 0]
        xs_all, xl = axis(x, df[x].to_numpy(float), xunit)
        xunit_shown = xl.split("[")[-1].rstrip("]") if "[" in xl else ""
        handles, seen = [], set()
        for k, (ax, yc) in enumerate(zip(axes, ys)):
            ys_all, yl = axis(yc, df[yc].to_numpy(float), yunit)
            for b in branches:
                sel = (df["branch"] == b).to_numpy() if "branch" in df else np.ones(len(df), bool)
                stable = None if stab_all is None else [s for s, m in zip(stab_all, sel) if m]
                _draw_stability(ax, xs_all[sel], ys_all[sel], stable, colors[b])
                labels = df["label"].fillna("").astype(str).to_numpy()[sel] if "label" in df else \
                    np.array([""] * int(sel.sum()))
                for kind, (marker, face, text) in SPECIAL.items():
                    m = labels == kind
                    if not m.any():
                        continue
                    ax.plot(xs_all[sel][m], ys_all[sel][m], marker, color="k", ms=6 if kind != "bound" else 10,
                            mfc=face, mew=1.2, ls="none", zorder=5)
                    if k == 0 and kind in ("fold", "branch_point", "hopf", "cusp"):
                        mid = 0.5 * (np.nanmin(xs_all) + np.nanmax(xs_all))
                        for xv, yv in list(zip(xs_all[sel][m], ys_all[sel][m]))[:4]:
                            ax.annotate(f"{text} {xv:.4g} {xunit_shown}".rstrip(), (xv, yv),
                                        xytext=(-8 if xv > mid else 8, 6), ha="right" if xv > mid else "left",
                                        textcoords="offset points", fontsize=8)
                    if text not in seen:
                        seen.add(text)
                        handles.append(Line2D([], [], marker=marker, color="k", ms=6, ls="none", mfc=face,
                                              label=text))
            ax.set_ylabel(yl)
            _zero_line(ax, ys_all)
        axes[-1].set_xlabel(xl)
        lead = []
        if len(branches) > 1:
            lead += [Line2D([], [], color=colors[b], lw=2, label=f"branch {b}") for b in branches[:12]]
        if stab_all is not None:      # with a spin-torque slope, stability is the spin's (d torque / d spin rate < 0)
            what = "spin-" if "spin_torque_slope_n_m_s" in df.columns else ""
            c0 = "k" if len(branches) > 1 else colors[branches[0]]
            lead += [Line2D([], [], color=c0, ls="-", label=f"{what}stable"),
                     Line2D([], [], color=c0, ls="--", label=f"{what}unstable")]
            if any(s is None for s in stab_all):
                lead += [Line2D([], [], color=c0, ls=":", label="stability not known")]
        if lead or handles:
            axes[0].legend(handles=lead + handles, loc="best")
        if title:
            axes[0].set_title(title)
        fig.tight_layout()
        return _save(fig, out, dpi)


def _zero_line(ax, values):
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size and v.min() < 0 < v.max():
        ax.axhline(0.0, color="0.35", lw=0.8, zorder=1)


def spin_zeros(x, y):
    """The zeros of a sampled curve (linear between the samples that change sign) and the slope there."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    out = []
    for i in range(len(x) - 1):
        a, b = y[i], y[i + 1]
        if not (np.isfinite(a) and np.isfinite(b)):
            continue
        if a == 0.0:
            out.append((x[i], (b - a) / (x[i + 1] - x[i]) if x[i + 1] != x[i] else np.nan))
        elif a * b < 0:
            t = a / (a - b)
            out.append((x[i] + t * (x[i + 1] - x[i]), (b - a) / (x[i + 1] - x[i])))
    return out


def plot_spin_curve(df, x, ys, out, *, dpi=None, xunit=None, yunit=None, title=""):
    """Torque against the prescribed spin rate (``samara spin --out``). Its zeros are the equilibria:
    each marked, filled where it is spin-stable (torque falls as the spin rate rises), open where not,
    and its spin rate written beside it. Where the curve runs far from zero (it dives near a bound),
    a second panel shows the band around zero in which the equilibria sit."""
    from matplotlib.lines import Line2D

    d = df.sort_values(x)
    xv, xl = axis(x, d[x].to_numpy(float), xunit)
    xu = xl.split("[")[-1].rstrip("]") if "[" in xl else ""
    with plt.rc_context(STYLE):
        curves = [(c,) + axis(c, d[c].to_numpy(float), yunit) for c in ys]
        zeros = spin_zeros(xv, curves[0][1])
        y0 = curves[0][1]
        finite = y0[np.isfinite(y0)]
        full = float(np.max(np.abs(finite))) if finite.size else 1.0
        band = _zero_band(xv, y0, zeros)
        zoom = band is not None and band < full / 4
        fig, axes = plt.subplots(2 if zoom else 1, 1, figsize=(6.4, 7.4 if zoom else 4.4), squeeze=False)
        axes = axes[:, 0]
        colors = palette(len(ys))
        for n_ax, ax in enumerate(axes):
            for (c, yv, yl), col in zip(curves, colors):
                ax.plot(xv, yv, "-", color=col, label=yl if len(ys) > 1 else None)
            ax.axhline(0.0, color="k", lw=0.8)
            for k, (xz, slope) in enumerate(zeros):
                stable = slope < 0
                ax.plot([xz], [0.0], "o", ms=7, color=colors[0], mfc=colors[0] if stable else "w", mew=1.5,
                        zorder=5)
                if n_ax == len(axes) - 1:     # values where the zeros are seen best
                    ax.annotate(f"{xz:.4g} {xu}".rstrip(), (xz, 0.0), xytext=(0, 10 if k % 2 == 0 else -16),
                                textcoords="offset points", ha="center", fontsize=8)
            if "label" in d.columns:
                lab = d["label"].fillna("").astype(str).to_numpy()
                for kind, style in (("start", dict(marker="o", ms=13, mfc="none", mew=1.3)),
                                    ("bound", dict(marker="|", ms=10, mew=1.5))):
                    m = lab == kind
                    if m.any():
                        ax.plot(xv[m], y0[m], color="k", ls="none", zorder=6, **style)
            ax.set_ylabel(curves[0][2] if len(ys) == 1 else ", ".join(name_label(c) for c in ys))
        if zoom:
            axes[1].set_ylim(-1.6 * band, 1.6 * band)
            axes[1].set_title("near zero: the equilibria", fontsize=9)
        axes[-1].set_xlabel(xl)
        for ax in axes[:-1]:
            ax.set_xlabel(xl)
        handles = [Line2D([], [], marker="o", color=colors[0], mfc=colors[0], ls="none", ms=7,
                          label="equilibrium, spin-stable (torque falls with spin rate)"),
                   Line2D([], [], marker="o", color=colors[0], mfc="w", ls="none", ms=7,
                          label="equilibrium, spin-unstable")]
        if "label" in d.columns:
            lab = set(d["label"].fillna("").astype(str))
            if "start" in lab:
                handles.append(Line2D([], [], marker="o", ms=11, mfc="none", mew=1.3, color="k", ls="none",
                                      label="the case's equilibrium"))
            if "bound" in lab:
                handles.append(Line2D([], [], marker="|", ms=10, mew=1.5, color="k", ls="none",
                                      label="end of the curve (the range or a bound)"))
        if not zeros:
            handles = [Line2D([], [], ls="none", label="no zero in the range: no equilibrium")] + handles[2:]
        if len(ys) > 1:
            handles = axes[0].get_legend_handles_labels()[0] + handles
        axes[0].legend(handles=handles, loc="lower left" if zoom else "best", fontsize=7.5)
        axes[0].set_title(title or "torque against prescribed spin rate (zeros: equilibria)")
        fig.tight_layout()
        return _save(fig, out, dpi)


def _zero_band(x, y, zeros):
    """Half-height of a band around zero that shows every zero's neighbourhood: the largest |y| between
    the first and the last zero and at the two samples either side of each; None without zeros."""
    if not zeros:
        return None
    y = np.asarray(y, float)
    lo, hi = min(z for z, _ in zeros), max(z for z, _ in zeros)
    idx = set(np.flatnonzero((x >= lo) & (x <= hi)))
    for z, _ in zeros:
        i = int(np.searchsorted(x, z))
        idx.update(range(max(i - 2, 0), min(i + 2, len(x))))
    vals = np.abs(y[sorted(idx)])
    vals = vals[np.isfinite(vals)]
    return float(vals.max()) if vals.size and vals.max() > 0 else None


MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "h", "*", "p")


def plot_sweep(df, x, ys, by, out, *, dpi=None, xunit=None, yunit=None, title=""):
    """A sweep (``samara sweep --out``): ``ys`` against ``x``, a line per value of the other swept
    parameters ``by``. Lines join only neighbouring grid points that both converged on the same
    branch: a failed point or a change of branch (a fold between them) leaves a gap. With a
    ``branch`` column naming several branches the colour is the branch (the other parameters then by
    marker; with one branch the colour stays the other parameters', the legend names it); with a
    ``stable`` column stable points are filled and joined solid, unstable open and dashed. Points
    that did not converge are marked on the x axis."""
    from matplotlib.lines import Line2D

    conv = df["converged"].astype(bool).to_numpy()
    has_branch = "branch" in df.columns
    branch = df["branch"].astype(str).where(df["branch"].notna(), "") if has_branch else None
    groups = [((), np.ones(len(df), bool))] if not by else \
        [(k if isinstance(k, tuple) else (k,), df.index.isin(part.index)) for k, part in df.groupby(by, sort=True)]
    shown = groups[:12]
    branches = sorted(set(branch[conv])) if has_branch else []
    by_branch = len(branches) > 1                  # colour says the branch only where there are several
    bcolors = dict(zip(branches, palette(len(branches))))
    gcolors = palette(len(shown))
    stab = _stable_mask(df)
    with plt.rc_context(STYLE):
        fig, axes, nrow, ncol = _panel_grid(len(ys), ncol=min(len(ys), 2), width=5.6, height=4.0)
        xall, xl = axis(x, df[x].to_numpy(float), xunit)
        for ax, c in zip(axes.flat, ys):
            yall, yl = axis(c, df[c].to_numpy(float), yunit)
            for g, (key, gsel) in enumerate(shown):
                marker = MARKERS[g % len(MARKERS)] if by_branch else "o"
                for r in _sweep_runs(xall, gsel, conv, branch):
                    color = bcolors[branch.iloc[r[0]]] if by_branch else gcolors[g]
                    st = None if stab is None else [stab[i] for i in r]
                    _draw_stability(ax, xall[r], yall[r], st, color, lw=1.3)
                    for i in r:
                        filled = stab is None or stab[i] is not False
                        ax.plot(xall[i], yall[i], marker, ms=3.5, color=color, mfc=color if filled else "w",
                                mew=1.0, ls="none")
            failed = ~conv
            if failed.any():
                ax.plot(xall[failed], np.zeros(failed.sum()), "x", color="C3", ms=5, mew=1.2, ls="none",
                        transform=ax.get_xaxis_transform(), clip_on=False, zorder=6)
            ax.set_ylabel(yl)
            _zero_line(ax, yall[conv])
        handles = []
        if by_branch:
            handles += [Line2D([], [], color=bcolors[b], lw=2, label=f"branch {b}" if b else "branch not known")
                        for b in branches[:12]]
            if by:
                handles += [Line2D([], [], marker=MARKERS[g % len(MARKERS)], color="0.3", ls="none", ms=5,
                                   label=", ".join(_value_text(n, v) for n, v in zip(by, key)))
                            for g, (key, _) in enumerate(shown)]
        elif by:
            handles += [Line2D([], [], marker="o", ms=3.5, color=gcolors[g],
                               label=", ".join(_value_text(n, v) for n, v in zip(by, key)))
                        for g, (key, _) in enumerate(shown)]
        if stab is not None:
            handles += [Line2D([], [], marker="o", color="0.3", ls="-", ms=4, label="stable"),
                        Line2D([], [], marker="o", color="0.3", mfc="w", ls="--", ms=4, label="unstable")]
        if (~conv).any():
            handles.append(Line2D([], [], marker="x", color="C3", ls="none", ms=5, mew=1.2,
                                  label=f"not converged ({int((~conv).sum())})"))
        if handles:
            head = [f"first 12 of {len(groups)} lines"] if len(groups) > 12 else []
            if has_branch and len(branches) == 1:
                head.append(f"every point on branch {branches[0]}" if branches[0] else "")
            kw = dict(loc="upper left", bbox_to_anchor=(1.02, 1.0)) if len(handles) > 6 else dict(loc="best")
            axes.flat[ncol - 1].legend(handles=handles, title="; ".join(h for h in head if h) or None, **kw)
        _finish_grid(axes, len(ys), nrow, ncol, xl)
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        return _save(fig, out, dpi)


def _sweep_runs(x, group, conv, branch=None):
    """Row indices to join by a line, in x order: converged points of one branch (``branch`` a Series of
    labels, or None: one branch) at neighbouring grid values of ``x`` within ``group`` (a mask). A grid
    value where that branch has no converged point (a failed point, or the sweep there found another
    branch: a fold lies between) ends the run."""
    idx = np.flatnonzero(group)
    grid = np.unique(np.round(x[idx], 12))
    labels = [None] if branch is None else sorted(set(branch.iloc[idx[conv[idx]]]))
    runs = []
    for b in labels:
        at = {}
        for i in idx:
            if conv[i] and (branch is None or branch.iloc[i] == b):
                at.setdefault(round(float(x[i]), 12), i)
        run = []
        for gx in grid:
            if gx in at:
                run.append(at[gx])
            elif run:
                runs.append(run)
                run = []
        if run:
            runs.append(run)
    return runs


def _value_text(name, v):
    val, lab = axis(name, np.array([v], float))
    unit = lab.split("[")[-1].rstrip("]") if "[" in lab else ""
    return f"{lab.split(' [')[0]} = {val[0]:.4g} {unit}".rstrip()


def _samples(df, xs, ys, out, *, dpi=None, xunit=None, yunit=None, title=""):
    """Uncertainty samples: each output against each sampled parameter (up to 3), converged samples as
    dots, samples without an equilibrium marked on the x axis."""
    from matplotlib.lines import Line2D

    ok = df["converged"].astype(bool).to_numpy()
    ys = ys[:2]
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(len(ys), len(xs), figsize=(3.9 * len(xs) + 0.6, 3.2 * len(ys) + 0.8),
                                 squeeze=False, sharey="row")
        for i, c in enumerate(ys):
            yv, yl = axis(c, df[c].to_numpy(float), yunit)
            for j, p in enumerate(xs):
                ax = axes[i, j]
                xv, xl = axis(p, df[p].to_numpy(float), xunit)
                ax.plot(xv[ok], yv[ok], "o", ms=3.5, color="C0", alpha=0.75)
                if (~ok).any():
                    ax.plot(xv[~ok], np.zeros((~ok).sum()), "x", color="C3", ms=5, mew=1.2,
                            transform=ax.get_xaxis_transform(), clip_on=False, ls="none")
                if i == len(ys) - 1:
                    ax.set_xlabel(xl)
                if j == 0:
                    ax.set_ylabel(yl)
        handles = [Line2D([], [], marker="o", color="C0", ls="none", ms=4, label=f"converged ({int(ok.sum())})")]
        if (~ok).any():
            handles.append(Line2D([], [], marker="x", color="C3", mew=1.2, ls="none", ms=5,
                                  label=f"no equilibrium ({int((~ok).sum())})"))
        axes[0, 0].legend(handles=handles, loc="best")
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        return _save(fig, out, dpi)


def _history(df, ys, out, *, dpi=None, yunit=None, title=""):
    """`optimize --history`: each column against the iteration, one line per IPOPT run (the generic table
    drew bars labelled by the formulation)."""
    runs = list(dict.fromkeys(df["run"]))
    colours = palette(len(runs))
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, len(ys), figsize=(3.9 * len(ys) + 0.6, 3.4), squeeze=False)
        for ax, c in zip(axes[0], ys):
            for k, r in enumerate(runs):
                part = df[df["run"] == r]
                yv, yl = axis(c, part[c].to_numpy(float), yunit)
                form = part["formulation"].iloc[0] if "formulation" in part else ""
                ax.plot(part["iteration"].to_numpy(int), yv, "o-", ms=3, color=colours[k],
                        label=f"run {r} ({form})" if form else f"run {r}")
            if c == "constraint_violation" and (df[c] > 0).any():
                ax.set_yscale("symlog", linthresh=max(float(df[c][df[c] > 0].min()), 1e-12))
            ax.set_xlabel("IPOPT iteration")
            ax.set_ylabel(yl if c != "objective" else "objective")
        axes[0, 0].legend(loc="best", fontsize="small")
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        return _save(fig, out, dpi)


NODE_COORDINATES = ("x1_m", "y1_m", "z1_m")


def _nodes(df, out, *, x=None, ys=None, dpi=None, xunit=None, yunit=None, title=""):
    """A mesh's node table (``solve --nodes``: strip, chord_node, x1_m, y1_m, z1_m): each coordinate
    against the strip, one spanwise line per chord node coloured along the chord (one line through
    the rows in file order was a sawtooth, leading to trailing edge in every strip); by default also
    the planform, x1 against y1 at equal scale, the grid's spanwise and chordwise lines. The
    decelerator numbers a chord line's nodes from the leading edge (1) to the trailing edge
    (models/decelerator: ``_strip_physics``' chord line from node 1 to node N)."""
    from matplotlib.lines import Line2D

    planform = x in (None, "strip") and not ys and {"x1_m", "y1_m"} <= set(_numeric(df))    # the default figure
    x = x or "strip"
    ys = ys or [c for c in NODE_COORDINATES if c in _numeric(df)]
    nodes = sorted(int(k) for k in df["chord_node"].dropna().unique())
    strips = df["strip"].to_numpy(float)
    colours = [plt.get_cmap("viridis")(v) for v in np.linspace(0.0, 0.9, len(nodes))]
    n = len(ys) + planform
    with plt.rc_context(STYLE):
        fig, axes, nrow, ncol = _panel_grid(n, ncol=2, width=4.8, height=3.4)
        xv, xl = axis(x, df[x].to_numpy(float), xunit)
        if x == "strip":
            xl = "strip (1 nearest the root)"
        lines = [np.flatnonzero(df["chord_node"].to_numpy() == k) for k in nodes]
        lines = [r[np.argsort(strips[r], kind="stable")] for r in lines]       # each chord node along the span
        few = len(df) / max(len(nodes), 1) <= 40
        for ax, c in zip(axes.flat, ys):
            yv, yl = axis(c, df[c].to_numpy(float), yunit)
            for r, col in zip(lines, colours):
                ax.plot(xv[r], yv[r], "-", color=col, marker="." if few else None, ms=4)
            ax.set_ylabel(yl)
            _zero_line(ax, yv)
        _finish_grid(axes, len(ys), nrow, ncol, xl)
        if x == "strip":
            from matplotlib.ticker import MaxNLocator

            for ax in axes.flat[:len(ys)]:
                ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        if planform:
            ax = axes.flat[len(ys)]
            both = np.concatenate([df["x1_m"].to_numpy(float), df["y1_m"].to_numpy(float)])
            f, u = _scale("y1_m", both, yunit)           # one unit on both axes: the shape at true scale
            px, py = df["y1_m"].to_numpy(float) * f, df["x1_m"].to_numpy(float) * f
            for j in np.unique(strips):                 # chord lines, leading to trailing edge
                r = np.flatnonzero(strips == j)
                r = r[np.argsort(df["chord_node"].to_numpy(float)[r], kind="stable")]
                ax.plot(px[r], py[r], "-", color="0.6", lw=0.8, zorder=1)
            for r, col in zip(lines, colours):
                ax.plot(px[r], py[r], "-", color=col, marker="." if few else None, ms=4, zorder=2)
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel(name_label("y1_m", u))
            ax.set_ylabel(name_label("x1_m", u))
            ax.set_title("planform: x1 against y1 (grey: chord lines)", fontsize=9)
            ax.axis("on")                       # _finish_grid turned the panels past ys off
        last = nodes[-1] if nodes else 0
        if len(nodes) <= 12:
            handles = [Line2D([], [], color=col, marker=".", label=f"{k}" + (" (leading edge)" if k == nodes[0] else
                                                                              " (trailing edge)" if k == last else ""))
                       for k, col in zip(nodes, colours)]
            axes.flat[min(1, n - 1)].legend(handles=handles, title="chord node", loc="upper left",
                                            bbox_to_anchor=(1.02, 1.0))
        else:
            from matplotlib.colors import Normalize
            from matplotlib.cm import ScalarMappable

            from matplotlib.ticker import MaxNLocator

            if title:
                fig.suptitle(title)
            fig.tight_layout(rect=(0, 0, 0.88, 1))         # room on the right for the colourbar
            cmap = matplotlib.colors.ListedColormap(colours)
            sm = ScalarMappable(norm=Normalize(nodes[0] - 0.5, last + 0.5), cmap=cmap)
            cb = fig.colorbar(sm, cax=fig.add_axes((0.9, 0.15, 0.018, 0.7)))
            cb.locator = MaxNLocator(integer=True)
            cb.update_ticks()
            cb.set_label(f"chord node ({nodes[0]} = leading edge ... {last} = trailing edge)")
            return _save(fig, out, dpi)
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        return _save(fig, out, dpi)


def _validation(df, out, *, dpi=None, title=""):
    """Deviation from each reference, one row per case and output."""
    df = df[df["deviation_pct"].notna()]
    if df.empty:
        raise PlotError("no computed value to compare (nothing converged)")
    rows = list(dict.fromkeys(zip(df["case"], df["output"])))
    refs = list(dict.fromkeys(df["reference"]))
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6.5, 0.28 * len(rows) + 1.2))
        for k, ref in enumerate(refs):
            part = df[df["reference"] == ref]
            yy = [rows.index((c, o)) + 0.12 * (k - (len(refs) - 1) / 2) for c, o in zip(part["case"], part["output"])]
            ax.plot(part["deviation_pct"], yy, "o", color=palette(len(refs))[k], label=ref)
        ax.axvline(0, color="k", lw=0.8)
        ax.set_yticks(range(len(rows)), [f"{c}: {name_label(o)}" for c, o in rows])
        ax.invert_yaxis()
        ax.set_xlabel("deviation from the reference [%]")
        ax.legend(title="reference")
        ax.set_title(title or "computed against published values")
        fig.tight_layout()
        return _save(fig, out, dpi)


def _categorical(df, ys, out, *, dpi=None, yunit=None, title=""):
    """One horizontal bar per row (drops, tests, cases), labelled by the row's words."""
    text = [c for c in df.columns if df[c].dtype.kind == "O" and df[c].nunique() > 1] or \
        [c for c in df.columns if df[c].dtype.kind == "O"]
    def word(v):
        v = str(v)
        return v.rsplit("/", 1)[-1] if "/" in v else v           # a file by its name
    names = [" ".join(word(r[c]) for c in text[:2])[:40] for _, r in df.iterrows()] if text else \
        [str(i) for i in df.index]
    key = [c for c in KEY_OUTPUTS if c in ys]
    ys = key or [c for c in ys if c in df.columns and "_sd_" not in c and not c.endswith("_sd")]
    ys = [c for c in dict.fromkeys(ys) if np.isfinite(df[c].to_numpy(float)).any()][:6]    # no empty panels
    if not ys:
        raise PlotError("no column with a value to plot (every value is missing)")
    ncol = min(len(ys), 3)
    nrow = int(math.ceil(len(ys) / ncol))
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(nrow, ncol, figsize=(2.6 * ncol + 2.6, (0.3 * len(df) + 1.0) * nrow),
                                 squeeze=False, sharey=True)
        for ax, c in zip(axes.flat, ys):
            v, lab = axis(c, df[c].to_numpy(float), yunit)
            finite = v[np.isfinite(v) & (v > 0)]
            ax.barh(range(len(df)), v, color="C0")
            if finite.size == np.isfinite(v).sum() and finite.size > 1 and finite.max() / finite.min() > 1e3:
                ax.set_xscale("log")            # p values and the like span decades
            ax.set_xlabel(lab)
        axes[0, 0].set_yticks(range(len(df)), names)
        axes[0, 0].invert_yaxis()
        for ax in axes.flat[len(ys):]:
            ax.axis("off")
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        return _save(fig, out, dpi)


ROTARY_LABELS = {
    "C_N": "$C_N$  normal force / $qS$",
    "C_A": "$C_A$  axial force / $qS$",
    "C_m": "$C_m$  pitching moment / $qS\\bar c$ (nose up > 0)",
    "C_l": "$C_l$  rolling moment / $qSb$ (right wing down > 0)",
    "C_n": "$C_n$  yawing moment / $qSb$ (nose right > 0)",
    "C_Y": "$C_Y$  side force / $qS$ (to the right > 0)",
}
ROTARY_ORDER = ("C_N", "C_A", "C_m", "C_l", "C_n", "C_Y")


def is_rotary_table(df) -> bool:
    return {"alpha_deg", "omega_hat", "C_N", "C_m"} <= set(df.columns)


def plot_rotary_coefficients(df, out, title="", *, dpi=None):
    """A rotary-balance table (``samara coefficients --out``) in the style of
    [spin-airplane] Figs. 7-10: each coefficient against the reduced spin rate at fixed
    angle of attack. One angle: the total (thick), the total without the rotational-flow
    increments (dashed; the increment shaded between) and every component. Several angles:
    one colour per angle, total solid, strip theory without increments dashed."""
    rot = [c[len("C_N_"):] for c in df.columns if c.startswith("C_N_") and c.endswith("_rotational")]
    comps = [c[len("C_N_"):] for c in df.columns if c.startswith("C_N_")]
    alphas = sorted(df["alpha_deg"].round(6).unique())
    if len(alphas) > 20:
        raise PlotError(f"{len(alphas)} angles of attack: at most 20 in one figure (choose some with --alpha)")
    with plt.rc_context(STYLE):
        return _rotary(df, out, title, rot, comps, alphas, dpi)


def _rotary(df, out, title, rot, comps, alphas, dpi):
    acol, ccol = palette(len(alphas)), palette(len(comps))
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.2), sharex=True)
    for ax, key in zip(axes.flat, ROTARY_ORDER):
        for n, a in enumerate(alphas):
            part = df[np.isclose(df["alpha_deg"], a)].sort_values("omega_hat")
            w = part["omega_hat"].to_numpy()
            total = part[key].to_numpy()
            strip = total - sum(part[f"{key}_{r}"].to_numpy() for r in rot)
            if len(alphas) == 1:
                ax.plot(w, total, "k-", lw=2.2, label="total")
                ax.plot(w, strip, "k--", lw=1.3, label="total without rotational-flow increments")
                ax.fill_between(w, strip, total, color="0.6", alpha=0.35, lw=0,
                                label="rotational-flow increments (eqs. 11-17, 39-41, 53-56)")
                for k, c in enumerate(comps):
                    ls = ":" if c.endswith("_rotational") else "-"
                    ax.plot(w, part[f"{key}_{c}"].to_numpy(), ls, color=ccol[k], lw=1.1, label=c.replace("_", " "))
            else:
                ax.plot(w, total, "-", color=acol[n], lw=1.8, label=f"alpha = {a:g} deg")
                ax.plot(w, strip, "--", color=acol[n], lw=1.0)
        ax.axhline(0, color="0.5", lw=0.6)
        ax.axvline(0, color="0.5", lw=0.6)
        ax.set_ylabel(ROTARY_LABELS[key], fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel(r"reduced spin rate $\hat\omega = \Omega b / 2V$ (right spin > 0)")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    if len(alphas) > 1:
        from matplotlib.lines import Line2D
        handles += [Line2D([], [], color="k", ls="--", lw=1.0)]
        labels += ["dashed: without rotational-flow increments"]
    fig.legend(handles, labels, loc="lower center", ncol=min(5, len(labels)), fontsize=8.5, frameon=False)
    beta = df["beta_deg"].iloc[0] if "beta_deg" in df else 0.0
    head = title or (f"{df['case'].iloc[0]}: " if "case" in df else "")
    if len(alphas) == 1:
        head += f"rotary coefficients at alpha = {alphas[0]:g} deg, beta = {beta:g} deg (zero spin radius)"
    else:
        head += f"rotary coefficients, beta = {beta:g} deg (zero spin radius)"
    fig.suptitle(head, fontsize=11)
    fig.tight_layout(rect=(0, 0.08 if len(labels) > 5 else 0.05, 1, 0.97))
    return _save(fig, out, dpi)


__all__ = ["plot_solution", "plot_table", "plot_branches", "plot_spin_curve", "plot_sweep", "palette", "spin_zeros", "read_table", "kind_of", "axis", "PlotError", "DPI",
           "FORMATS", "is_rotary_table", "plot_rotary_coefficients"]
