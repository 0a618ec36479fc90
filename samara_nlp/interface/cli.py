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
import json
import re
import sys
from pathlib import Path

from ..core.serialize import jsonable as _jsonable
from ..core.methods import METHODS
from .tables import table

EXIT_OK, EXIT_INPUT, EXIT_NOT_CONVERGED, EXIT_INTERRUPTED = 0, 2, 3, 130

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

exit codes:
  0    success (converged)
  2    bad input: one line on stderr naming the file, the key and what was expected
  3    not converged or incomplete (the JSON, if asked for, is still printed)
  130  interrupted (Ctrl-C): what was computed is kept, and the message says where
"""


class InputError(Exception):
    """Bad command-line input that is not a case-file problem."""


# ----------------------------------------------------------------------------
def reference_dict(case) -> dict:
    return {label: {"source": ref.source, "values": dict(ref.values), **({"note": ref.note} if ref.note else {})}
            for label, ref in case.reference.items()}


def x_units(case, system) -> dict:
    units = {u.name: u.unit for u in case.spec.unknowns}
    return {n: units.get(n, "") for n in system.x_names}


def solution_dict(case, system, sol) -> dict:
    """The JSON contract of ``samara solve --json`` (keep field names stable)."""
    from ..core.names import SCHEMA_VERSION

    return _jsonable({
        "schema_version": SCHEMA_VERSION,
        "model": case.model,
        "case": case.name,
        "title": case.title,
        "path": str(case.path) if case.path else None,
        "options": dict(case.options),
        "converged": bool(sol.converged),
        "iterations": int(sol.iterations),
        "residual_norm": sol.residual_norm,
        "tolerance": sol.tolerance,
        "method": sol.method,
        "message": sol.message,
        "x": sol.x,
        "x_units": x_units(case, system),
        "outputs": sol.outputs,
        "parameters": system.parameters(),
        "worst_residuals": [{"name": n, "value": v, "scaled": s} for n, v, s in sol.worst],
        "reference": reference_dict(case),
        # models with dynamics: the equilibrium's eigenvalues (J v = lambda M v) and its stability
        "stable": sol.stable,
        "eigenvalues": None if sol.eigenvalues is None else
        [{"re": float(e.real), "im": float(e.imag)} for e in sol.eigenvalues],
    })


def outputs_table(case, sol) -> str:
    """Computed outputs beside each reference set, with deviations."""
    refs = list(case.reference.values())
    head = ["output", "computed"] + [r.label for r in refs] + [f"dev. {r.label}" for r in refs]
    rows = []
    for name, val in sol.outputs.items():
        vals, devs = [], []
        for r in refs:
            ref = r.values.get(name)
            vals.append(ref)
            devs.append(f"{100 * (val - ref) / ref:+.2f} %" if ref else "")
        rows.append([name, val] + vals + devs)
    text = table(head, rows)
    if refs:
        text += "\n\n" + "\n".join(f"{r.label}: {r.source}" + (f"\n  note: {r.note}" if r.note else "")
                                    for r in refs)
    return text


def stability_text(sol, n=6) -> str:
    """The equilibrium's stability and its rightmost eigenvalues, for the terminal."""
    ev = sol.eigenvalues
    head = "stable" if sol.stable else f"UNSTABLE ({sol.n_unstable} eigenvalue(s) with positive real part)"
    shown = ", ".join(f"{e.real:.6g}{e.imag:+.6g}i" if abs(e.imag) > 0 else f"{e.real:.6g}" for e in ev[:n])
    more = f" (and {len(ev) - n} more)" if len(ev) > n else ""
    return f"{head}; eigenvalues [1/s], rightmost first: {shown}{more}"


def load_from_args(args):
    """The case named by ``args.case`` with the ``--set`` overrides applied."""
    return _load(args)


def _load(args):
    from ..core.case import load_case, parse_assignments

    overrides = parse_assignments(getattr(args, "set", None), where="--set")
    return load_case(args.case, overrides=overrides, origin="--set")


# ----------------------------------------------------------------------------
def cmd_solve(args):
    from .. import build, solve
    from ..core.limits import check_tolerance
    from ..solve import check_method
    from .outputs import check_writable, write_table

    tol = check_tolerance(args.tol, "--tol") if args.tol is not None else None
    case = _load(args)
    system = build(case)
    if args.method:
        check_method(system, args.method, "--method")
    if args.table and system.profiles is None:
        raise InputError(f"--table: model '{case.model}' has no distributions to write")
    if args.nodes and "nodes" not in system.graph.tables:
        raise InputError(f"--nodes: model '{case.model}' has no mesh nodes to write")
    for flag, out in (("--table", args.table), ("--nodes", args.nodes)):
        if out:
            check_writable(out, flag)
    sol = solve(system, method=args.method, tol=tol, progress=args.progress)
    written = []
    if sol.converged:                       # an unconverged point is never written as a solution
        if args.table:
            write_table(system.profile_table(sol.x_vec, sol.p_vec), args.table)
            written.append(f"distributions written to {args.table}")
        if args.nodes:
            df = system.table("nodes", sol.x_vec, sol.p_vec)
            for c in df.columns:
                if not c.endswith("_m"):           # node indices
                    df[c] = df[c].round().astype(int)
            write_table(df, args.nodes)
            written.append(f"node coordinates written to {args.nodes}")
    elif args.table or args.nodes:
        written.append("not converged: no distributions or node coordinates written")
    if args.json:
        print(json.dumps(solution_dict(case, system, sol), indent=2))
    else:
        print(f"{case.model}: {case.name}  ({case.title})")
        print(f"{'converged' if sol.converged else 'NOT CONVERGED'}: {sol.message} [{sol.method}]")
        print()
        print(outputs_table(case, sol))
        if sol.eigenvalues is not None:
            print("\n" + stability_text(sol))
        if written:
            print("\n" + "\n".join(written))
    return EXIT_OK if sol.converged else EXIT_NOT_CONVERGED


