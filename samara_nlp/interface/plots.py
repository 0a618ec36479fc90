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

import inspect
import json
import math
from contextlib import contextmanager
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.figure  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..core.names import label as name_label  # noqa: E402
from ..core.names import unit_of  # noqa: E402

FORMATS = (".png", ".pdf", ".svg")
# what a reader looks for first in a table of drops or solutions
KEY_OUTPUTS = ("sink_rate_m_s", "descent_speed_m_s", "spin_rate_hz", "rotation_rate_hz", "cone_angle_deg",
               "thrust_n", "coning_rate_hz", "transition_time_s")
DPI = 200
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
        raise PlotError(f"{out}: a figure file ending in {', '.join(FORMATS)} (.pdf and .svg are vector)")
    return out


def _save(fig, out, dpi):
    out = check_out(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    finish(fig)
    fig.savefig(out, dpi=dpi or DPI, bbox_inches="tight")
    plt.close(fig)
    return out


# ---------------------------------------------------------------------------- units on axes
def axis(name, values, unit=None):
    """(values in the unit shown, axis label) for a column: its own unit, a readable
    prefixed one, or ``unit`` (any unit pint converts the column's to)."""
    v = np.asarray(values, float)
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
        return v * factor, name_label(name, unit)
    options = _PREFIXED.get(col_unit or "")
    finite = np.abs(v[np.isfinite(v) & (v != 0)])
    if options and finite.size:
        med = float(np.median(finite))
        for u, f in options:
            if 0.1 <= med * f < 1000:
                return v * f, name_label(name, u)
    return v, name_label(name)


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
    return _panels(table, xcol, None, out, title=f"{case.name}: {head}", dpi=dpi)


def _panels(df, xcol, ycols, out, *, title="", dpi=None, xunit=None, yunit=None):
    ycols = ycols or [c for c in _numeric(df) if c != xcol and np.nanmax(np.abs(df[c].to_numpy(float))) > 0
                      and np.nanstd(df[c].to_numpy(float)) > 0][:12]
    if not ycols:
        raise PlotError(f"nothing varies to plot against {xcol}")
    return _column_panels(df, xcol, ycols, out, dict(ncol=3 if len(ycols) > 4 else min(len(ycols), 2)),
                          dict(fmt="-", marker="." if len(df) <= 40 else None, ms=4),
                          dpi=dpi, xunit=xunit, yunit=yunit, title=title)


def _column_panels(df, x, ys, out, grid, marks, *, dpi=None, xunit=None, yunit=None, title=""):
    """One panel per column of ``ys`` against ``x``: ``grid`` for :func:`_panel_grid`, ``marks`` for
    ``ax.plot`` (its ``fmt`` the format string)."""
    marks = dict(marks)
    fmt = marks.pop("fmt")
    with plt.rc_context(STYLE):
        fig, axes, nrow, ncol = _panel_grid(len(ys), **grid)
        xv, xl = axis(x, df[x].to_numpy(float), xunit)
        for ax, c in zip(axes.flat, ys):
            yv, yl = axis(c, df[c].to_numpy(float), yunit)
            ax.plot(xv, yv, fmt, **marks)
            ax.set_ylabel(yl)
        _finish_grid(axes, len(ys), nrow, ncol, xl)
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        return _save(fig, out, dpi)


def _numeric(df):
    return [c for c in df.columns if df[c].dtype.kind in "fiu" and df[c].dtype.kind != "b"]


# ---------------------------------------------------------------------------- tables
def read_table(path):
    """A table the project wrote: CSV (``#`` header lines allowed), parquet, or a JSON
    document holding rows (validate's ``results``, stats' list of tests, ...)."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise PlotError(f"{path}: no such file")
    df = _read_rows(path)
    if df.empty:
        raise PlotError(f"{path}: a table with rows to plot (it has none)")
    return df


def _read_rows(path):
    import pandas as pd

    suffix = path.suffix.lower()
    try:
        if suffix == ".parquet":
            return pd.read_parquet(path)
        if suffix == ".csv":
            with open(path, encoding="utf-8") as fh:
                first = fh.readline()
            return pd.read_csv(path, comment="#" if first.startswith("#") else None)
        if suffix == ".json":
            doc = json.loads(path.read_text(encoding="utf-8"))
            rows = doc if isinstance(doc, list) else next(
                (doc[k] for k in ("results", "points", "roots", "sensitivities", "outputs") if
                 isinstance(doc.get(k), list) and doc[k]), None)
            if not rows or not all(isinstance(r, dict) for r in rows):
                raise PlotError(f"{path}: a JSON document with rows to plot (e.g. samara validate --out)")
            return pd.json_normalize(rows)
    except PlotError:
        raise
    except Exception as exc:   # pandas and pyarrow raise many kinds for a file that is not a table
        raise PlotError(f"{path}: not a readable table ({type(exc).__name__}: {str(exc)[:120]})") from None
    raise PlotError(f"{path}: a table (.csv, .parquet) or a JSON document the project wrote")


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
    return "table"


def plot_table(df, out, *, x=None, y=None, dpi=None, xunit=None, yunit=None, title=""):
    """The figure for a table, by what it is (:func:`kind_of`); ``x``/``y`` choose the
    columns (``y`` may be several)."""
    kind = kind_of(df)
    ys = [c.strip() for c in y.split(",")] if isinstance(y, str) else (list(y) if y else None)
    for c in ([x] if x else []) + (ys or []):
        if c not in df.columns:
            raise PlotError(f"no column {c!r} (columns: {', '.join(map(str, df.columns))})")
    if kind == "branch":
        xcol = x or _parameter_column(df)
        return plot_branches(df, xcol, (ys or [_first(df, ("sink_rate_m_s", "spin_rate_hz"))])[0], out, dpi=dpi,
                             xunit=xunit, yunit=yunit, title=title)
    if kind == "spin":
        return _curve(df, x or "spin_rate_rad_s", ys or ["torque_n_m"], out, dpi=dpi, xunit=xunit, yunit=yunit,
                      zero=True, title=title or "torque against prescribed spin rate (zeros: equilibria)")
    if kind == "sweep":
        swept = list(df.columns[2:list(df.columns).index("converged")])
        return _groups(df[df["converged"].astype(bool)], x or swept[0], ys or [_first(df, ("sink_rate_m_s",))],
                       [c for c in swept if c != (x or swept[0])], out, dpi=dpi, xunit=xunit, yunit=yunit,
                       title=title or f"sweep: {int(df['converged'].sum())} of {len(df)} points converged")
    if kind == "samples":
        params = list(df.columns[1:list(df.columns).index("inside_bounds")])
        ok = df[df["converged"].astype(bool)]
        return _scatter(ok, x or params[0], ys or [_first(df, ("sink_rate_m_s",))], out, dpi=dpi, xunit=xunit,
                        yunit=yunit, title=title or f"uncertainty samples: {len(ok)} of {len(df)} converged")
    if kind == "validation":
        return _validation(df, out, dpi=dpi, title=title)
    num = _numeric(df)
    if not num:
        raise PlotError("the table has no numeric column to plot")
    from ..core.names import BOOKKEEPING

    quantities = [c for c in num if c not in BOOKKEEPING and np.nanstd(df[c].to_numpy(float)) > 0]
    xcol = x or next((c for c in ("r_m", "span_position_m", "t_s", "frame", "strip") if c in df.columns), None)
    text = [c for c in df.columns if df[c].dtype.kind == "O"]
    if xcol is None and text:          # rows that are things (drops, tests, cases): one bar per row
        return _categorical(df, ys or [c for c in num if c not in BOOKKEEPING] or num, out, dpi=dpi, yunit=yunit,
                            title=title)
    if xcol is None:
        with_unit = [c for c in quantities if unit_of(c)]
        xcol = (with_unit or quantities or num)[0]
    if df[xcol].dtype.kind not in "fiu":
        return _categorical(df, ys or quantities or num, out, dpi=dpi, yunit=yunit, title=title)
    return _panels(df, xcol, ys or [c for c in quantities if c != xcol] or None, out, dpi=dpi, xunit=xunit,
                   yunit=yunit, title=title)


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


def plot_branches(df, x, y, out, title="", *, dpi=None, xunit=None, yunit=None):
    """Bifurcation diagram from a points table (``samara continue --out``):
    stable parts solid, unstable dashed, special points marked, all in the legend."""
    from matplotlib.lines import Line2D

    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6.0, 4.2))
        xs_all, xl = axis(x, df[x].to_numpy(float), xunit)
        ys_all, yl = axis(y, df[y].to_numpy(float), yunit)
        handles = []
        has_stab = "stable" in df.columns
        for b in (sorted(df["branch"].unique()) if "branch" in df else [0]):
            sel = (df["branch"] == b).to_numpy() if "branch" in df else np.ones(len(df), bool)
            xs, ys = xs_all[sel], ys_all[sel]
            stable = df["stable"].to_numpy()[sel].astype(bool) if has_stab else np.ones(sel.sum(), bool)
            color = f"C{int(b) % 10}"
            for i in range(len(xs) - 1):
                ax.plot(xs[i:i + 2], ys[i:i + 2], "-" if (stable[i] and stable[i + 1]) else "--", color=color)
            labels = df["label"].fillna("").to_numpy()[sel] if "label" in df else np.array([""] * len(xs))
            for kind, marker, text in (("start", "o", "start (the case)"), ("fold", "D", "fold"),
                                       ("branch_point", "s", "branch point")):
                m = labels == kind
                if m.any():
                    ax.plot(xs[m], ys[m], marker, color="k", ms=6, mfc="w" if kind != "start" else "k", ls="none")
                    if text not in [h.get_label() for h in handles]:
                        handles.append(Line2D([], [], marker=marker, color="k", ms=6, ls="none",
                                              mfc="w" if kind != "start" else "k", label=text))
        if has_stab:      # with a spin-torque slope, stability is the spin's (d torque / d spin rate < 0)
            what = "spin-" if "spin_torque_slope_n_m_s" in df.columns else ""
            handles = [Line2D([], [], color="C0", ls="-", label=f"{what}stable"),
                       Line2D([], [], color="C0", ls="--", label=f"{what}unstable")] + handles
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        if handles:
            ax.legend(handles=handles, loc="best")
        if title:
            ax.set_title(title)
        fig.tight_layout()
        return _save(fig, out, dpi)


def _curve(df, x, ys, out, *, dpi=None, xunit=None, yunit=None, zero=False, title=""):
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6.0, 4.2))
        xv, xl = axis(x, df[x].to_numpy(float), xunit)
        for k, c in enumerate(ys):
            yv, yl = axis(c, df[c].to_numpy(float), yunit)
            ax.plot(xv, yv, "-", color=f"C{k}", label=yl)
        if zero:
            ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl if len(ys) == 1 else ", ".join(name_label(c) for c in ys))
        if len(ys) > 1:
            ax.legend()
        if title:
            ax.set_title(title)
        fig.tight_layout()
        return _save(fig, out, dpi)


def _groups(df, x, ys, by, out, *, dpi=None, xunit=None, yunit=None, title=""):
    """y against x, one line per value of the other swept parameters (a legend with their units)."""
    with plt.rc_context(STYLE):
        fig, axes, nrow, ncol = _panel_grid(len(ys), ncol=min(len(ys), 2), width=5.2, height=3.8)
        groups = [((), df)] if not by else list(df.groupby(by, sort=True))
        for ax, c in zip(axes.flat, ys):
            for k, (key, part) in enumerate(groups[:12]):
                part = part.sort_values(x)
                xv, xl = axis(x, part[x].to_numpy(float), xunit)
                yv, yl = axis(c, part[c].to_numpy(float), yunit)
                key = key if isinstance(key, tuple) else (key,)
                text = ", ".join(_value_text(n, v) for n, v in zip(by, key)) if by else None
                ax.plot(xv, yv, "-o", ms=3, color=f"C{k % 10}", label=text)
            ax.set_ylabel(yl)
            if by:
                ax.legend(title=None if len(groups) <= 12 else f"first 12 of {len(groups)}")
        _finish_grid(axes, len(ys), nrow, ncol, xl)
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        return _save(fig, out, dpi)


def _value_text(name, v):
    val, lab = axis(name, np.array([v], float))
    unit = lab.split("[")[-1].rstrip("]") if "[" in lab else ""
    return f"{lab.split(' [')[0]} = {val[0]:.4g} {unit}".rstrip()


def _scatter(df, x, ys, out, *, dpi=None, xunit=None, yunit=None, title=""):
    return _column_panels(df, x, ys, out, dict(ncol=min(len(ys), 2), width=5.2, height=3.8),
                          dict(fmt="o", ms=3, alpha=0.7), dpi=dpi, xunit=xunit, yunit=yunit, title=title)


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
            ax.plot(part["deviation_pct"], yy, "o", color=f"C{k}", label=ref)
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
    ys = list(dict.fromkeys(ys))[:6]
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
    with plt.rc_context(STYLE):
        return _rotary(df, out, title, rot, comps, alphas, dpi)


def _rotary(df, out, title, rot, comps, alphas, dpi):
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
                    ax.plot(w, part[f"{key}_{c}"].to_numpy(), ls, color=f"C{k % 10}", lw=1.1, label=c.replace("_", " "))
            else:
                ax.plot(w, total, "-", color=f"C{n % 10}", lw=1.8, label=f"alpha = {a:g} deg")
                ax.plot(w, strip, "--", color=f"C{n % 10}", lw=1.0)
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


__all__ = ["plot_solution", "plot_table", "plot_branches", "read_table", "kind_of", "axis", "PlotError", "DPI",
           "FORMATS", "is_rotary_table", "plot_rotary_coefficients"]
