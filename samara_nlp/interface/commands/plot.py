"""``samara plot``: a solved case's distributions, or any table samara wrote."""
from __future__ import annotations

import sys
from pathlib import Path

from ...core.methods import METHODS
from ..common import (EXIT_NOT_CONVERGED, EXIT_OK, InputError, add_case_arguments, grid_values,
                      load_from_args)


def run(args):
    from ..outputs import atomic_path, check_writable
    from ..plots import (PlotError, check_out, is_rotary_table, plot_rotary_coefficients, plot_solution, plot_table,
                        read_table)

    text = str(args.dpi).strip()
    dpi = int(text) if text.isascii() and text.isdigit() and len(text) <= 6 else 0     # not "1_00"
    if not 20 <= dpi <= 2400:
        raise InputError(f"--dpi: {args.dpi}: a whole number of dots per inch from 20 to 2400")
    try:
        if args.out:
            check_out(args.out)
        if Path(args.case).suffix.lower() in (".parquet", ".csv", ".json"):
            path = Path(args.case)
            for flag in ("set", "method"):                       # case options, not silently ignored
                if getattr(args, flag):
                    raise InputError(f"--{flag}: an option of a case, not of a table ({path})")
            out = check_writable(args.out or path.with_suffix(".png"), "--out")
            df = read_table(path)
            if args.alpha is not None and not is_rotary_table(df):     # it was ignored
                raise InputError(f"--alpha: {args.alpha}: an option of a rotary-coefficient table (samara "
                                 f"coefficients --out), not of {path}")
            if is_rotary_table(df) and any(getattr(args, k, None) for k in ("x", "y", "x_unit", "y_unit")):
                # its figure is fixed: the options were ignored and the same figure drawn
                raise InputError(f"--x, --y, --x-unit, --y-unit: options of other tables; a rotary-coefficient "
                                 f"table ({path}) is drawn against alpha, one line per omega (--alpha chooses)")
            with atomic_path(out) as tmp:
                if is_rotary_table(df):
                    plot_rotary_coefficients(_alphas(df, args.alpha, path), tmp, dpi=dpi)
                else:
                    try:
                        plot_table(df, tmp, x=args.x, y=args.y, dpi=dpi, xunit=args.x_unit, yunit=args.y_unit)
                    except PlotError as exc:       # name the table the message is about
                        raise PlotError(str(exc) if str(exc).startswith(str(path)) else f"{path}: {exc}") from None
            print(f"wrote {out}")
            return EXIT_OK
        from ... import build, solve
        from ...solve import check_method

        for flag in ("x", "y", "x_unit", "y_unit", "alpha"):   # table options, not silently ignored
            if getattr(args, flag) is not None:
                raise InputError(f"--{flag.replace('_', '-')}: {getattr(args, flag)}: an option of a table "
                                 f"(.csv, .parquet, .json), not of a case ({args.case})")
        case = load_from_args(args)
        out = check_writable(args.out or f"{case.name}.png", "--out")
        system = build(case)
        if args.method:
            check_method(system, args.method, "--method")
        sol = solve(system, method=args.method, progress=args.progress)
        if not sol.converged:
            print(f"samara: not converged, nothing plotted: {sol.message}", file=sys.stderr)
            return EXIT_NOT_CONVERGED
        with atomic_path(out) as tmp:
            plot_solution(case, system, sol, tmp, dpi=dpi)
    except PlotError as exc:
        raise InputError(str(exc)) from None
    print(f"wrote {out}")
    return EXIT_OK


def _alphas(df, alpha, path):
    """A rotary-coefficient table's rows at the angles ``--alpha`` names (all without it)."""
    if not alpha:
        return df
    import numpy as np

    want = np.degrees(np.concatenate([grid_values(a, "--alpha", "rad") for a in alpha.split(",")]))
    have = np.unique(df["alpha_deg"].to_numpy())
    pick = [have[np.argmin(np.abs(have - a))] for a in want]
    for a, h in zip(want, pick):
        if abs(a - h) > 1e-6:
            raise InputError(f"{path}: no rows at alpha = {a:g} deg (angles: {', '.join(f'{v:g}' for v in have)})")
    if len(set(pick)) < len(pick):         # as other list options: a repeated angle is a slip, not a choice
        raise InputError(f"--alpha: {alpha}: each angle once")
    return df[np.isin(df["alpha_deg"], pick)]


def register(subparsers):
    p = subparsers.add_parser("plot", help="solve a case and plot its distributions, or plot any table samara wrote",
                              description="Plot a solved case's distributions, or a table samara wrote: a branch "
                              "(continue --out), a spin curve, a sweep, uncertainty samples, distributions, a "
                              "trajectory, drops, or a validation (validate --out FILE.json).")
    add_case_arguments(p, case_help="case file (YAML), or a table samara wrote (.csv, .parquet, .json)")
    p.add_argument("--out", metavar="FILE.png|pdf|svg",
                   help="the figure; its suffix picks the format (.png, or vector .pdf/.svg; default CASE.png)")
    p.add_argument("--dpi", metavar="N", default="200", help="resolution of a .png figure (default 200)")
    p.add_argument("--x", metavar="COLUMN", help="table: the column on the x axis (default: by the table's kind, "
                   "e.g. the continued parameter)")
    p.add_argument("--y", metavar="COLUMN[,COLUMN...]", help="table: the column(s) on the y axis (default: "
                   "sink_rate_m_s where there is one)")
    p.add_argument("--x-unit", metavar="UNIT", help='unit to show the x column in, e.g. "g" (default: a readable one)')
    p.add_argument("--y-unit", metavar="UNIT", help='unit to show the y column(s) in, e.g. "mN"')
    p.add_argument("--alpha", help="rotary-coefficient table: the angle(s) of attack to draw, e.g. '50 deg' or "
                   "'35 deg,50 deg' (default all)")
    p.add_argument("--method", choices=METHODS, help="solver (default: the case's, else auto)")
    p.set_defaults(func=run)
