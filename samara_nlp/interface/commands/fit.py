"""``samara fit``: model parameters fitted to measured drops (one IPOPT
problem with every point's equilibrium as constraints; intervals from the
exact Jacobian).

    samara fit CASE --data drops.parquet --free lift_slope_2d,pitch_angle [--outputs sink_rate_m_s,...] [--json]
"""
from __future__ import annotations

import json
import math
import sys

from ...core.errors import CaseError
from ..common import add_case_arguments


def register(subparsers):
    p = subparsers.add_parser("fit", help="fit model parameters to measured drops (least squares, IPOPT)",
                              description="Least-squares fit of a case's parameters to measured equilibrium outputs.")
    add_case_arguments(p)
    p.add_argument("--data", required=True, metavar="TABLE", help="measured drops (.parquet/.csv): output columns "
                   "(sink_rate_m_s, spin_rate_hz, ...; optional <name>_sd), condition columns (e.g. mass_g)")
    p.add_argument("--free", required=True, help="comma-separated parameters to fit, e.g. lift_slope_2d,pitch_angle")
    p.add_argument("--outputs", help="comma-separated outputs to fit (default: every measured model output)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    import samara_nlp

    from ..common import load_from_args
    from ...drops.io import read_table
    from ...studies.fit import fit

    free = [f.strip() for f in args.free.split(",") if f.strip()]
    if not free:
        raise CaseError("--free", args.free, "one or more parameter names separated by commas")
    if len(set(free)) < len(free):         # the parameter fitted twice: a singular covariance, exit 3
        raise CaseError("--free", args.free, "each parameter once")
    outputs = None
    if args.outputs is not None:           # "" fitted every output; a repeated one ran once, silently
        outputs = [o.strip() for o in args.outputs.split(",") if o.strip()]
        if not outputs:
            raise CaseError("--outputs", args.outputs, "one or more output names separated by commas (leave "
                            "--outputs out to fit every measured output)")
        twice = next((o for i, o in enumerate(outputs) if o in outputs[:i]), None)
        if twice is not None:
            raise CaseError("--outputs", args.outputs, f"each output once ({twice} is given twice)")
    case = load_from_args(args)
    system = samara_nlp.build(case)
    for f in free:
        if f not in system.p_names:
            raise CaseError("--free", f, f"a parameter of model {case.model} ({', '.join(system.p_names)})")
    df = read_table(args.data)
    r = fit(system, case, df, free, outputs=outputs, where=str(args.data))
    if args.json:
        from ...core.names import SCHEMA_VERSION
        d = {"schema_version": SCHEMA_VERSION, **r.as_dict()}
        d.update(model=case.model, case=case.name, data=str(args.data),
                 parameter_units={f: (case.spec.parameter(f).unit if case.spec.parameter(f) else "") for f in free})
        print(json.dumps(_clean(d), indent=2))
    else:
        from ..tables import table

        print(f"{case.model}: {case.name}  fitted to {args.data} ({r.message}, {r.iterations} IPOPT iterations)")
        rows = []
        for f in free:
            spec = case.spec.parameter(f)
            ci = r.ci[f]
            rows.append([f, r.parameters[f], r.sd[f], None if ci is None else ci[0], None if ci is None else ci[1],
                         spec.unit if spec is not None else ""])
        print(table(["parameter", "fitted", "sd", "95% low", "95% high", "unit (SI)"], rows))
        print(f"SSR {r.ssr:.4g} on {r.dof} degrees of freedom; covariance {r.covariance_kind}")
        if not r.misfit_test.get("done"):
            print(f"misfit test: none ({r.misfit_test.get('reason')})")
        if r.rate_outputs:
            print(f"fitted as rates (|measured| against |model|: the video's rotation sense is not the model's): "
                  f"{', '.join(r.rate_outputs)}")
        print()
        print(table(list(r.points.columns), r.points.itertuples(index=False, name=None)))
    if not r.converged:
        print(f"samara fit: not converged: {r.message}", file=sys.stderr)
        return 3
    if r.problems:
        for why in r.problems:
            print(f"samara fit: not a usable fit: {why}", file=sys.stderr)
        return 3
    return 0


def _clean(v):
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if hasattr(v, "item"):
        return _clean(v.item())
    return v
