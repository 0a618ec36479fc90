"""``samara sensitivity`` and ``samara uncertainty``.

sensitivity: the exact derivative of every output with respect to every case
parameter at the solution, ranked per output by |d ln y / d ln p|, with the
``assumed:`` values flagged, so the assumptions that drive each output stand
out.

uncertainty: the ``range:``/``sd:`` of assumed values (or ``--range`` /
``--sd`` here) propagated to the outputs, linearised and by Latin-hypercube
sampling, side by side.

``--root K`` / ``--near NAME=V,...`` (both commands): at one equilibrium of several, the K-th that
``samara roots`` lists or the one nearest the values; the samples are followed on its branch.

Exit codes: 0 done, 2 bad input (one line; a root number out of range), 3 the nominal solve did not
converge, no root was found, dr/dx is singular there, or fewer than two samples converged.
"""
from __future__ import annotations

import os

import json
import math
import sys
from pathlib import Path


from ...core.errors import CaseError
from ...core.limits import plain_float
from ..common import add_case_arguments
from ..tables import fmt, table, write_frame

EXIT_OK, EXIT_NOT_CONVERGED = 0, 3


def _int(value, flag, *, minimum, maximum=None):
    from ...core.limits import MAX_GRID_POINTS

    high = MAX_GRID_POINTS if maximum is None else maximum    # 1e20 samples: a NumPy traceback
    text = str(value).strip()
    # digits only: int() reads "1_0" as 10 and "１０" (fullwidth) as 10
    n = int(text) if text.isascii() and text.lstrip("+-").isdigit() and len(text) <= 20 else None
    if n is None or n < minimum or n > high:
        raise CaseError(flag, None, f"an integer from {minimum} to {high}, not {value!r}")
    return n


def _check_outputs(system, outputs, model):
    seen = set()
    for o in outputs or []:
        if o not in system.y_names:
            raise CaseError("--outputs", o, f"an output of model '{model}' (known: {', '.join(system.y_names)})")
        if o in seen:                       # it was listed twice in the table
            raise CaseError("--outputs", o, "each output once; this one is named twice")
        seen.add(o)
    return list(outputs) if outputs else None


def _short(text, n=70):
    text = " ".join(str(text).split())
    return text if len(text) <= n else text[: n - 3] + "..."


def _header(case, sol, chosen=None):
    print(f"{case.model}: {case.name}  ({case.title})")
    print(f"{'converged' if sol.converged else 'NOT CONVERGED'}: {sol.message} [{sol.method}]")
    if chosen is not None:
        print(_chosen_line(chosen, case))


def _chosen_line(chosen, case):
    sol = chosen.solution
    names = list(chosen.near or {}) + [n for n in (getattr(case.spec, "shown_outputs", None) or ())
                                       if n in sol.outputs and n not in (chosen.near or {})]
    vals = {n: (sol.outputs[n] if n in sol.outputs else sol.x[n]) for n in names} if names else dict(sol.x)
    shown = ", ".join(f"{k} {v:.6g}" for k, v in vals.items())
    how = "" if chosen.near is None else (" (the nearest to " + ", ".join(f"{k}={v:g}" for k, v in chosen.near.items())
                                          + f": relative distance {chosen.distance:.3g})")
    return f"root {chosen.root} of {len(chosen.roots)} (samara roots' order){how}: {shown}"


def parse_near(text):
    """``"alpha_deg=50, reduced_spin_rate=0.33"`` -> ``{name: value}`` (plain numbers, in the unit
    the name carries; SI for an unknown)."""
    out = {}
    for part in str(text).split(","):
        if not part.strip():
            continue
        name, eq, val = part.partition("=")
        v = plain_float(val)                 # not float(): "1_0" was 10
        if not eq or not name.strip() or not math.isfinite(v):
            raise CaseError("--near", str(text), "NAME=NUMBER pairs separated by commas, names of outputs or "
                            "unknowns in the unit the name carries, e.g. \"alpha_deg=50, reduced_spin_rate=0.33\"")
        if name.strip() in out:              # "sink_rate_m_s=1,sink_rate_m_s=2" kept the second silently
            raise CaseError("--near", str(text), f"each name once; {name.strip()} is given twice")
        out[name.strip()] = v
    if not out:
        raise CaseError("--near", str(text), "at least one NAME=NUMBER")
    return out