def cmd_show(args):
    case = _load(args)
    df = case.table()
    if args.json:
        from ..core.names import SCHEMA_VERSION
        print(json.dumps(_jsonable({"schema_version": SCHEMA_VERSION, "model": case.model, "case": case.name,
                                    "options": case.options, "parameters": df.to_dict(orient="records")}), indent=2))
        return EXIT_OK
    print(f"{case.model}: {case.name}  ({case.title})")
    print("options: " + ", ".join(f"{k}={v}" for k, v in case.options.items()))
    print()
    print(table(list(df.columns), df.itertuples(index=False, name=None)))
    return EXIT_OK


def cmd_plot(args):
    from .outputs import atomic_path, check_writable
    from .plots import (PlotError, check_out, is_rotary_table, plot_rotary_coefficients, plot_solution, plot_table,
                        read_table)

    try:
        dpi = int(args.dpi)
    except ValueError:
        dpi = 0
    if not 20 <= dpi <= 2400:
        raise InputError(f"--dpi: {args.dpi}: a whole number of dots per inch from 20 to 2400")
    try:
        if args.out:
            check_out(args.out)
        if Path(args.case).suffix.lower() in (".parquet", ".csv", ".json"):
            path = Path(args.case)
            out = check_writable(args.out or path.with_suffix(".png"), "--out")
            df = read_table(path)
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
        from .. import build, solve
        from ..solve import check_method

        case = _load(args)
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

    from .commands.coefficients import _values
    want = np.degrees(np.concatenate([_values(a, "--alpha", "rad") for a in alpha.split(",")]))
    have = np.unique(df["alpha_deg"].to_numpy())
    pick = [have[np.argmin(np.abs(have - a))] for a in want]
    for a, h in zip(want, pick):
        if abs(a - h) > 1e-6:
            raise InputError(f"{path}: no rows at alpha = {a:g} deg (angles: {', '.join(f'{v:g}' for v in have)})")
    return df[np.isin(df["alpha_deg"], pick)]


# ----------------------------------------------------------------------------
def add_case_arguments(p, *, case_help="case file (YAML)"):
    """The positional CASE and the repeatable --set NAME=VALUE every command takes."""
    p.add_argument("case", help=case_help)
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help='override a parameter or option, e.g. --set mass="0.45 g" (repeatable)')


_OWN = ("solve", "show", "plot")


def parser(command: str | None = None) -> argparse.ArgumentParser:
    """The whole command line; for ``command`` one of solve/show/plot, without the other commands'
    modules (importing and registering them is a tenth of a seed-001 solve)."""
    from .. import __version__

    ap = argparse.ArgumentParser(prog="samara", description=__doc__.split("\n\n")[0], epilog=EPILOG,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=f"samara {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("solve", help="solve a case's steady equilibrium")
    add_case_arguments(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON (a stable contract)")
    p.add_argument("--table", metavar="OUT.csv", help="write the spanwise/per-strip distributions")
    p.add_argument("--nodes", metavar="OUT.csv", help="write the mesh node coordinates (models with a mesh)")
    p.add_argument("--method", choices=METHODS, help="solver (default: the case's, else auto)")
    p.add_argument("--tol", type=float, help="tolerance on the scaled residual (default 1e-10)")
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser("show", help="show a case's parameters with units and provenance")
    add_case_arguments(p)
    p.add_argument("--json", action="store_true", help="print the parameters as JSON")
    p.set_defaults(func=cmd_show)

    p = sub.add_parser("plot", help="solve a case and plot its distributions, or plot any table samara wrote",
                       description="Plot a solved case's distributions, or a table samara wrote: a branch "
                       "(continue --out), a spin curve, a sweep, uncertainty samples, distributions, a trajectory, "
                       "drops, or a validation (validate --out FILE.json).")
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
    p.set_defaults(func=cmd_plot)

    if command not in _OWN:
        from .commands import register_all
        register_all(sub)
    for p in sub.choices.values():       # every command: progress on a terminal unless told not to
        if not any("--no-progress" in a.option_strings for a in p._actions):
            p.add_argument("--no-progress", action="store_true", help="no progress bar (it shows on a terminal only)")
    return ap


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

    from ..core.case import CaseError
    from ..numerics.interrupt import deferred_interrupt
    from ..numerics import single_threaded_blas
    from .progress import Bar

    single_threaded_blas()
    bar = Bar(args=args)
    args.progress = bar
    out = _Stdout(sys.stdout, bar)
    with redirect_stdout(out), deferred_interrupt():
        try:
            code = args.func(args)
        except CaseError as exc:
            bar.close()
            print(f"samara: error: {exc}", file=sys.stderr)
            code = EXIT_INPUT
        except InputError as exc:
            bar.close()
            print(f"samara: error: {exc}", file=sys.stderr)
            code = EXIT_INPUT
        except KeyboardInterrupt:
            bar.close()
            print("samara: interrupted", file=sys.stderr)
            code = EXIT_INTERRUPTED
        finally:
            bar.close()
        out.flush()
    return code


if __name__ == "__main__":
    sys.exit(main())
