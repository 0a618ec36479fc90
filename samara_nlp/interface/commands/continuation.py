"""``samara continue`` (branches in a parameter), ``samara roots`` (all
equilibria at one point) and ``samara spin`` (torque against spin rate)."""
from __future__ import annotations

from ...numerics.errors import NoEquilibriumError

import json
import sys


from ..tables import table, write_columns, write_frame


def _units(case, name, text, flag="--to"):
    from ...core.case import CaseError, read_value

    spec = case.spec.parameter(name)
    if spec is None:
        raise CaseError("--param", name, f"a parameter of model '{case.model}' "
                        f"(known: {', '.join(p.name for p in case.spec.parameters if not p.structural)})")
    if spec.structural:
        raise CaseError("--param", name, "a continuous parameter (mesh counts and options change the structure)")
    return read_value(spec, text, flag, name)[0]     # with the parameter's physical range


def _units_of(case):
    return {u.name: u.unit for u in case.spec.unknowns}


def _outputs_once(outputs):
    """Each --outputs name once (a name given twice was a column twice in the table), as sensitivity's."""
    from ...core.errors import CaseError

    twice = next((o for i, o in enumerate(outputs) if o in outputs[:i]), None)
    if twice is not None:
        raise CaseError("--outputs", twice, "each output once; this one is named twice")


def points_table(branch, name, unit, outputs, units=None):
    """A branch's points as written (``samara continue --out``): the parameter's value in
    its SI unit (``mass_kg``), the outputs, the spin-torque slope and stability, the
    special-point label and the step; the naming rule of :mod:`samara_nlp.core.names`.
    A dict of columns (name -> array), in order; no pandas (``_frame`` makes one for Parquet)."""
    import numpy as np

    from ...core.names import column

    have = set(branch.columns())
    n = len(branch)
    out = {"branch": np.zeros(n, int), "parameter": np.array([name] * n, dtype=object)}
    out[column(name, unit)] = branch.column(name) if name in have else np.full(n, np.nan)
    for o in outputs:
        if o in have:
            out[o] = branch.column(o)
    if "spin_torque_slope" in have:
        out["spin_torque_slope_n_m_s"] = branch.column("spin_torque_slope")
    for c in ("stable", "n_unstable"):
        if c in have:
            out[c] = branch.column(c)
    out["label"] = branch.column("label") if "label" in have else np.array([""] * n, dtype=object)
    out["step"] = branch.column("step") if "step" in have else np.zeros(n, int)
    if "corrector_iterations" in have:
        out["corrector_iterations"] = branch.column("corrector_iterations")
    for c in ("step", "corrector_iterations", "n_unstable"):     # whole numbers, as pandas wrote them
        if c in out and out[c].dtype != object and np.all(np.isfinite(out[c].astype(float))):
            out[c] = out[c].astype(int)
    return out


def _records(cols):
    """The rows of a dict of columns as JSON-ready dicts (NaN as null, as pandas' to_json)."""
    import math

    names = list(cols)
    n = len(next(iter(cols.values()))) if cols else 0
    recs = []
    for k in range(n):
        rec = {}
        for c in names:
            v = cols[c][k]
            v = v.item() if hasattr(v, "item") else v
            rec[c] = None if isinstance(v, float) and math.isnan(v) else v
        recs.append(rec)
    return recs


def _frame(cols):
    import pandas as pd

    df = pd.DataFrame({c: list(v) for c, v in cols.items()})
    for c in ("stable",):
        if c in df and df[c].map(lambda v: isinstance(v, bool)).all():
            df[c] = df[c].astype(bool)
    return df


