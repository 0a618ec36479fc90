"""``samara show``: every number of a case, with its unit, SI value and provenance."""
from __future__ import annotations

import json

from ..common import EXIT_OK, add_case_arguments, jsonable, load_from_args
from ..tables import table


def run(args):
    from ...core.case import check_case

    case = load_from_args(args)
    check_case(case)            # the model's checks across parameters, as solve's build runs them
    rows = case.rows()          # not case.table(): pandas is a third of this command's time
    if args.json:
        from ...core.names import SCHEMA_VERSION
        print(json.dumps(jsonable({"schema_version": SCHEMA_VERSION, "model": case.model, "case": case.name,
                                    "options": case.options, "parameters": rows}), indent=2))
        return EXIT_OK
    print(f"{case.model}: {case.name}  ({case.title})")
    print("options: " + ", ".join(f"{k}={v}" for k, v in case.options.items()))
    print()
    cols = list(case.TABLE_COLUMNS)
    print(table(cols, [[r[c] for c in cols] for r in rows]))
    return EXIT_OK


def register(subparsers):
    p = subparsers.add_parser("show", help="show a case's parameters with units and provenance")
    add_case_arguments(p)
    p.add_argument("--json", action="store_true", help="print the parameters as JSON")
    p.set_defaults(func=run)
