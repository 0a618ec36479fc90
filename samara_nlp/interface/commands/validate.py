"""``samara validate DIR``: every case with a ``reference:`` solved and
compared with its published values.

With ``--score``, the cases counted for scoring (``score:`` not false) that
have a ``measured`` reference are also solved with each model variant the
model declares (``ModelSpec.scores``: the seed's own formulation, the
converged mesh, ...), and for every column (the case files as written,
each variant, each other published column such as ``calculated``) the mean
and the worst ``|computed - measured| / measured`` of each measured output
are printed and written under ``score`` in the JSON. A case a variant does
not solve counts as missing in that column (its number of cases says so).

With ``--out FILE.json`` each case's result is appended to the journal
``FILE.json.parts/cases.jsonl`` as soon as it is solved. ``--resume``
reuses the results already there (the same file contents, overrides and
method). The journal is removed once FILE.json is written.
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from ...core.names import unit_of
from ...core.methods import METHODS
from ..tables import table


def _cases(paths):
    import os

    from ..common import InputError

    files, seen = [], {}
    for p in paths:
        p = Path(p)
        for f in (sorted(p.rglob("*.yaml")) if p.is_dir() else [p]):
            real = os.path.realpath(f)     # one case named twice (or by its folder too) was solved and listed twice
            if real in seen:
                raise InputError(f"{f}: each case once (it is given twice, as {seen[real]} and {f})")
            seen[real] = str(f)
            files.append(f)
    return files


class _Journal:
    """One JSON line per solved case (``FILE.json.parts/cases.jsonl``), flushed as it comes."""

    def __init__(self, out, resume):
        from ..outputs import Journal

        self._j = Journal(out, "cases.jsonl", resume,
                          valid=lambda r: isinstance(r.get("rows"), list) and isinstance(r.get("run"), dict))
        self.path, self.done = self._j.path, self._j.done

    def add(self, rec):
        from ..common import jsonable

        self._j.add(jsonable(rec))

    def remove(self):
        self._j.remove()

    def refused(self):
        self._j.refused()


SCORE_REFERENCE = "measured"
AS_WRITTEN = "case files"


def _key(path, overrides, method, variant=None):
    import hashlib

    digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    return (f"{Path(path).resolve()}|{digest}|{json.dumps(overrides or {}, sort_keys=True, default=str)}|{method}"
            + (f"|{variant}" if variant else ""))


def validate(paths, overrides=None, method=None, journal=None, progress=None, done=None, score=False):
    """Rows (one per case, variant, output and reference, :mod:`samara_nlp.core.names` rule 5) and runs.

    ``variant`` is empty for the case files as written; with ``score`` each
    scored case is solved again with each of its model's ``scores`` variants.

    ``done`` (a list) receives each case's (rows, run) as it is solved, so an
    interrupted validation keeps what it did. ``progress``: a callback
    ``(stage, done, total, note)`` counting cases, the running method in the note.
    """
    from ... import build, load_case, solve
    from ...core.case import CaseError
    from ...core.progress import nested, report

    rows, runs = [], []
    files = _cases(paths)
    if not files:
        raise CaseError(" ".join(map(str, paths)), None, "a case file or a directory holding case files")
    cases = [(f, load_case(f, overrides=overrides, origin="--set"), "") for f in files]
    cases = [(f, c, v) for f, c, v in cases if c.reference]
    if not cases:                  # an empty comparison, exit 0: nothing was validated
        raise CaseError(" ".join(map(str, paths)), None, "cases with published values to compare with (a "
                        "'reference:' section); " + ("it has none" if len(files) == 1 else
                                                    f"none of its {len(files)} cases has one"))
    if score:
        for f, case, _ in list(cases):
            if case.score and SCORE_REFERENCE in case.reference:
                for label, over in case.spec.scores.items():
                    cases.append((f, case.with_overrides(dict(over), origin=f"score variant '{label}'"), label))
    for k, (f, case, variant) in enumerate(cases):
        key = _key(f, overrides, method, variant)
        if journal is not None and key in journal.done:
            rows += journal.done[key]["rows"]
            runs.append(journal.done[key]["run"])
            if done is not None:
                done.append((journal.done[key]["rows"], journal.done[key]["run"]))
            continue
        label_ = case.name + (f" [{variant}]" if variant else "")
        report(progress, "validate", k, len(cases), label_)
        n_rows = len(rows)
        t0 = time.perf_counter()
        system = build(case)
        if method:
            from ...solve import check_method

            check_method(system, method, "--method")
        sol = solve(system, method=method, progress=nested(progress, "validate", k, len(cases), label_ + ":"))
        runs.append({"case": case.name, "path": str(f), "converged": bool(sol.converged), "method": sol.method,
                     "tolerance": sol.tolerance,
                     "iterations": sol.iterations, "residual_norm": sol.residual_norm,
                     "wall_time_s": time.perf_counter() - t0, "message": sol.message, "variant": variant})
        names = []
        for ref in case.reference.values():
            names += [n for n in ref.values if n not in names]
        for name in names:
            for label, ref in case.reference.items():
                v = ref.values.get(name)
                if v is None:
                    continue
                c = sol.outputs.get(name) if sol.converged else None
                rows.append({"case": case.name, "variant": variant, "output": name, "unit": unit_of(name) or "",
                             "converged": bool(sol.converged), "computed": c, "reference": label,
                             "reference_value": v,
                             "deviation_pct": (100 * (c - v) / v) if (v != 0 and c is not None) else None,
                             "source": ref.source, "note": ref.note})
        if journal is not None:
            journal.add({"key": key, "run": runs[-1], "rows": rows[n_rows:]})
        if done is not None:
            done.append((rows[n_rows:], runs[-1]))
    report(progress, "validate", len(cases), len(cases), "")
    return rows, runs


def score_table(rows, cases):
    """{column: {output: {mean_pct, worst_pct, worst_case, n}}} over the scored ``cases``: the case files as
    written, each variant, and each published column other than the measured one."""
    measured = {(r["case"], r["output"]): r["reference_value"] for r in rows
                if r["case"] in cases and r["reference"] == SCORE_REFERENCE and not r.get("variant")
                and r["reference_value"] is not None}
    columns = {}

    def add(column, r, value):
        m = measured.get((r["case"], r["output"]))
        if value is None or m is None:
            return
        columns.setdefault(column, {}).setdefault(r["output"], []).append((abs(value - m) / abs(m), r["case"]))

    for r in rows:
        if r["case"] not in cases:
            continue
        if r["reference"] == SCORE_REFERENCE:
            add(r.get("variant") or AS_WRITTEN, r, r["computed"])
        elif not r.get("variant"):
            add(f"published: {r['reference']}", r, r["reference_value"])
    out = {}
    for col, outs in columns.items():
        out[col] = {}
        for o, vals in outs.items():
            errs = [e for e, _ in vals]
            worst = max(vals)
            out[col][o] = {"mean_pct": 100 * float(sum(errs) / len(errs)), "worst_pct": 100 * worst[0],
                           "worst_case": worst[1], "n": len(vals)}
    return {"reference": SCORE_REFERENCE, "cases": sorted(cases), "columns": out}


def _print_score(sc, markdown):
    print()
    if not sc["cases"]:
        print(f"score: nothing to score (no case here has a '{sc['reference']}' reference and a model that "
              "declares score variants)")
        return
    print(f"score: |computed - {sc['reference']}| / {sc['reference']} over {len(sc['cases'])} cases "
          f"({', '.join(sc['cases'])}); mean / worst [%] (cases counted)")
    outs = []
    for col in sc["columns"].values():
        outs += [o for o in col if o not in outs]
    body = [[col] + [(f"{d[o]['mean_pct']:.1f} / {d[o]['worst_pct']:.1f} ({d[o]['n']})" if o in d else "")
                     for o in outs] for col, d in sc["columns"].items()]
    print(table(["column"] + outs, body, markdown=markdown))


def _document(rows, runs, complete, score=False):
    from ...core.names import SCHEMA_VERSION

    doc = {"schema_version": SCHEMA_VERSION, "complete": bool(complete), "results": rows, "runs": runs}
    if score:
        doc["score"] = score_table(rows, sorted({r["case"] for r in runs if r.get("variant")}))
    return doc


def _wide(rows):
    """The terminal table: one row per case and output, a column per reference label."""
    out, labels, index = [], [], {}
    for r in rows:
        if r["reference"] not in labels:
            labels.append(r["reference"])
        k = (r["case"], r.get("variant", ""), r["output"])
        if k not in index:
            case = r["case"] + (f" [{r['variant']}]" if r.get("variant") else "")
            index[k] = {"case": case, "output": r["output"], "converged": r["converged"],
                        "computed": r["computed"]}
            out.append(index[k])
        index[k][r["reference"]] = r["reference_value"]
        index[k][f"dev {r['reference']}"] = r["deviation_pct"]
    return out, labels


def _print_table(rows, runs, markdown):
    wide, labels = _wide(rows)
    head = ["case", "output", "computed"] + labels + [f"dev. {lab}" for lab in labels]
    body = []
    for r in wide:
        body.append([r["case"], r["output"], r["computed"] if r["converged"] else "NOT CONVERGED"]
                    + [r.get(lab) for lab in labels]
                    + [("" if r.get(f"dev {lab}") is None else f"{r[f'dev {lab}']:+.1f} %") for lab in labels])
    print(table(head, body, markdown=markdown))
    notes = {}
    for r in rows:
        if r.get("note"):
            notes.setdefault((r["case"], r["reference"]), r["note"])
    if notes:
        print()
        for (case, label), note in notes.items():
            print(f"{case}, {label}: {note}")
    print()
    for run in runs:
        state = "converged" if run["converged"] else "NOT CONVERGED"
        print(f"{run['case']}{' [' + run['variant'] + ']' if run.get('variant') else ''}: {state} "
              f"({run['method']}, {run['wall_time_s']:.1f} s)"
              + ("" if run["converged"] else f": {run['message'][:300]}"))


def _write_json(out, doc):
    from ..common import jsonable
    from ..outputs import write_json

    write_json(out, jsonable(doc))


def cmd_validate(args):
    from ...numerics import interrupt
    from ...core.case import parse_assignments
    from ...core.errors import CaseError
    from ..common import InputError, jsonable

    if args.resume and not args.out:
        raise InputError("--resume: needs --out FILE.json (the journal is kept beside it)")
    if args.json and args.markdown:        # --json won, --markdown was ignored
        raise InputError("--markdown: a table for the terminal, not together with --json")
    if args.out:
        from ..outputs import check_writable

        check_writable(args.out, "--out", (".json",))     # v.txt held JSON
    _cases(args.paths)                     # each case once, before a journal is begun
    journal = _Journal(args.out, args.resume) if args.out else None
    done = []
    try:
        rows, runs = validate(args.paths, parse_assignments(args.set), args.method, journal, progress=args.progress,
                              done=done, score=args.score)
        complete = not interrupt.interrupted()
    except (CaseError, InputError):        # a case refused after the journal was begun: v.json.parts was left
        if journal is not None:
            journal.refused()
        raise
    except KeyboardInterrupt:
        rows = [r for rs, _ in done for r in rs]
        runs = [run for _, run in done]
        complete = False
    if not complete:     # keep what was done: the cases solved so far, written and printed
        if journal is not None:
            _write_json(args.out, _document(rows, runs, False))
        if args.json:
            print(json.dumps(jsonable(_document(rows, runs, False)), indent=2))
        elif rows:
            _print_table(rows, runs, args.markdown)
        kept = (f"; the {len(runs)} cases solved so far are in {args.out} (complete: false) and its journal "
                f"{journal.path}: rerun with --resume for the rest") if journal else \
            f"; the {len(runs)} cases solved so far are printed above"
        print(f"samara validate: interrupted{kept}", file=sys.stderr)
        return 130
    doc = _document(rows, runs, True, args.score)
    if journal is not None:
        _write_json(args.out, doc)
        journal.remove()
    if args.json:
        print(json.dumps(jsonable(doc), indent=2))
    else:
        _print_table(rows, runs, args.markdown)
        if args.score:
            _print_score(doc["score"], args.markdown)
    bad = [r for r in runs if not r["converged"]]
    if bad:                  # the reason on stderr too (it was only in the table or the JSON)
        print(f"samara validate: {len(bad)} of {len(runs)} cases did not converge (first: "
              f"{bad[0].get('case', '?')}: {bad[0].get('message', 'not converged')})", file=sys.stderr)
        return 3
    return 0


def register(sub):
    p = sub.add_parser("validate", help="solve every case with published values and compare")
    p.add_argument("paths", nargs="+", help="case files or directories")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="override in every case")
    p.add_argument("--method", choices=METHODS, help="solver (default: each case's, else auto)")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")
    p.add_argument("--markdown", action="store_true", help="a markdown table (for the README)")
    p.add_argument("--out", metavar="FILE.json", help="write the results; each case is journalled as it is solved")
    p.add_argument("--resume", action="store_true", help="with --out: reuse the cases already in its journal")
    p.add_argument("--score", action="store_true",
                   help="also solve the model's score variants and print the mean and worst relative deviation "
                        "from the measured values per column")
    p.set_defaults(func=cmd_validate)
