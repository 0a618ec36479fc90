"""Time integration of a :class:`~samara_nlp.core.dynamics.DynamicSystem`.

The integrator is the system's cached CasADi integrator (CVODES for an ODE,
IDAS for a DAE; exact Jacobians from the graph), run chunk by chunk: after
each chunk the states are kept, a progress callback is told, and an
interrupt (Ctrl-C) or an integrator failure stops the run with everything
computed so far (the table's ``attrs`` say how it ended).
"""
from __future__ import annotations

from ..numerics.errors import NotConvergedError

import logging
import math
import time

import numpy as np

from ..core.dynamics import column_name
from ..numerics.interrupt import check as check_stop

log = logging.getLogger(__name__)

CHUNKS = 10      # a run is integrated in this many chunks: progress, interrupts and failures are per chunk


class SimulationError(NotConvergedError):
    """A simulation could not start (an inconsistent initial state, bad arguments)."""


def simulate(system, t_end, *, x0=None, p=None, n_out=200, rtol=1e-8, atol=1e-8, progress=None,
             method="auto", jacobian="exact", max_num_steps=100000, chunks=None):
    """Integrate ``system`` from ``x0`` (default: its ``initial`` state) over ``[0, t_end]`` seconds.

    ``p``: parameters (default ``system.p0``). ``n_out`` output intervals
    (rounded up to a multiple of ``chunks``, default :data:`CHUNKS`; each
    chunk restarts the integrator, which costs steps: 60 chunks took 4.6x
    the time of 10 on the A. palmatum drop); ``rtol`` and
    ``atol`` are the integrator's tolerances, ``atol`` in units of each
    state's scale. ``progress(t_done, t_end)`` is called after every chunk.
    ``jacobian="fd"`` makes the integrator's Newton matrices from finite
    differences of the right-hand side instead (for comparison only).

    Returns the trajectory as a DataFrame: ``t_s``, the differential states,
    the algebraic unknowns (names with their units) and the outputs.
    ``table.attrs``: ``status`` (``"completed"``, ``"interrupted"`` or
    ``"failed"``), ``message`` (the integrator's own words on a failure),
    ``t_reached_s``, ``method``, ``jacobian``, ``rtol``, ``atol``, ``stats``
    (integrator steps, right-hand-side and Jacobian evaluations, wall time).
    """
    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > 0):
        raise SimulationError(f"the end time must be a positive number of seconds, not {t_end!r}")
    if int(n_out) < 1:
        raise SimulationError("n_out must be at least 1")
    from ..core.limits import check_integrator_tolerance

    rtol, atol = check_integrator_tolerance(rtol, "rtol"), check_integrator_tolerance(atol, "atol")
    p = system.p0 if p is None else np.asarray(p, float).reshape(-1)
    if p.size != len(system.p_names):
        raise SimulationError(f"{system.name}: p has {p.size} entries for {len(system.p_names)} parameters")
    xd0 = system.initial if x0 is None else np.asarray(x0, float).reshape(-1)
    if xd0.size != system.nxd:
        raise SimulationError(f"{system.name}: x0 has {xd0.size} entries for {system.nxd} states")
    if not np.all(np.isfinite(xd0)):
        raise SimulationError(f"{system.name}: the initial state is not finite")
    n_chunks = min(int(chunks) if chunks else CHUNKS, int(n_out))
    m = math.ceil(int(n_out) / n_chunks)
    T = float(t_end) / n_chunks
    F = system.integrator(method=method, jacobian=jacobian, rtol=rtol, atol=atol, points=m,
                          max_num_steps=max_num_steps)
    xs, _ = system.scales(p)
    try:
        z0 = system.consistent_z(xd0, p)
    except RuntimeError as exc:
        raise SimulationError(str(exc)) from None
    f0, _ = system.rhs(xd0, z0, p)
    if not np.all(np.isfinite(f0)):
        bad = [system.xd_names[i] for i in np.flatnonzero(~np.isfinite(f0))][:3]
        raise SimulationError(f"{system.name}: the right-hand side is not finite at the initial state "
                              f"(d/dt {', d/dt '.join(bad)})")
    ts, X, Z = [0.0], [xd0.copy()], [z0.copy()]
    u, z = xd0 / xs, z0
    pe = np.concatenate([p, [T]])
    status, message = "completed", ""
    totals = {"steps": 0, "rhs_evaluations": 0, "jacobian_evaluations": 0}
    t0 = time.perf_counter()
    try:
        for k in range(n_chunks):
            check_stop()        # a deferred Ctrl-C / SIGTERM stops between chunks (it ran to t_end, 64 s on)
            try:
                out = F(x0=u, z0=z, p=pe)
            except RuntimeError as exc:
                # keep the output points of this chunk before the failure: redo it point by point
                F1 = system.integrator(method=method, jacobian=jacobian, rtol=rtol, atol=atol, points=1,
                                       max_num_steps=max_num_steps)
                t_fail, err = k * T, exc
                for j in range(m):
                    try:
                        o1 = F1(x0=u, z0=z, p=np.concatenate([p, [T / m]]))
                    except RuntimeError as exc1:
                        err = exc1
                        break
                    u = np.asarray(o1["xf"], float).reshape(-1)
                    z = np.asarray(o1["zf"], float).reshape(-1)
                    t_fail = k * T + (j + 1) * T / m
                    ts.append(t_fail)
                    X.append(u * xs)
                    Z.append(z.copy())
                status = "failed"
                message = (f"the integrator ({F.class_name()}) failed between t = {t_fail:.6g} s and "
                           f"{t_fail + T / m:.6g} s: {_last_line(err)}")
                if system.nz and t_fail == 0.0:
                    # a DAE that cannot leave its release: at rest a quasi-steady balance can have no slope
                    # (A41 with inflow quasi_steady: IDA_CONV_FAIL from rest, runs from 0.05 m/s)
                    message += ("; the algebraic states (" + ", ".join(system.z_names[:3])
                                + (", ..." if system.nz > 3 else "") + ") could not be followed from the release"
                                + (" at rest, where a quasi-steady balance can have no slope: a release with "
                                   "some motion, or the model's ODE form, starts" if not np.any(xd0) else ""))
                log.warning(message)
                break
            st = F.stats()
            totals["steps"] += int(st.get("nsteps", 0))
            totals["rhs_evaluations"] += int(st.get("nfevals", st.get("nresevals", 0)))
            totals["jacobian_evaluations"] += int(st.get("n_call_jacF", 0))
            xf = np.asarray(out["xf"], float).reshape(system.nxd, m)
            zf = np.asarray(out["zf"], float).reshape(system.nz, m)
            if not np.all(np.isfinite(xf)):
                status, message = "failed", f"the state became non-finite between t = {k * T:.6g} s and {(k + 1) * T:.6g} s"
                break
            ts.extend(k * T + T * np.arange(1, m + 1) / m)
            X.extend((xf * xs[:, None]).T)
            Z.extend(zf.T)
            u, z = xf[:, -1], zf[:, -1]
            if progress is not None:
                progress((k + 1) * T, float(t_end))
    except KeyboardInterrupt:           # keep what was integrated: the caller writes it out
        status, message = "interrupted", "interrupted"
    wall = time.perf_counter() - t0
    table = trajectory_table(system, np.array(ts), np.array(X), np.array(Z).reshape(len(ts), system.nz), p)
    table.attrs.update(status=status, message=message, t_reached_s=float(ts[-1]), t_end_s=float(t_end),
                       method=F.class_name(), jacobian=jacobian, rtol=float(rtol), atol=float(atol),
                       stats=dict(totals, wall_s=wall))
    return table


def trajectory_table(system, t, X, Z, p):
    """Times, states, algebraic unknowns and outputs as one DataFrame (column names carry units)."""
    import pandas as pd

    g = system.graph
    n = len(t)
    cols = {"t_s": t}
    for j, name in enumerate(system.xd_names):
        cols[column_name(name, system.unit(name))] = X[:, j]
    for j, name in enumerate(system.z_names):
        cols[column_name(name, system.unit(name))] = Z[:, j]
    if system.y_names and n:
        Y = np.asarray(g.outputs.map(n)(X.T, Z.T if system.nz else np.zeros((0, n)), np.tile(p[:, None], (1, n))),
                       float).reshape(len(system.y_names), n)
        # an output undefined where the state is (a lift coefficient at rest: inf) is missing, not a number
        # (samara fit refused samara's own table)
        Y[~np.isfinite(Y)] = np.nan
        for j, name in enumerate(system.y_names):
            if name not in cols:
                cols[name] = Y[j]
    return pd.DataFrame(cols)


def _last_line(exc):
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    return lines[-1] if lines else type(exc).__name__
