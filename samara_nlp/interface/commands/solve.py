"""``samara solve``: a case's steady equilibrium, beside its published values."""
from __future__ import annotations

import json
import sys

from ...core.methods import METHODS
from ..common import (EXIT_NOT_CONVERGED, EXIT_OK, InputError, add_case_arguments, load_from_args,
                      outputs_table, solution_dict, stability_text)


def run(args):
    from ... import build, solve
    from ...core.limits import check_tolerance
    from ...solve import check_method
    from ..outputs import TABLE_SUFFIXES, check_writable, write_table

    tol = check_tolerance(args.tol, "--tol") if args.tol is not None else None
    case = load_from_args(args)
    system = build(case)
    if args.method:
        check_method(system, args.method, "--method")
    if args.table and system.profiles is None:
        raise InputError(f"--table: model '{case.model}' has no distributions to write")
    if args.nodes and "nodes" not in system.graph.tables:
        raise InputError(f"--nodes: model '{case.model}' has no mesh nodes to write")
    for flag, out in (("--table", args.table), ("--nodes", args.nodes)):
        if out:
            check_writable(out, flag, TABLE_SUFFIXES)      # t.txt was written as a CSV
    sol = solve(system, method=args.method, tol=tol, progress=args.progress)
    branch = _branch(args, case, system, sol, tol) if sol.converged else None
    notes = list(case.spec.notes(case, sol.outputs)) if sol.converged and case.spec.notes is not None else []
    written = []
    if sol.converged:                       # an unconverged point is never written as a solution
        if args.table:
            write_table(system.profile_table(sol.x_vec, sol.p_vec), args.table, case=case)
            written.append(f"distributions written to {args.table}")
        if args.nodes:
            df = system.table("nodes", sol.x_vec, sol.p_vec)
            for c in df.columns:
                if not c.endswith("_m"):           # node indices
                    df[c] = df[c].round().astype(int)
            write_table(df, args.nodes, case=case)
            written.append(f"node coordinates written to {args.nodes}")
    elif args.table or args.nodes:
        written.append("not converged: no distributions or node coordinates written")
    if args.json:
        out = solution_dict(case, system, sol)
        if branch is not None:
            out["branch"] = branch
        if notes:
            out["notes"] = notes
        print(json.dumps(out, indent=2))
    else:
        print(f"{case.model}: {case.name}  ({case.title})")
        print(f"{'converged' if sol.converged else 'NOT CONVERGED'}: {sol.message} [{sol.method}]")
        print()
        print(outputs_table(case, sol))
        if sol.converged:
            print("\n" + stability_text(sol))
            print(f"branch: {branch['message']}")
            for n in notes:
                print(f"note: {n}")
        if written:
            print("\n" + "\n".join(written))
    if not sol.converged:     # the reason on stderr too (it was only on stdout or in the JSON)
        why = sol.message if sol.message.startswith("not converged") else f"not converged: {sol.message}"
        print(f"samara solve: {why} [{sol.method}]; `samara roots` searches from more starts (deflation)",
              file=sys.stderr)
        return EXIT_NOT_CONVERGED
    return EXIT_OK


def _branch(args, case, system, sol, tol):
    """Which equilibrium ``sol`` is (docs/studies.md, "Which equilibrium a solve found"): with no parameter
    set on the command line, the case's own (branch A of sweeps and continuation); with ``--set`` values of
    parameters or of options that choose only the start, the case's branch followed from the file's values
    to them, or another root, said so (a fallback such as the global homotopy, or another start, may land
    on a root far from the case's)."""
    from ... import build, solve
    from ...core.case import load_case, parse_assignments
    from ...solve.chain import case_tolerance
    from ...solve.follow import branch_identity

    overrides = parse_assignments(getattr(args, "set", None), where="--set")
    changed = [k for k in overrides if (case.spec.parameter(k) is not None and not case.spec.parameter(k).structural)
               or k in case.spec.start_options]
    if not changed:
        return {"label": "A", "message": "the case's own equilibrium (branch A of its sweeps and continuation)"}
    kept = {k: v for k, v in overrides.items() if k not in changed}
    base_system = build(load_case(args.case, overrides=kept, origin="--set", refuse_unused=True))
    base = solve(base_system, method=args.method, tol=tol)
    return branch_identity(system, sol, base, tol=tol if tol is not None else case_tolerance(system),
                           changed=changed)


def register(subparsers):
    p = subparsers.add_parser("solve", help="solve a case's steady equilibrium")
    add_case_arguments(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON (a stable contract)")
    p.add_argument("--table", metavar="OUT.csv", help="write the spanwise/per-strip distributions")
    p.add_argument("--nodes", metavar="OUT.csv", help="write the mesh node coordinates (models with a mesh)")
    p.add_argument("--method", choices=METHODS, help="solver (default: the case's, else auto)")
    p.add_argument("--tol", help="tolerance on the scaled residual (default: the case's numerics.tolerance, else 1e-10)")
    p.set_defaults(func=run)
