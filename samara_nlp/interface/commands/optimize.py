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
    p.add_argument("--multistart", metavar="N", default=None,
                   help="Latin-hypercube start designs over the box, N >= 1, reached on the start's branch first "
                   "(default: 12 per design parameter for a box of up to 4 parameters; above, none: the start "
                   "design alone)")
    p.add_argument("--any-branch", action="store_true",
                   help="accept an optimum on any equilibrium (default: only one connected to the start design's "
                   "equilibrium through equilibria without crossing a fold)")
    p.add_argument("--require-stable", action="store_true", help="accept only a stable optimum (the model's criterion)")
    p.add_argument("--fold-margin", metavar="F", default=None,
                   help="accept only an optimum at least F (a fraction of the box, 0 < F < 1) from the nearest fold "
                   "along every design parameter")
    p.add_argument("--seed", metavar="S", default="0", help="seed of the multistart samples (default 0)")
    p.add_argument("--formulation", choices=["full", "reduced", "auto"], default="auto",
                   help="full: one NLP in design and unknowns; reduced: IPOPT over the design with the equilibrium "
                   "solved at each evaluation; auto (default): full, then reduced if that fails the re-check")
    p.add_argument("--json", action="store_true", help="print the result as JSON (a stable contract)")
    p.add_argument("--out", metavar="F.json", help="also write the result's JSON to F.json")
    p.add_argument("--history", metavar="F.parquet",
                   help="write every IPOPT iterate of every run (run, formulation, iteration, objective, worst "
                   "relative constraint violation, the design in SI and each constraint's value) to F (.parquet/.csv)")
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
    # leaving the option out is the default global start; "--multistart 0" is a slip (no multistart is the
    # case's design alone: say --multistart 1 for one sample)
    multistart = _whole(args.multistart, "--multistart", 1) if args.multistart is not None else None
    fold_margin = None
    if args.fold_margin is not None:
        from ...core.limits import check_fold_margin, plain_float

        try:
            fold_margin = check_fold_margin(plain_float(args.fold_margin), "--fold-margin")   # "0.1_0" was 0.1
        except CaseError as exc:
            raise CaseError("--fold-margin", str(args.fold_margin), exc.expected) from None
    seed = _whole(args.seed, "--seed")
    from ..outputs import TABLE_SUFFIXES, check_writable

    if args.out:
        check_writable(args.out, "--out", (".json",))
    if args.history:
        check_writable(args.history, "--history", TABLE_SUFFIXES)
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
                   branch="any" if args.any_branch else "start", require_stable=args.require_stable,
                   fold_margin=fold_margin, progress=args.progress)
    code = 130 if res.interrupted else (0 if res.converged else 3)
    if res.interrupted:
        print(f"samara optimize: {res.message.split(':')[0]}; the best of those is reported", file=sys.stderr)
    elif code == 3:         # the reason on stderr too, as every command's (it was only in the table or the JSON)
        print(f"samara optimize: not converged: {res.message}", file=sys.stderr)
    written = []
    if args.history and res.history is not None:
        from ..outputs import write_table

        write_table(res.history, args.history, case=case, header_lines=res.history.attrs.get("notes", ()),
                    units=res.history.attrs.get("units"))
        written.append(f"{len(res.history)} iterates written to {args.history}")
    if args.out:
        from ..outputs import write_json

        write_json(args.out, res.to_dict())
        written.append(f"result written to {args.out}")
    if args.json:
        print(json.dumps(res.to_dict(), indent=2))
        return code
    for w in written:
        print(w)
    unit = output_unit(res.objective_name)
    print(f"{case.model}: {case.name}  {'minimise' if sense == 'min' else 'maximise'} {res.objective_name} "
          f"over {', '.join(box)}")
    print(f"{'converged' if res.converged else 'NOT CONVERGED'}: {res.message}")
    print()
    bounds = {e["name"]: e for e in res.sensitivities if e["kind"].startswith("design")}
    from ..common import shown_unit, typed_units

    typed = typed_units(case, args.design)
    rows = []
    for n, (lo, hi) in box.items():     # in the unit the user typed in --design
        act = [e["kind"].split()[1] for e in bounds.values() if e["name"].startswith(n + " ") and e["active"]]
        u, f = typed.get(n, (case.spec.parameter(n).unit, 1.0))
        rows.append([n, res.start_design[n] * f, res.design[n] * f, lo * f, hi * f, u or "-",
                     " ".join(f"at {a} bound" for a in act)])
    print(table(["design", "start", "optimum", "low", "high", "unit", "active"], rows))
    print()
    print(f"objective {res.objective_name}: {fmt(res.start_objective)} -> {fmt(res.objective)}"
          + (f" {unit}" if unit else ""))
    if res.best_sample is not None:
        print(f"best feasible start sample on the start's branch: {fmt(res.best_sample['objective'])}"
              + (f" {unit}" if unit else "") + f" ({res.best_sample['feasible']} of {res.best_sample['samples']} "
              "start designs feasible)")
    if res.on_start_branch is not None:
        print(f"on the start's branch: {'yes' if res.on_start_branch else 'NO'} ({res.branch_reason})")
    if res.stability is not None:
        from ...solve.stability import Stability

        st = res.stability
        print(Stability(st["criterion"] or "none", st["stable"], st["n_unstable"], st["value"]).text())
    if res.fold_distance is not None:
        near = res.fold_distance["nearest"]
        limited = [r for r in res.fold_distance["directions"] if r["distance"] is not None and
                   not r["note"].startswith("the branch ends")]
        if near is None and limited:
            r = min(limited, key=lambda r: r["fraction_of_box"])
            print(f"nearest fold: none found; along {r['parameter']} {r['direction']} the branch was followed "
                  f"{100 * r['fraction_of_box']:.3g} % of the box and no further (a lower bound)")
        elif near is None:
            print("nearest fold: none along any design parameter up to the box's edges")
        else:
            u = case.spec.parameter(near["parameter"]).unit or ""
            print(f"nearest fold: {near['parameter']} {near['direction']}{fmt(near['distance'])} {u} "
                  f"({100 * near['fraction_of_box']:.3g} % of the box)")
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
