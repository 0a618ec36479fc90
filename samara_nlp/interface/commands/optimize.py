"""``samara optimize``: the best design subject to the equilibrium and constraints.

    samara optimize CASE --design "span=30 mm:45 mm" --design "mass=0.25 g:0.45 g"
        (--minimize OUTPUT | --maximize OUTPUT) [--constraint "spin_rate_hz>=12.38"]...
        [--multistart N] [--seed S] [--formulation full|reduced|auto] [--json] [--set NAME=VALUE]...

Exit 0 when the optimum converged (IPOPT succeeded and Newton re-solved the
equilibrium at the optimum design, constraints met), 3 when not (the JSON is
still printed), 2 on bad input.
"""
from __future__ import annotations

import json
import sys

from ...core.errors import CaseError
from ..common import add_case_arguments


def register(subparsers):
    p = subparsers.add_parser("optimize", help="optimise design parameters subject to the equilibrium",
                              description=__doc__.split("\n\n")[0].split(": ", 1)[1])
    add_case_arguments(p)
    p.add_argument("--design", action="append", metavar="NAME=LOW:HIGH",
                   help='a design parameter and its bounds with units, e.g. --design "span=30 mm:45 mm" (repeatable)')
    sense = p.add_mutually_exclusive_group()
    sense.add_argument("--minimize", metavar="OUTPUT", help="output (or expression) to minimise")
    sense.add_argument("--maximize", metavar="OUTPUT", help="output (or expression) to maximise")
    p.add_argument("--constraint", action="append", metavar="EXPR>=VALUE",
                   help='e.g. "spin_rate_hz>=12.38", "cone_angle_deg<=30", "mass/span^2 == 0.2585 kg/m^2" '
                   "(repeatable)")
    p.add_argument("--multistart", metavar="N",
                   help="N >= 1 Latin-hypercube start designs over the box, solved as equilibria first "
                   "(default: none, one start from the case)")
    p.add_argument("--seed", metavar="S", default="0", help="seed of the multistart samples (default 0)")
    p.add_argument("--formulation", choices=["full", "reduced", "auto"], default="auto",
                   help="full: one NLP in design and unknowns; reduced: IPOPT over the design with the equilibrium "
                   "solved at each evaluation; auto (default): full, then reduced if that fails the re-check")
    p.add_argument("--json", action="store_true", help="print the result as JSON (a stable contract)")
    p.set_defaults(func=run)


def _whole(text, flag, low=0):
    from ...core.limits import MAX_MULTISTART, whole_number

    return whole_number(str(text), flag, low, 2**32 - 1 if flag == "--seed" else MAX_MULTISTART)


def run(args) -> int:
    from ... import build
    from ...studies.optimize import Expression, _names, optimize, output_unit, parse_constraint, parse_design
    from ..common import load_from_args
    from ..tables import fmt, table

    if not args.design:
        raise CaseError("--design", None, "at least one NAME=LOW:HIGH (e.g. span=30 mm:45 mm)")
    if not (args.minimize or args.maximize):
        raise CaseError("--minimize", None, "an output to minimise (or --maximize OUTPUT)")
    # 0 start designs is no multistart: leaving the option out says so; "--multistart 0" is a slip
    multistart = _whole(args.multistart, "--multistart", 1) if args.multistart is not None else 0
    seed = _whole(args.seed, "--seed")
    case = load_from_args(args)
    box = {}
    for text in args.design:
        name, rng = parse_design(text, case.spec, where="--design")
        if name in box:
            raise CaseError("--design", text, f"one range per parameter ({name} is given twice)")
        box[name] = rng
    sense = "min" if args.minimize else "max"
    system = build(case)          # the graph is built once per structure: optimize reuses it
    Expression(args.minimize or args.maximize, _names(system, case), "--minimize" if args.minimize else "--maximize")
    constraints = [parse_constraint(c, system, case, where="--constraint") for c in args.constraint or []]
    res = optimize(case, box, objective=args.minimize or args.maximize, sense=sense,
                   constraints=constraints, multistart=multistart, seed=seed, formulation=args.formulation,
                   progress=args.progress)
    code = 130 if res.interrupted else (0 if res.converged else 3)
    if res.interrupted:
        print(f"samara optimize: {res.message.split(':')[0]}; the best of those is reported", file=sys.stderr)
    if args.json:
        print(json.dumps(res.to_dict(), indent=2))
        return code
    unit = output_unit(res.objective_name)
    print(f"{case.model}: {case.name}  {'minimise' if sense == 'min' else 'maximise'} {res.objective_name} "
          f"over {', '.join(box)}")
    print(f"{'converged' if res.converged else 'NOT CONVERGED'}: {res.message}")
    print()
    bounds = {e["name"]: e for e in res.sensitivities if e["kind"].startswith("design")}
    rows = []
    for n, (lo, hi) in box.items():
        act = [e["kind"].split()[1] for e in bounds.values() if e["name"].startswith(n + " ") and e["active"]]
        rows.append([n, res.start_design[n], res.design[n], lo, hi, case.spec.parameter(n).unit or "-",
                     " ".join(f"at {a} bound" for a in act)])
    print(table(["design", "start", "optimum", "low", "high", "unit (SI)", "active"], rows))
    print()
    print(f"objective {res.objective_name}: {fmt(res.start_objective)} -> {fmt(res.objective)}"
          + (f" {unit}" if unit else ""))
    print()
    rows = [[e["name"], e["value"], "yes" if e["active"] else "no", e["d_objective_d_bound"],
             e["units"] if e["d_objective_d_bound"] not in (None, 0.0) else ""] for e in res.sensitivities
            if e["kind"].endswith("constraint") or e["active"]]
    print(table(["constraint / bound", "value", "active", "d objective / d bound", "units"], rows))
    print()
    print(f"d objective / d bound: change of the optimum {res.objective_name} per unit increase of the bound, "
          "from the multipliers; positive means raising the bound raises the optimum, inactive bounds give 0.")
    print()
    print(table(["output at the optimum", "value"], [[k, v] for k, v in res.outputs.items()]))
    return code
