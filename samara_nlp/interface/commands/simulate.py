"""``samara simulate``: integrate a case's dynamics in time (models with dynamics only).

    samara simulate CASE --t-end "3 s" --out drop.parquet [--n-out 600] [--rtol 1e-8] [--atol 1e-8]
        [--set NAME=VALUE]... [--json] [--no-progress]

From the case's initial state (for a drop: its release), by the model's
CasADi integrator with exact Jacobians. Writes the trajectory (``t_s``, the
states and outputs with units in the column names, and the model's own
columns, e.g. the flight stage) to ``--out`` (.parquet or .csv; written to a
temporary file and renamed, so a file is never half-written). The steady
state is solved from the last point (``samara solve``'s equilibrium) and
shown beside it. Exit 0 when the run completed, 3 when the integrator failed
(the points before the failure are written), 130 when interrupted (the
points so far are written), 2 on bad input.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from ...core.errors import CaseError
from ..common import InputError, add_case_arguments
from ..tables import table


def register(subparsers):
    p = subparsers.add_parser("simulate", help="integrate a case's dynamics in time (a drop from rest, ...)",
                              description=__doc__.split("\n\n")[0].split(": ", 1)[1])
    add_case_arguments(p)
    p.add_argument("--t-end", required=True, metavar="TIME", help='end time with its unit, e.g. "3 s"')
    p.add_argument("--out", required=True, metavar="FILE.parquet", help="the trajectory (.parquet or .csv)")
    p.add_argument("--n-out", default="600", metavar="N", help="output intervals (default 600)")
    p.add_argument("--rtol", default="1e-8", metavar="R",
                   help="relative tolerance of the integrator, 1e-14 ... 1e-3 (default 1e-8)")
    p.add_argument("--atol", default="1e-8", metavar="A",
                   help="absolute tolerance, in units of each state's scale, 1e-14 ... 1e-3 (default 1e-8)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (there is none off a terminal)")
    p.set_defaults(func=run)


def _positive(text, flag, kind=float):
    from ...core.limits import plain_float

    if kind is int:                 # digits only: int() read "1_0" as 10
        t = str(text).strip()
        v = int(t) if t.isascii() and t.lstrip("+-").isdigit() and len(t) <= 12 else None
    else:
        v = plain_float(str(text))
    if v is None or not math.isfinite(v) or v <= 0:
        raise CaseError(flag, str(text), "a positive " + ("whole number" if kind is int else "number"))
    return v


def _time(text):
    from ...core.units import UnitError, to_si

    try:
        t, _ = to_si(text, "s")
    except UnitError as exc:
        raise CaseError("--t-end", text, f"a time with a unit, e.g. '3 s'; got {exc}") from None
    if not (math.isfinite(t) and t > 0):
        raise CaseError("--t-end", text, "a positive time")
    if not MIN_T_END_S <= t <= MAX_T_END_S:      # 1e-300 s wrote 600 denormal steps, 1e30 s ended in CVODES
        raise CaseError("--t-end", text, f"a time from {MIN_T_END_S:g} s to {MAX_T_END_S:g} s (as a drop "
                        f"record's times), not {t:.3g} s")
    return t


MIN_T_END_S, MAX_T_END_S = 1e-6, 1e6


def _out_path(text):
    from ..outputs import TABLE_SUFFIXES, check_writable

    return check_writable(text, "--out", TABLE_SUFFIXES)      # before the work: a folder, writable, not a dir


def write_atomic(df, out: Path, case=None, extra=None):
    """Write to a temporary file beside ``out`` and rename it: ``out`` is whole or untouched."""
    from ..outputs import write_table

    write_table(df, out, case=case, extra=extra)


def steady_state_meta(dyn, sol, traj) -> dict | None:
    """The table metadata's ``steady_state``: the equilibrium the run was compared with, as the
    trajectory's own columns in their units (the same output map at ``t`` = infinity), and its
    stability; None where it did not converge (nothing is claimed)."""
    import numpy as np

    from ...simulate.integrate import trajectory_table

    if sol is None or not sol.converged:
        return None
    x, p = np.asarray(sol.x_vec, float).reshape(-1), np.asarray(sol.p_vec, float).reshape(-1)
    if x.size != dyn.nxd + dyn.nz or p.size != len(dyn.p_names):    # not the dynamics' own unknowns
        return None
    row = trajectory_table(dyn, np.zeros(1), x[None, :dyn.nxd], x[None, dyn.nxd:], p)
    values = {c: float(row[c].iloc[0]) for c in row.columns if c != "t_s" and c in traj.columns
              and math.isfinite(float(row[c].iloc[0]))}
    return {"what": "the equilibrium (samara solve's, from the run's last point) the run was compared with",
            "stable": None if sol.stable is None else bool(sol.stable),
            "stability_criterion": sol.stability_criterion, "values": values}


class _Bar:
    """The command's progress bar (a tqdm bar on a terminal only, :mod:`..progress`) in
    simulated seconds."""

    def __init__(self, t_end, progress):
        self.progress, self.t_end = progress, t_end

    def __call__(self, t, t_end):
        self.progress("simulate", round(float(t), 6), float(t_end), f"t = {t:.4g} s")

    def close(self):
        self.progress.close()


def run(args) -> int:
    import numpy as np

    from ... import build, solve
    from ...simulate import SimulationError, simulate
    from ..common import jsonable, load_from_args

    t_end = _time(args.t_end)
    n_out = _positive(args.n_out, "--n-out", int)
    if n_out > 1_000_000:
        raise CaseError("--n-out", str(args.n_out), "at most 1000000 output intervals")
    from ...core.limits import check_integrator_tolerance

    rtol = check_integrator_tolerance(args.rtol, "--rtol")
    atol = check_integrator_tolerance(args.atol, "--atol")
    out = _out_path(args.out)
    case = load_from_args(args)
    system = build(case)
    dyn = system.dynamics
    if dyn is None:
        raise InputError(f"{case.where}: model '{case.model}' has no dynamics to simulate (only steady equilibria)")
    bar = _Bar(t_end, args.progress)
    try:
        traj = simulate(dyn, t_end, n_out=n_out, rtol=rtol, atol=atol, progress=bar)
    except SimulationError as exc:
        bar.close()
        raise InputError(f"{case.where}: {exc}") from None
    finally:
        bar.close()
    status, attrs = traj.attrs["status"], dict(traj.attrs)
    # the steady state of the same right-hand side, from the last point reached
    sol, eq, summary = None, None, {}
    try:
        if status == "interrupted":     # Ctrl-C in the integration: write what was integrated, at once
            raise KeyboardInterrupt
        last = traj.iloc[-1]
        start = np.concatenate([[last[c] for c in _columns(dyn, dyn.xd_names)],
                                [last[c] for c in _columns(dyn, dyn.z_names)]])
        sol = solve(system, x0=start)
        if not sol.converged:
            sol = solve(system)
        eq = sol.outputs if sol.converged else None
        if case.spec.trajectory is not None:
            traj, summary = case.spec.trajectory(traj, dyn, eq)
    except KeyboardInterrupt:          # keep the trajectory: write it without the analysis
        status = "interrupted"
    traj.attrs.clear()
    steady = steady_state_meta(dyn, sol, traj) if status != "interrupted" else None
    try:
        write_atomic(traj, out, case=case, extra={"steady_state": steady} if steady else None)
    except KeyboardInterrupt:
        print("samara simulate: interrupted while writing; nothing written", file=sys.stderr)
        return 130
    shown = [c for c in ("sink_rate_m_s", "spin_rate_rad_s", "cone_angle_deg") if c in traj.columns]
    final = {c: float(traj[c].iloc[-1]) for c in shown}
    from ...core.names import SCHEMA_VERSION

    result = {
        "schema_version": SCHEMA_VERSION, "model": case.model, "case": case.name, "status": status, "message": attrs["message"],
        "t_end_s": t_end, "t_reached_s": attrs["t_reached_s"], "points": len(traj), "out": str(out),
        "integrator": {k: attrs[k] for k in ("method", "jacobian", "rtol", "atol")} | {"stats": attrs["stats"]},
        "final": final, "equilibrium": None if sol is None else {
            "converged": bool(sol.converged), "stable": sol.stable, "tolerance": sol.tolerance,
            "outputs": {c: eq[c] for c in shown} if eq else None,
            "eigenvalues": None if sol.eigenvalues is None else
            [{"re": float(e.real), "im": float(e.imag)} for e in sol.eigenvalues[:6]],     # the 6 rightmost,
            "n_eigenvalues": None if sol.eigenvalues is None else int(len(sol.eigenvalues))},  # of how many
        "stages": summary, "reference": {k: {"source": r.source, "values": r.values} for k, r in case.reference.items()},
    }
    if args.json:
        print(json.dumps(jsonable(result), indent=2))
    else:
        print(f"{case.model}: {case.name}  ({case.title})")
        head = f"{status}: t = {attrs['t_reached_s']:.6g} s of {t_end:.6g} s, {len(traj)} points -> {out}"
        print(head + (f"\n  {attrs['message']}" if attrs["message"] and status != "completed" else ""))
        st = attrs["stats"]
        print(f"integrator: {attrs['method']} ({attrs['jacobian']} Jacobian), rtol {attrs['rtol']:g}, atol "
              f"{attrs['atol']:g}; {st['steps']} steps, {st['wall_s']:.3g} s")
        if summary:
            print("flight stages: " + _stages_text(summary))
        refs = list(case.reference.values())
        head = ["output", "end of run", "equilibrium"] + [r.label for r in refs]
        # a solve that never ran (the run interrupted first) is not one that failed
        no_eq = "not computed" if sol is None else "not converged"
        rows = [[c, final[c], eq[c] if eq else no_eq] + [r.values.get(c, "") for r in refs] for c in shown]
        print(table(head, rows))
        if sol is not None and sol.converged and sol.eigenvalues is not None:
            from ..common import stability_text
            print("equilibrium " + stability_text(sol))
    from ...numerics import interrupt

    if status == "interrupted":
        print(f"samara simulate: interrupted; the {len(traj)} points computed are in {out}", file=sys.stderr)
        return 130
    if interrupt.interrupted():     # Ctrl-C while the finished run was analysed or written: said, not dropped
        print(f"samara simulate: interrupted after the run was complete; its {len(traj)} points are in {out}",
              file=sys.stderr)
        return 130
    if status != "completed":   # the reason on stderr too (it was only on stdout or in the JSON)
        print(f"samara simulate: {status} at t = {attrs['t_reached_s']:.6g} s of {t_end:.6g} s: "
              f"{attrs['message'] or 'the integrator stopped'}; the {len(traj)} points computed are in {out}",
              file=sys.stderr)
        return 3
    if sol is not None and not sol.converged:   # the trajectory is complete; the steady state beside it is not
        print(f"samara simulate: warning: the steady state was not found ({sol.message.split(';')[0]}): the "
              "table beside the run has no equilibrium column", file=sys.stderr)
    return 0


def _stages_text(summary) -> str:
    """The flight stages in words; a stage not reached by the end of the run is said, not printed as nan."""
    def at(key):
        v = summary.get(key)
        return None if v is None or not math.isfinite(v) else v

    ff, auto = at("free_fall_end_s"), at("autorotation_start_s")
    if ff is None:
        return f"free fall to the end of the run (the blade never carried half the weight; {summary['criterion']})"
    if auto is None:
        return (f"free fall until {ff:.4g} s, then flip to the end of the run: autorotation not reached "
                f"({summary['criterion']})")
    return (f"free fall until {ff:.4g} s, flip until {auto:.4g} s, then autorotation "
            f"(transition time {at('transition_time_s') or auto:.4g} s; {summary['criterion']})")


def _columns(dyn, names):
    from ...core.dynamics import column_name

    return [column_name(n, dyn.unit(n)) for n in names]