def _more_branches(args, system, branch, unit):
    """``--switch`` and ``--fold-in``: the other branches at branch points and the folds' curves in a second
    parameter, as JSON and as lines for the terminal (and ``--fold-out``)."""
    import numpy as np

    from ...continuation.systems import fold_curves, switched_branches
    from ...core.names import column

    doc, lines = {"branches": [], "fold_curves": []}, []
    if getattr(args, "switch", False):
        found = switched_branches(system, branch)
        if not found:
            lines.append("--switch: the branch has no located branch point")
        for sp, d, b in found:
            if isinstance(b, Exception):
                lines.append(f"branch point at {args.param} = {sp.p:.10g} {unit}: switching ({d:+d}) failed: {b}")
                continue
            vals = branch.meta["origin"] + branch.meta["scale"] * np.asarray(b.p, float)
            doc["branches"].append({"parameter": args.param, "unit": unit, "from_branch_point": float(sp.p),
                                    "direction": d, "stop_reason": b.stop_reason, "values": vals.tolist(),
                                    "x": np.asarray(b.x, float).tolist()})
            lines.append(f"branch point at {args.param} = {sp.p:.10g} {unit}: the other branch ({d:+d}): "
                         f"{len(b)} points, {args.param} {vals.min():.6g}..{vals.max():.6g} {unit} ({b.stop_reason})")
    if getattr(args, "fold_in", None):
        from ...studies.sweep.grid import parse_range

        q, (lo, hi) = parse_range(args.fold_in, system.case.spec, where="--fold-in")
        qunit = system.case.spec.parameter(q).unit
        rows = []
        found = fold_curves(system, branch, q, lo, hi)
        if not found:
            lines.append("--fold-in: the branch has no located fold to follow")
        for k, (sp, curves) in enumerate(found):
            for c in curves:
                if isinstance(c, Exception):
                    lines.append(f"fold at {args.param} = {sp.p:.10g} {unit}: its curve in {q} failed: {c}")
                    continue
                pts = c.points
                cusps = [s for s in c.special_points if s.kind == "cusp"]
                doc["fold_curves"].append({"fold": float(sp.p), "parameter": args.param, "second": q,
                                           column(args.param, unit): pts["p"].tolist(), column(q, qunit):
                                           pts["q"].tolist(), "stop_reason": c.stop_reason,
                                           "cusps": [{"p": float(s.p), "q": float(s.extra.get("q", np.nan))}
                                                     for s in cusps]})
                lines.append(f"fold at {args.param} = {sp.p:.10g} {unit} followed in {q}: {len(pts)} points, "
                             f"{q} {pts['q'].min():.6g}..{pts['q'].max():.6g} {qunit}, {len(cusps)} cusp(s) "
                             f"({c.stop_reason})")
                for _, r in pts.iterrows():
                    rows.append({"fold": k, column(args.param, unit): r["p"], column(q, qunit): r["q"],
                                 "cusp_test": r.get("cusp_test", np.nan)})
        if getattr(args, "fold_out", None) and rows:
            import pandas as pd

            from ..outputs import write_table

            write_table(pd.DataFrame(rows), args.fold_out, case=system.case)
            lines.append(f"fold curves written to {args.fold_out}")
    return doc, lines


def branch_json(branch, name, unit, table, x_names=None):
    import numpy as np

    from ..common import jsonable

    # every digit (pandas' to_json kept 10 decimals: 7 significant digits of a mass_kg), no pandas
    recs = jsonable(_records(table))
    xs = np.asarray(branch.x, float)
    if x_names and xs.ndim == 2 and xs.shape[1] == len(x_names):
        for rec, x in zip(recs, xs):
            rec["x"] = dict(zip(x_names, map(float, x)))
    return {
        "parameter": name,
        "unit": unit,
        "stop_reason": branch.stop_reason,
        "points": recs,
        "special_points": [{"kind": sp.kind, "parameter": name, "value": sp.p, "unit": unit,
                            "located": bool(sp.located), "error_estimate": sp.p_error_estimate,
                            "x": dict(zip(x_names, map(float, sp.x))) if x_names and sp.x is not None and
                            len(sp.x) == len(x_names) else None}
                           for sp in branch.special_points],
    }


def _write(df, out, **meta):
    """Write a table atomically (an interrupt never leaves half a file), with its metadata."""
    write_frame(df, out, **meta)


def _empty_points(system, name, unit, outputs):
    import pandas as pd

    from ...core.names import column

    cols = ["branch", "parameter", column(name, unit)] + list(outputs) + (
        ["spin_torque_slope_n_m_s", "stable"] if system.hints.spin is not None else []) + ["label", "step"]
    return pd.DataFrame(columns=cols)