def _choose(args, system):
    """The root ``--root K`` or ``--near`` names (None without either); bad input as the flag's error."""
    if args.root is None and args.near is None:
        return None
    if args.root is not None and args.near is not None:
        raise CaseError("--root", str(args.root), "either --root or --near, not both")
    from ...studies.sensitivity import chosen_root

    root = None if args.root is None else _int(args.root, "--root", minimum=1)
    near = None if args.near is None else parse_near(args.near)
    try:
        return chosen_root(system, root=root, near=near, progress=args.progress)
    except CaseError as exc:
        if exc.key in ("root", "near"):
            raise CaseError(f"--{exc.key}", str(args.root if exc.key == "root" else args.near),
                            exc.expected) from None
        raise


def _failed_json(case, sol, message, key):
    from ..common import jsonable

    from ...core.names import SCHEMA_VERSION

    return jsonable({"schema_version": SCHEMA_VERSION, "model": case.model, "case": case.name, "title": case.title,
                      "path": str(case.path) if case.path else None, "converged": bool(sol.converged),
                      "message": message, "tolerance": sol.tolerance,
                      "worst_residuals": [{"name": n, "value": v, "scaled": s} for n, v, s in sol.worst],
                      key: []})


# ----------------------------------------------------------------------------
def cmd_sensitivity(args):
    from ... import build, solve
    from ..common import jsonable, load_from_args
    from ...studies.sensitivity import SingularJacobianError, sensitivity, top

    top_n = None if args.top is None else _int(args.top, "--top", minimum=1)
    if args.json and args.markdown:        # --json won, --markdown was ignored
        raise CaseError("--markdown", None, "a table for the terminal, not together with --json")
    case = load_from_args(args)
    system = build(case)
    outputs = _check_outputs(system, args.outputs, case.model)
    chosen = _choose(args, system)
    sol = solve(system, progress=args.progress) if chosen is None else chosen.solution
    if not sol.converged:
        if args.json:
            print(json.dumps(_failed_json(case, sol, sol.message, "sensitivities"), indent=2))
        print(f"samara: not converged, no sensitivities: {sol.message}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    try:
        tab = sensitivity(system, sol, outputs=outputs, rank_by="range" if args.by_range else "elasticity")
    except SingularJacobianError as exc:
        if args.json:
            print(json.dumps(_failed_json(case, sol, str(exc), "sensitivities"), indent=2))
        print(f"samara: {exc}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    if args.by_range and tab.empty:
        raise CaseError("--by-range", None, f"parameters with a 'range: [low, high]' in {case.where}; it gives none")
    if args.assumed:
        tab = tab[tab["assumed"]]
        if tab.empty:                        # an empty ranking, exit 0, as --by-range was before
            raise CaseError("--assumed", None, f"parameters marked 'assumed:' in {case.where}; it marks none")
    tab = top(tab, top_n)
    if args.json:
        from ...core.names import SCHEMA_VERSION
        doc = {"schema_version": SCHEMA_VERSION, "model": case.model, "case": case.name, "title": case.title,
               "path": str(case.path) if case.path else None, "options": dict(case.options),
               "converged": True, "message": sol.message, "tolerance": sol.tolerance,
               "root": None if chosen is None else chosen.describe(),
               "outputs": {o: sol.outputs[o] for o in (outputs or system.y_names)},
               "elasticity": "d ln(output) / d ln(parameter); null where the output or the parameter is 0 "
                             "(then rank by 'scaled' = derivative * parameter)",
               "sensitivities": tab.to_dict(orient="records")}
        print(json.dumps(jsonable(doc), indent=2))
        return EXIT_OK
    if args.markdown:
        rows = [[r.output, r.rank, f"`{r.parameter}`", "assumed" if r.assumed else r.kind, fmt(r.elasticity, 3),
                 fmt(r.derivative, 4), r.unit or "-"] for r in tab.itertuples()]
        print(table(["output", "rank", "parameter", "value is", "elasticity", "dy/dp (SI)", "p unit"], rows,
                    markdown=True, numeric=[False, True, False, False, True, True, False]))
        return EXIT_OK
    _header(case, sol, chosen)
    print("elasticity = d ln(output) / d ln(parameter) at the solution (exact, implicit function theorem); "
          "derivative in SI (output unit per parameter unit); * = assumed value; over range = the "
          "linearised change across the parameter's range: (hi - lo) * derivative")
    for out, grp in tab.groupby("output", sort=False):
        print()
        print(f"{out} = {fmt(sol.outputs[out])}")
        rows = [[r.rank, ("* " if r.assumed else "  ") + r.parameter, r.elasticity, r.scaled, r.derivative,
                 r.unit or "-", r.value, r.change_over_range, _short(f"{r.kind}: {r.provenance}")]
                for r in grp.itertuples()]
        print(table(["rank", "parameter", "elasticity", "dy/d ln p", "derivative", "unit", "value (SI)", "over range",
                     "provenance"], rows))
        if grp["elasticity"].isna().all():
            print("elasticity undefined (the output is zero to the accuracy of the solve); ranked by dy/d ln p")
        assumed = grp[grp["assumed"]]
        if len(assumed):
            a = assumed.iloc[0]
            print(f"largest assumed: {a.parameter} (rank {a['rank']}, elasticity {fmt(a.elasticity, 3)})")
    return EXIT_OK


# ----------------------------------------------------------------------------
SAMPLE_LOSS_LIMIT = 0.05     # more samples than this share lost (not converged) makes the run incomplete: exit 3


def cmd_uncertainty(args):
    from ... import build, solve
    from ..common import jsonable, load_from_args
    from ...studies.sensitivity import SingularJacobianError
    from ...studies.uncertainty import PERCENTILES, require_uncertain, uncertainty, with_uncertainty

    n = _int(args.samples, "--samples", minimum=0)
    seed = _int(args.seed, "--seed", minimum=0, maximum=2**32 - 1)
    workers = _int(args.workers, "--workers", minimum=1, maximum=max(64, 4 * (os.cpu_count() or 1)))
    if args.samples_table:
        from ..outputs import TABLE_SUFFIXES, check_writable

        if n == 0:      # a header with no rows was written, exit 0
            from ...core.errors import CaseError
            raise CaseError("--samples-table", args.samples_table, "samples to write: --samples 0 is the "
                            "linearised estimate alone")
        check_writable(args.samples_table, "--samples-table", TABLE_SUFFIXES)
    case = load_from_args(args)
    case = with_uncertainty(case, ranges=args.range or None, sds=args.sd or None, origin="--range", sd_origin="--sd")
    system = build(case)
    outputs = _check_outputs(system, args.outputs, case.model)
    require_uncertain(case, system)  # before the solve: missing ranges are bad input
    chosen = _choose(args, system)
    sol = solve(system, progress=args.progress) if chosen is None else chosen.solution
    if not sol.converged:
        if args.json:
            print(json.dumps(_failed_json(case, sol, sol.message, "outputs"), indent=2))
        print(f"samara: the nominal case did not converge, nothing propagated: {sol.message}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    try:
        res = uncertainty(case, samples=n, seed=seed, outputs=outputs, workers=workers, system=system, nominal=sol,
                          progress=args.progress, chosen=chosen)
    except KeyboardInterrupt:
        print("samara uncertainty: interrupted while solving the samples; nothing to keep but the nominal "
              "solution (the samples table is written only for a whole design)", file=sys.stderr)
        return 130
    except SingularJacobianError as exc:
        if args.json:
            print(json.dumps(_failed_json(case, sol, str(exc), "outputs"), indent=2))
        print(f"samara: {exc}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    if args.samples_table:
        from ..common import grid_units

        write_frame(res.samples, args.samples_table, case=case,
                    display_units=grid_units(case, (args.range or []) + (args.sd or [])))
    incomplete = n > 0 and res.n_converged < 2
    inside = n - res.n_outside
    lossy = n > 0 and inside > 0 and res.n_unconverged > SAMPLE_LOSS_LIMIT * inside
    code = 130 if res.interrupted else (EXIT_NOT_CONVERGED if (incomplete or lossy) else EXIT_OK)
    st = res.samples["stable"] if "stable" in res.samples else None
    n_stable = int((st == True).sum()) if st is not None else 0          # noqa: E712
    n_unstable = int((st == False).sum()) if st is not None else 0       # noqa: E712
    if res.interrupted:
        kept = f"; they are in {args.samples_table}" if args.samples_table else ""
        what = (f"the statistics below are of the {res.n_converged} samples solved before it" if res.n_converged >= 2
                else f"{res.n_converged} samples solved before it: no sampled statistics")
        print(f"samara uncertainty: interrupted: {what}{kept}", file=sys.stderr)
    pct = [f"p{q}" for q in PERCENTILES]
    if args.json:
        outs = []
        for row in res.table.itertuples(index=False):
            c = res.contributions[res.contributions["output"] == row.output]
            outs.append({
                "output": row.output, "nominal": row.nominal,
                "linearised": {k: getattr(row, f"linear_{k}") for k in ["mean", "sd"] + pct},
                "sampled": dict({k: getattr(row, f"sampled_{k}") for k in ["mean", "sd"] + pct}, n=row.n_converged),
                "contributions": c[["parameter", "rank", "share", "sd", "derivative",
                                    "change_over_range"]].to_dict(orient="records"),
            })
        from ...core.names import SCHEMA_VERSION
        doc = {"schema_version": SCHEMA_VERSION, "model": case.model, "case": case.name, "title": case.title,
               "path": str(case.path) if case.path else None, "options": dict(case.options),
               "converged": True, "interrupted": bool(res.interrupted), "message": sol.message,
               "tolerance": sol.tolerance,
               "root": None if chosen is None else chosen.describe(),
               "parameters": [q.describe() for q in res.parameters],
               "samples": {"requested": n, "converged": res.n_converged, "not_converged": res.n_unconverged,
                           "outside_bounds": res.n_outside, "impossible_bodies": res.n_impossible, "seed": seed, "design": "Latin hypercube",
                           "solver": res.backend, "branch": "A", "n_stable": n_stable, "n_unstable": n_unstable,
                           "complete": not (incomplete or lossy)},
               "outputs": outs}
        print(json.dumps(jsonable(doc), indent=2))
        _say_incomplete(res, n, inside, incomplete, lossy)       # exit 3 said on stderr with --json too
        return code
    _header(case, sol, chosen)
    print()
    from ..common import shown_unit, typed_units

    typed = typed_units(case, (args.range or []) + (args.sd or []))
    rows = []
    for q in res.parameters:           # in the unit the user typed (or the case file writes)
        u, f = shown_unit(case, q.name, typed)
        rows.append([q.name, q.distribution] + [None if v is None else v * f for v in (q.nominal, q.low, q.high, q.sd)]
                    + [u or "-", _short(f"{q.kind}: {q.provenance}", 50)])
    print("uncertain parameters:")
    print(table(["parameter", "distribution", "nominal", "low", "high", "sd", "unit", "provenance"], rows))
    print()
    if n:
        print(f"samples: {n} Latin hypercube (seed {seed}), {res.n_converged} converged, {res.n_unconverged} not "
              f"converged, {res.n_outside} outside the parameters' bounds"
              + (f" (of them {res.n_impossible} impossible bodies: values in bounds that no body has together)"
                 if res.n_impossible else "") + "; only converged samples enter the "
              f"statistics [{res.backend}, {res.seconds['sampled']:.1f} s]")
        whose = "the case's branch from its equilibrium" if chosen is None else f"the branch of root {chosen.root}"
        print(f"every sample reached on {whose} (a sample beyond a fold is not "
              f"converged); of the converged: {n_stable} stable, {n_unstable} unstable")
    else:
        print("samples: none (--samples 0): linearised estimate only")
    print("linearised: mean and sd from the exact sensitivities, percentiles of the linear model")
    print()
    head = ["output", "nominal"] + [f"lin. {k}" for k in ["mean", "sd"] + pct] + \
        ([f"smp. {k}" for k in ["mean", "sd"] + pct] if n else [])
    rows = []
    for row in res.table.itertuples(index=False):
        r = [row.output, row.nominal] + [getattr(row, f"linear_{k}") for k in ["mean", "sd"] + pct]
        if n:
            r += [getattr(row, f"sampled_{k}") for k in ["mean", "sd"] + pct]
        rows.append(r)
    print(table(head, rows))
    print()
    print("largest shares of the linearised variance (the change across each input's whole range):")
    for out in res.outputs:
        c = res.contributions[(res.contributions["output"] == out) & (res.contributions["share"] > 0)].head(5)
        shares = ", ".join(f"{r.parameter} {100 * r.share:.0f} % ({r.change_over_range:+.3g})"
                           for r in c.itertuples()) or "none (no dependence)"
        print(f"  {out}: {shares}")
    if args.samples_table:
        print(f"\nsamples written to {args.samples_table}")
    _say_incomplete(res, n, inside, incomplete, lossy)
    return code


def _say_incomplete(res, n, inside, incomplete, lossy):
    if res.interrupted:       # said above, once (a second line counted the samples never started as lost)
        return
    if incomplete:
        print(f"samara: only {res.n_converged} of {n} samples converged: no sampled statistics", file=sys.stderr)
    elif lossy:
        print(f"samara: {res.n_unconverged} of {inside} samples inside the bounds did not converge (more than "
              f"{100 * SAMPLE_LOSS_LIMIT:g} %): the sampled statistics leave them out (exit 3)", file=sys.stderr)


# ----------------------------------------------------------------------------
def register(sub):
    p = sub.add_parser("sensitivity", help="exact sensitivities of the outputs to every parameter, ranked")
    add_case_arguments(p)
    p.add_argument("--outputs", nargs="+", action="extend", metavar="NAME", help="outputs to report (default: all)")
    p.add_argument("--top", metavar="N", help="the N largest elasticities per output")
    p.add_argument("--assumed", action="store_true",
                   help="only the parameters the case marks assumed: (ranks stay those among all parameters)")
    p.add_argument("--json", action="store_true", help="print the table as JSON (a stable contract)")
    p.add_argument("--markdown", action="store_true", help="print one markdown table (for a README)")
    p.add_argument("--by-range", action="store_true",
                   help="rank by the change across each parameter's range: (hi - lo) * derivative (only parameters "
                        "the case gives a range:)")
    _root_arguments(p)
    p.set_defaults(func=cmd_sensitivity)

    p = sub.add_parser("uncertainty", help="propagate assumed ranges/sds to the outputs (linearised and sampled)")
    add_case_arguments(p)
    p.add_argument("--range", action="append", metavar="NAME=LO:HI",
                   help='a uniform range for a parameter, units as in --set, e.g. --range air_density="1.1:1.3 kg/m^3"')
    p.add_argument("--sd", action="append", metavar="NAME=SD",
                   help='a normal standard deviation for a parameter, e.g. --sd mass="0.01 g"')
    p.add_argument("--samples", default="100", metavar="N", help="Latin-hypercube samples (default 100; 0: linearised only)")
    p.add_argument("--seed", default="0", metavar="S", help="random seed of the design (default 0)")
    p.add_argument("--outputs", nargs="+", action="extend", metavar="NAME", help="outputs to report (default: all)")
    p.add_argument("--workers", default="1", metavar="N", help="processes for the samples (default 1)")
    p.add_argument("--samples-table", metavar="OUT.csv|OUT.parquet", help="write every sample with its outputs")
    p.add_argument("--json", action="store_true", help="print the result as JSON (a stable contract)")
    _root_arguments(p)
    p.set_defaults(func=cmd_uncertainty)


def _root_arguments(p):
    p.add_argument("--root", metavar="K", help="at the K-th equilibrium `samara roots` lists (1-based; a model with "
                   "several), its samples followed on its branch")
    p.add_argument("--near", metavar="NAME=V,...", help='at the root nearest these outputs or unknowns, e.g. '
                   '--near "alpha_deg=50, reduced_spin_rate=0.33" (the distance samara roots uses for a reference)')