def cmd_continue(args):
    from ... import build
    from ...continuation.systems import _si_unit, continue_parameter
    from ...numerics import interrupt
    from ...core.names import SCHEMA_VERSION
    from ..common import jsonable, load_from_args

    from ...core.limits import MAX_STEPS, whole_number
    from ..outputs import TABLE_SUFFIXES, check_writable

    max_steps = whole_number(args.max_steps, "--max-steps", 1, MAX_STEPS)
    ds, ds_max, direction = _step_options(args)
    if args.out:
        check_writable(args.out, "--out", TABLE_SUFFIXES)
    if getattr(args, "fold_out", None):      # f.txt was accepted and, with no fold, nothing said
        check_writable(args.fold_out, "--fold-out", TABLE_SUFFIXES)
    case = load_from_args(args)
    system = build(case)
    to = _units(case, args.param, args.to)
    frm = _units(case, args.param, args.frm, "--from") if args.frm else None
    if args.param not in system.p_names:      # a case value the equilibrium does not depend on (an initial state)
        from ...core.errors import CaseError
        raise CaseError("--param", args.param, "a parameter of the equilibrium (known: " + ", ".join(system.p_names) + ")")
    # the trace changes the value without building again: its ends get the model's checks across parameters
    # (an aileron inboard end past the outboard one was traced, exit 0); the limits are monotone in one
    # parameter, so valid ends leave the trace between them valid
    from ...core.case import check_case

    check_case(case.with_overrides({args.param: args.to}, origin="--to"))
    if args.frm:
        check_case(case.with_overrides({args.param: args.frm}, origin="--from"))
    unit = _si_unit(system, args.param)
    p0 = frm if frm is not None else system.parameters().get(args.param)
    from ...core.limits import distinct

    if p0 is not None and not distinct(to, p0):   # a trace of no length was "reached p_max", exit 0
        from ...core.errors import CaseError
        raise CaseError("--to", args.to, f"an end value other than the start ({p0:.6g} {unit})")
    outputs = args.outputs or list(system.y_names)
    bad = [o for o in outputs if o not in system.y_names]
    if bad:
        from ...core.errors import CaseError
        raise CaseError("--outputs", bad[0], f"an output of model '{case.model}' (known: {', '.join(system.y_names)})")
    _outputs_once(outputs)
    if getattr(args, "fold_out", None) and not getattr(args, "fold_in", None):
        from ...core.errors import CaseError
        raise CaseError("--fold-out", args.fold_out, "--fold-in NAME=LO:HI: the fold curves to write")
    if getattr(args, "fold_in", None):
        from ...core.errors import CaseError
        from ...studies.sweep.grid import parse_range

        q, q_range = parse_range(args.fold_in, case.spec, where="--fold-in")
        if q == args.param:
            raise CaseError("--fold-in", args.fold_in, f"a second parameter, not {args.param} (--param)")
        if q not in system.p_names:       # one these options do not use was a KeyError traceback
            raise CaseError("--fold-in", args.fold_in, f"a parameter of the equilibrium with these options "
                            f"(known: {', '.join(system.p_names)})")
        from ...core.case import check_corners

        check_corners(case, {q: tuple(q_range)}, "--fold-in")      # the fold curve's range, at either end
    start = None
    if args.root is not None:
        from .sensitivity import _int

        args.root = _int(args.root, "--root", minimum=1)     # int() read "0_1" as 1 and quoted "1_0" as 10
        from ...continuation.systems import roots
        if frm is not None:
            system = system.with_parameters({args.param: frm})
            frm = None
        found = roots(system, progress=args.progress)
        if not 1 <= args.root <= len(found):
            from ...core.case import CaseError
            raise CaseError("--root", str(args.root), f"a root number from 1 to {len(found)} (samara roots lists them)")
        start = found[args.root - 1].x_vec
    from ...core.names import column as _column

    shown_unit = _user_unit(args.to, unit)[0]          # the unit the user typed: the figures show it
    meta = dict(case=case, display_units={_column(args.param, unit): shown_unit} if shown_unit != unit else None)
    try:
        branch, _ = continue_parameter(system, args.param, to, frm=frm, start=start, max_steps=max_steps,
                                       ds=ds, ds_max=ds_max, direction=direction, outputs=args.outputs,
                                       progress=args.progress)
    except NoEquilibriumError as exc:    # no equilibrium at the start: nothing to continue from
        print(f"samara: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:            # during the start solve: nothing traced yet
        kept = ""
        if args.out:
            _write(_empty_points(system, args.param, unit, outputs), args.out, **meta)
            kept = f"; {args.out} holds the (no) points traced"
        print(f"samara continue: interrupted while solving the start point, before the first point{kept}",
              file=sys.stderr)
        return 130
    pts = points_table(branch, args.param, unit, outputs)
    extra_json, extra_text = _more_branches(args, system, branch, unit)
    extra_text = _criterion_changes(pts, branch, args.param, unit) + extra_text
    if args.out:
        # a trace that stopped short says so in its file (an interrupted or incomplete one looked complete)
        stop = ("interrupted" if branch.stop_reason == "interrupted" or interrupt.interrupted() else
                f"incomplete: {branch.meta.get('incomplete_reason')}" if not branch.meta.get("complete", True) else
                f"complete: {branch.stop_reason}")
        write_columns(pts, args.out, _records, _frame, **meta,     # interrupts are deferred: whole or absent
                      header_lines=[f"samara continue {args.param} to {args.to}: {stop}"])
    if args.json:
        print(json.dumps(jsonable({"schema_version": SCHEMA_VERSION, "model": case.model, "case": case.name,
                                    "tolerance": branch.meta.get("tolerance"), "x_units": _x_units(case, system),
                                    "branches": [branch_json(branch, args.param, unit, pts, system.x_names)]
                                    + extra_json["branches"], "fold_curves": extra_json["fold_curves"]}),
                         indent=2))
    else:
        from ...core.names import column

        pcol = column(args.param, unit)
        show = [c for c in [pcol] + (args.outputs or [
            "sink_rate_m_s", "spin_rate_hz", "cone_angle_deg"] + list(case.spec.shown_outputs))
            + ["stable", "label"] if c in pts]
        npts = len(branch)
        every = max(1, npts // 25)
        shown, factor = _user_unit(args.to, unit)          # the parameter in the unit the user wrote
        head = list(show)
        scale = {pcol: factor} if shown != unit else {}
        if shown != unit:
            head[0] = f"{args.param} [{shown}]"
        rows = [[pts[c][k] * scale[c] if c in scale else pts[c][k] for c in show] for k in range(0, npts, every)]
        print(f"{case.model}: {case.name}, continuation in {args.param} to {args.to} "
              f"({npts} points; {branch.stop_reason})")
        print(table(head, rows))
        for sp in branch.special_points:
            print(f"{sp.kind} at {args.param} = {sp.p * factor:.10g} {shown}".rstrip()
                  + ("" if sp.located else " (not located)"))
        for line in extra_text:
            print(line)
        if args.out:
            print(f"points written to {args.out}")
    if branch.stop_reason == "interrupted" or interrupt.interrupted():
        kept = f"; the {len(branch)} points traced are in {args.out}" if args.out else ""
        print(f"samara continue: interrupted{kept}", file=sys.stderr)
        return 130
    if not branch.meta.get("complete", True):      # short of --to with no fold or bound: exit 3, say why
        kept = f"; the {len(branch)} points traced are in {args.out}" if args.out else ""
        print(f"samara continue: incomplete: {branch.meta['incomplete_reason']} (more --max-steps, or a larger "
              f"--ds-max if the corrector converged easily){kept}", file=sys.stderr)
        return 3
    return 0


def _criterion_changes(pts, branch, name, unit):
    """Lines for the spin-slope verdict changing between two points with no fold between them. The slope
    dQ/dOmega = 1/(J^-1)[Omega, Q] is, by Cramer's rule, +-det(J)/det(J_held); det(J) changes sign only at a
    fold or branch point, so a change elsewhere is det(J_held) changing sign: the slope passes through
    infinity where the held balances are singular (their own fold at fixed spin), and beyond it the
    quasi-static criterion reads the held problem's other sheet. That is the criterion's change, not one
    the (absent) dynamics shows."""
    import numpy as np

    from ...core.names import column

    col = "spin_torque_slope_n_m_s"
    if col not in pts or column(name, unit) not in pts:
        return []
    value = np.asarray(pts[column(name, unit)], float)            # special points are in these values too
    slope = np.asarray(pts[col], float)
    folds = [sp.p for sp in branch.special_points if sp.kind in ("fold", "branch_point")]   # det J changes sign
    lines = []
    for k in range(1, slope.size):
        a, b = slope[k - 1], slope[k]
        if not (np.isfinite(a) and np.isfinite(b)) or (a < 0) == (b < 0) or a == 0 or b == 0:
            continue
        lo, hi = sorted((value[k - 1], value[k]))
        if any(lo <= f <= hi for f in folds):
            continue
        u = f" {unit}" if unit else ""
        lines.append(f"the spin-stability verdict changes between {name} = {value[k - 1]:.6g} and "
                     f"{value[k]:.6g}{u} with no fold between (slope {a:.3g} -> {b:.3g}): the balances held by "
                     "the criterion are singular there, the slope passing through infinity; beyond, the "
                     "quasi-static criterion reads their other sheet (docs/studies.md, Stability)")
    return lines


def _step_options(args):
    """(ds, ds_max, direction) from --ds, --ds-max, --direction, each checked (bad: one line, exit 2)."""
    import math

    from ...core.errors import CaseError

    def length(text, flag):
        if text is None:
            return None
        from ...core.limits import plain_float

        v = plain_float(text)                    # "0.0_1" was read as 0.01
        if not (math.isfinite(v) and 1e-9 <= v <= 1.0):
            raise CaseError(flag, str(text), "a step length 1e-9 <= ds <= 1, in units of the way from the start "
                            "to --to (0.1: a tenth of it)")
        return v

    ds, ds_max = length(args.ds, "--ds"), length(args.ds_max, "--ds-max")
    if ds is not None and ds > (0.1 if ds_max is None else ds_max):
        raise CaseError("--ds", str(args.ds), f"a first step no longer than --ds-max "
                        f"({'0.1, its default' if ds_max is None else args.ds_max})")
    if ds_max is not None and ds is None and ds_max < 0.02:
        ds = ds_max                                     # the default first step would exceed it
    direction = None
    if args.direction is not None:
        words = {"up": 1, "+1": 1, "1": 1, "down": -1, "-1": -1}
        direction = words.get(str(args.direction).strip().lower())
        if direction is None:
            raise CaseError("--direction", str(args.direction), "up (the parameter increasing at the start) or "
                            "down (decreasing); +1 and -1 also work")
    return ds, ds_max, direction


def _user_unit(text, si_unit):
    """(unit, factor from SI) of the value the user wrote (``"0.45 g"`` -> ("g", 1000)): from the unit
    table pint wrote (``core/unit_table.json``, no pint import) when it has both units, else from pint;
    a rate in Hz, rpm or turns always through pint, which counts them as revolutions (docs/limits.md)."""
    from ...core import units as U

    try:
        _, written = U._split(str(text))
        if not written or not si_unit:
            return si_unit, 1.0
        turns = any(w in written for w in ("Hz", "hz", "rpm", "turn", "rev"))
        a, b = U._table().get(written), U._table().get(si_unit)
        if not turns and a is not None and b is not None and a["root"] == b["root"]:
            return a["abbrev"], b["factor"] / a["factor"]
        from ...core.units import Quantity, magnitude_in, parse_quantity

        q = parse_quantity(text)
        if q.unitless:
            return si_unit, 1.0
        return f"{q.units:~}", magnitude_in(Quantity(1.0, si_unit), q.units)   # Hz: revolutions
    except Exception:       # the value was read already; a unit pint cannot print is shown in SI
        return si_unit, 1.0


def _x_units(case, system):
    units = {u.name: u.unit for u in case.spec.unknowns}
    return {n: units.get(n, "") for n in system.x_names}


def cmd_roots(args):
    import numpy as np
    from ... import build
    from ..common import jsonable, load_from_args
    from ...continuation.systems import roots, spin_slope, stability_spec

    from ...core.limits import MAX_ROOTS, whole_number
    from ...core.names import SCHEMA_VERSION
    from ...solve import case_tolerance

    max_roots = whole_number(args.max, "--max", 1, MAX_ROOTS)
    case = load_from_args(args)
    system = build(case)
    bad = [n for n in args.outputs or [] if n not in system.y_names]
    if bad:
        from ...core.errors import CaseError
        raise CaseError("--outputs", bad[0], f"an output of model '{case.model}' (known: {', '.join(system.y_names)})")
    _outputs_once(args.outputs or [])
    found = roots(system, max_roots=max_roots, progress=args.progress)
    rows = []
    for k, s in enumerate(found):
        slope = spin_slope(system, s.x_vec) if stability_spec(system) else float("nan")
        # a model with dynamics: stability from the eigenvalues of the equilibrium, not the spin balance alone
        stable = s.stable if s.stable is not None else (bool(slope < 0) if np.isfinite(slope) else None)
        rows.append({"root": k + 1, "converged": bool(s.converged), "x": s.x, "outputs": s.outputs,
                     "residual_norm": s.residual_norm, "method": s.method, "spin_torque_slope_n_m_s": slope,
                     "stable": stable})
    search = getattr(found, "search", None)
    if args.json:
        doc = {"schema_version": SCHEMA_VERSION, "model": case.model, "case": case.name,
               "tolerance": case_tolerance(system), "x_units": _x_units(case, system), "roots": rows}
        if search is not None:
            doc["search"] = dict(search.summary(), statement=search.statement(_units_of(case)))
        print(json.dumps(jsonable(doc), indent=2))
    else:
        names = args.outputs or [n for n in ("sink_rate_m_s", "spin_rate_hz", "cone_angle_deg") if n in
                                 system.y_names] or list(case.spec.shown_outputs)
        print(f"{case.model}: {case.name}: {len(rows)} equilibria")
        print(table(["root"] + names + ["stable" if system.dynamics is not None else "spin stable", "method"],
                    [[r["root"]] + [r["outputs"][n] for n in names] +
                     ["" if r["stable"] is None else r["stable"], r["method"]] for r in rows]))
        if search is not None:
            print()
            print("completeness: " + search.statement(_units_of(case)))
        if case.reference:
            refs = [(label, ref) for label, ref in case.reference.items()]
            print()
            for label, ref in refs:
                keys = [k for k in ref.values if k in system.y_names]
                if not rows or not keys:
                    continue
                xs = [[r["outputs"][k] for k in keys] for r in rows]
                best = int(np.argmin([sum(((v - ref.values[k]) / (abs(ref.values[k]) or 1)) ** 2
                                          for v, k in zip(x, keys)) for x in xs]))
                print(f"reference {label}: " + ", ".join(f"{k} {ref.values[k]:g}" for k in keys) +
                      f"; nearest root {best + 1}: " + ", ".join(f"{k} {xs[best][n]:.4g}" for n, k in enumerate(keys)))
    if not rows:               # the reason on stderr too
        print("samara roots: no root converged from any start", file=sys.stderr)
        return 3
    return 0


def spin_range(text, flag="--range"):
    """``"LO:HI"`` spin rates -> (lo, hi) in rad/s. Units as everywhere ("1:300 rad/s",
    "10 rpm:3000 rpm"); a unit after HI only applies to both; bare numbers are refused;
    Hz (or 1/s) counts turns per second, as the outputs' ``spin_rate_hz`` do."""
    import math

    from ...core.errors import CaseError
    from ...core.units import UnitError, parse_quantity, ureg

    expect = 'LO:HI spin rates with units, e.g. "1:300 rad/s", "10 rpm:2000 rpm" or "0.2 Hz:50 Hz"'
    parts = [t.strip() for t in str(text).split(":")]
    if len(parts) != 2 or not all(parts):
        raise CaseError(flag, text, expect)
    lo_t, hi_t = parts
    hi_num, _, hi_unit = hi_t.partition(" ")
    lo_num, _, lo_unit = lo_t.partition(" ")
    if hi_unit.strip() and not lo_unit.strip():
        lo_t = f"{lo_num} {hi_unit.strip()}"
    out = []
    for t in (lo_t, hi_t):
        try:
            q = parse_quantity(t)
            root = ureg.get_root_units(q.units)[1]
            if q.unitless:                       # "1:300" read as rad/s or Hz is a 2 pi guess: refused
                raise CaseError(flag, text, f"{expect}; {t!r} has no unit")
            elif root == ureg.radian / ureg.second:                      # rad/s, rpm, deg/s, ...
                v = float(q.to("rad/s").magnitude)
            elif root == 1 / ureg.second:                                # Hz, 1/s: turns per second
                v = 2 * math.pi * float(q.to("1/s").magnitude)
            else:
                raise CaseError(flag, text, f"{expect}; {t!r} is not a rotation rate")
        except UnitError:
            raise CaseError(flag, text, expect) from None
        if not math.isfinite(v):
            raise CaseError(flag, text, expect)
        from ...core.case import MAX_MAGNITUDE, MIN_MAGNITUDE

        if v != 0 and not MIN_MAGNITUDE <= abs(v) <= MAX_MAGNITUDE:   # '1:1e30 Hz' was traced, then exit 3
            raise CaseError(flag, text, f"{expect}; {t!r}: of magnitude {MIN_MAGNITUDE:g} to {MAX_MAGNITUDE:g} "
                            "rad/s, as every number of a case")
        out.append(v)
    lo, hi = out
    if not 0 <= lo < hi:
        raise CaseError(flag, text, "0 <= LO < HI")
    return lo, hi


def cmd_spin(args):
    import numpy as np
    import pandas as pd
    from ... import build, solve
    from ...continuation.systems import spin_curve, spin_spec, spin_zeros
    from ..common import load_from_args

    from ..outputs import TABLE_SUFFIXES, check_writable

    lo, hi = spin_range(args.range)
    if args.out:
        check_writable(args.out, "--out", TABLE_SUFFIXES)
    if getattr(args, "fold_out", None):      # f.txt was accepted and, with no fold, nothing said
        check_writable(args.fold_out, "--fold-out", TABLE_SUFFIXES)
    case = load_from_args(args)
    system = build(case)
    if spin_spec(system) is None:
        from ...core.errors import CaseError
        raise CaseError(str(case.path or case.name), "model", f"a model that names its spin rate and torque "
                        f"balance ('{case.model}' does not)")
    progress = args.progress
    sol = solve(system, progress=progress)
    start = sol.x_vec if sol.converged else system.x0
    try:
        dn, up = spin_curve(system, lo, hi, start=start, progress=progress)
    except (RuntimeError, ValueError) as exc:
        print(f"samara: {exc}", file=sys.stderr)
        return 3
    df = pd.concat([dn.points.iloc[::-1], up.points.iloc[1:]], ignore_index=True)
    w = df["p"].to_numpy(float)
    table_df = pd.DataFrame({"spin_rate_rad_s": w, "spin_rate_hz": w / (2 * np.pi),
                             "torque_n_m": df["torque"].to_numpy(float), "label": df["label"].fillna("")})
    if args.out:
        _write(table_df, args.out, case=case)
    zeros, unrefined = spin_zeros(system, [dn, up])
    print(f"{case.model}: {case.name}: torque against spin rate over {lo:.6g}:{hi:.6g} rad/s "
          f"({len(table_df)} points)")
    print(table(["spin_rate_rad_s", "spin_rate_hz", "torque_n_m"],
                table_df[["spin_rate_rad_s", "spin_rate_hz", "torque_n_m"]].iloc[::max(1, len(table_df) // 30)]
                .itertuples(index=False, name=None)))
    print()
    iw = system.x_index(spin_spec(system)[0])
    if zeros:
        names = [n for n in ("sink_rate_m_s", "spin_rate_hz", "cone_angle_deg") if n in system.y_names]
        print("torque zeros, refined by Newton on the full system (the equilibria samara roots lists in this range):")
        print(table(["spin_rate_rad_s"] + names,
                    [[z.x_vec[iw]] + [z.outputs[n] for n in names] for z in zeros]))
    else:
        print("torque zeros: none in the traced range")
    for u in unrefined:
        print(f"a sign change near {u:.6g} rad/s is not an equilibrium (Newton on the full system did not converge "
              "from it: a pole of the torque, or a coarse bracket)")
    if args.out:
        print(f"\ncurve written to {args.out}")
    short = []
    for b, end, which in ((dn, lo, "LO"), (up, hi, "HI")):
        if not b.stop_reason.startswith("reached"):
            got = float(b.points["p"].iloc[-1])
            short.append(f"the curve did not reach {which} = {end:.6g} rad/s: it stopped at {got:.6g} rad/s "
                         f"({b.stop_reason})")
    if dn.stop_reason == "interrupted" or up.stop_reason == "interrupted":
        print("samara spin: interrupted" + (f"; the points traced are in {args.out}" if args.out else ""),
              file=sys.stderr)
        return 130
    if short:
        print("samara spin: " + "; ".join(short), file=sys.stderr)
        return 3
    return 0


def register(sub):
    from ..common import add_case_arguments

    p = sub.add_parser("continue", help="trace equilibria as one parameter moves; folds and branch points")
    add_case_arguments(p)
    p.add_argument("--param", required=True, help="case parameter name, as --set takes it")
    p.add_argument("--to", required=True, help="end value with its unit, e.g. '0.45 g'")
    p.add_argument("--from", dest="frm", help="start value (default: the case's)")
    p.add_argument("--root", metavar="K", help="start from the K-th equilibrium `samara roots` lists "
                   "(default: the ordinary solve)")
    p.add_argument("--outputs", nargs="+", help="outputs to record (default all)")
    p.add_argument("--max-steps", default="400", help="most continuation steps (default 400); a trace that "
                   "runs out of them short of --to, with no fold on the way, exits 3")
    p.add_argument("--ds", help="first step length, in units of the way from the start to --to (default 0.02)")
    p.add_argument("--ds-max", help="longest step, in the same units (default 0.1); the step adapts below it to "
                   "the corrector's convergence and the branch's curvature")
    p.add_argument("--direction", metavar="up|down", help="the way the parameter moves at the start (default: "
                   "toward --to); away from --to, the range extends as far on that side of the start")
    p.add_argument("--fold-in", metavar="NAME=LO:HI", help="follow every located fold in a second parameter over "
                   "LO:HI (with units), e.g. --fold-in \"pitch_angle=-20 deg:0 deg\": the fold curve and its cusps")
    p.add_argument("--fold-out", metavar="F.csv|F.parquet", help="the fold curves' points (with --fold-in)")
    p.add_argument("--switch", action="store_true", help="at every located branch point, trace the other branch "
                   "(both halves) over the same range")
    p.add_argument("--json", action="store_true", help="print the branch as JSON")
    p.add_argument("--out", help="points table (.parquet or .csv); written also when interrupted or incomplete")
    p.set_defaults(func=cmd_continue)

    p = sub.add_parser("roots", help="all distinct equilibria deflation finds for one case")
    add_case_arguments(p)
    p.add_argument("--max", default="8", help="most equilibria to look for (default 8)")
    p.add_argument("--outputs", nargs="+", metavar="NAME", help="outputs to show (default: sink rate, spin rate, "
                   "cone angle)")
    p.add_argument("--json", action="store_true", help="print the equilibria as JSON")
    p.set_defaults(func=cmd_roots)

    p = sub.add_parser("spin", help="torque against prescribed spin rate (zeros = autorotation equilibria)")
    add_case_arguments(p)
    p.add_argument("--range", required=True, metavar="LO:HI",
                   help='spin-rate range with units, e.g. "1:300 rad/s", "10 rpm:2000 rpm" or "0.2:50 Hz" '
                   "(Hz: turns per second); a unit is needed")
    p.add_argument("--out", metavar="F.csv|F.parquet", help="torque curve table (written also when the range is "
                   "not reached)")
    p.set_defaults(func=cmd_spin)
