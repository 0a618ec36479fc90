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

import hashlib
import json
import shutil
import sys
import time
from pathlib import Path

from ...core.spec import METHODS
from ..tables import table


def _cases(paths):
    files = []
    for p in paths:
        p = Path(p)
        files += sorted(p.rglob("*.yaml")) if p.is_dir() else [p]
    return files


class _Journal:
    """One JSON line per solved case, flushed as it comes."""

    def __init__(self, out, resume):
        self.dir = Path(out).with_name(Path(out).name + ".parts")
        self.path = self.dir / "cases.jsonl"
        self.done = {}
        if resume and self.path.exists():
            for line in self.path.read_text(encoding="utf-8").splitlines():
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:        # a line cut short by a kill
                    continue
                self.done[rec["key"]] = rec
        elif self.dir.exists():
            shutil.rmtree(self.dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.path, "a", encoding="utf-8")

    def add(self, rec):
        from ..cli import _jsonable

        self._fh.write(json.dumps(_jsonable(rec)) + "\n")
        self._fh.flush()

    def remove(self):
        self._fh.close()
        shutil.rmtree(self.dir, ignore_errors=True)


SCORE_REFERENCE = "measured"
AS_WRITTEN = "case files"


def _key(path, overrides, method, variant=None):
    digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    return (f"{Path(path).resolve()}|{digest}|{json.dumps(overrides or {}, sort_keys=True, default=str)}|{method}"
            + (f"|{variant}" if variant else ""))


def validate(paths, overrides=None, method=None, journal=None, score=False):
    """Rows: case, output, computed, and each reference label's value and deviation.
    With ``score``, also the variant rows and the score (see the module docstring)."""
    from ... import build, load_case, solve
    from ...core.case import CaseError

    rows, runs = [], []
    files = _cases(paths)
    if not files:
        raise CaseError(" ".join(map(str, paths)), None, "a case file or a directory holding case files")
    jobs = []
    for f in files:
        case = load_case(f, overrides=overrides, origin="--set")
        if not case.reference:
            continue
        jobs.append((f, case, None))
    if score:
        for f, case, _ in list(jobs):
            if case.score and SCORE_REFERENCE in case.reference:
                for label, over in case.spec.scores.items():
                    jobs.append((f, case.with_overrides(dict(over), origin=f"score variant '{label}'"), label))
    for f, case, variant in jobs:
        key = _key(f, overrides, method, variant)
        if journal is not None and key in journal.done:
            rows += journal.done[key]["rows"]
            runs.append(journal.done[key]["run"])
            continue
        n_rows = len(rows)
        t0 = time.perf_counter()
        system = build(case)
        sol = solve(system, method=method)
        runs.append({"case": case.name, "path": str(f), "converged": bool(sol.converged), "method": sol.method,
                     "iterations": sol.iterations, "residual_norm": sol.residual_norm,
                     "seconds": time.perf_counter() - t0, "message": sol.message, "variant": variant})
        names = []
        for ref in case.reference.values():
            names += [n for n in ref.values if n not in names]
        for name in names:
            row = {"case": case.name, "output": name, "converged": bool(sol.converged),
                   "computed": sol.outputs.get(name) if sol.converged else None, "variant": variant}
            for label, ref in case.reference.items():
                v = ref.values.get(name)
                row[label] = v
                c = row["computed"]
                row[f"dev_{label}_pct"] = (100 * (c - v) / v) if (v not in (None, 0) and c is not None) else None
            rows.append(row)
        if journal is not None:
            journal.add({"key": key, "run": runs[-1], "rows": rows[n_rows:]})
    return rows, runs


def score_table(rows, cases):
    """{column: {output: {mean_pct, worst_pct, worst_case, n}}} over the scored ``cases``: the case files as
    written, each variant, and each published column other than the measured one."""
    scored = [r for r in rows if r["case"] in cases and r.get(SCORE_REFERENCE) is not None]
    columns = {}

    def add(column, r, value):
        if value is None:
            return
        m = r[SCORE_REFERENCE]
        d = columns.setdefault(column, {}).setdefault(r["output"], [])
        d.append((abs(value - m) / abs(m), r["case"]))

    labels = []
    for r in scored:
        labels += [k for k in r if k not in ("case", "output", "converged", "computed", "variant", SCORE_REFERENCE)
                   and not k.startswith("dev_") and k not in labels]
    for r in scored:
        add(r["variant"] or AS_WRITTEN, r, r["computed"])
        if r["variant"] is None:
            for lab in labels:
                add(f"published: {lab}", r, r.get(lab))
    out = {}
    for col, outs in columns.items():
        out[col] = {}
        for o, vals in outs.items():
            errs = [e for e, _ in vals]
            worst = max(vals)
            out[col][o] = {"mean_pct": 100 * float(sum(errs) / len(errs)), "worst_pct": 100 * worst[0],
                           "worst_case": worst[1], "n": len(vals)}
    return {"reference": SCORE_REFERENCE, "cases": sorted(cases), "columns": out}


def cmd_validate(args):
    from ...core.case import parse_assignments
    from ..cli import InputError, _jsonable

    if args.resume and not args.out:
        raise InputError("--resume: needs --out FILE.json (the journal is kept beside it)")
    journal = _Journal(args.out, args.resume) if args.out else None
    try:
        rows, runs = validate(args.paths, parse_assignments(args.set), args.method, journal, score=args.score)
    except KeyboardInterrupt:
        kept = f"; the cases solved so far are in {journal.path}: rerun with --resume" if journal else ""
        print(f"samara validate: interrupted{kept}", file=sys.stderr)
        return 130
    doc = {"results": rows, "runs": runs}
    if args.score:
        scored = sorted({r["case"] for r in runs if r["variant"] is not None})
        doc["score"] = score_table(rows, scored)
    if journal is not None:
        out = Path(args.out)
        tmp = out.with_name(out.name + ".tmp")
        tmp.write_text(json.dumps(_jsonable(doc), indent=2))
        tmp.replace(out)
        journal.remove()
    if args.json:
        print(json.dumps(_jsonable(doc), indent=2))
    else:
        labels = []
        for r in rows:
            labels += [k for k in r if k not in ("case", "output", "converged", "computed", "variant") and
                       not k.startswith("dev_") and k not in labels]
        variants = any(r.get("variant") for r in rows)
        head = ["case"] + (["variant"] if variants else []) + ["output", "computed"] + labels + \
            [f"dev. {lab}" for lab in labels]
        body = []
        for r in rows:
            body.append([r["case"]] + ([r.get("variant") or AS_WRITTEN] if variants else [])
                        + [r["output"], r["computed"] if r["converged"] else "NOT CONVERGED"]
                        + [r.get(lab) for lab in labels]
                        + [("" if r.get(f"dev_{lab}_pct") is None else f"{r[f'dev_{lab}_pct']:+.1f} %")
                           for lab in labels])
        print(table(head, body, markdown=args.markdown))
        print()
        for run in runs:
            state = "converged" if run["converged"] else "NOT CONVERGED"
            print(f"{run['case']}{' [' + run['variant'] + ']' if run.get('variant') else ''}: {state} "
                  f"({run['method']}, {run['seconds']:.1f} s)"
                  + ("" if run["converged"] else f": {run['message'][:300]}"))
        if args.score:
            sc = doc["score"]
            print()
            print(f"score: |computed - {sc['reference']}| / {sc['reference']} over {len(sc['cases'])} cases "
                  f"({', '.join(sc['cases'])}); mean / worst [%] (cases counted)")
            outs = []
            for col in sc["columns"].values():
                outs += [o for o in col if o not in outs]
            sbody = []
            for col, d in sc["columns"].items():
                sbody.append([col] + [(f"{d[o]['mean_pct']:.1f} / {d[o]['worst_pct']:.1f} ({d[o]['n']})"
                                       if o in d else "") for o in outs])
            print(table(["column"] + outs, sbody, markdown=args.markdown))
    return 0 if all(r["converged"] for r in runs) else 3


def register(sub):
    p = sub.add_parser("validate", help="solve every case with published values and compare")
    p.add_argument("paths", nargs="+", help="case files or directories")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="override in every case")
    p.add_argument("--method", choices=METHODS, help="solver (default: each case's, else auto)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--markdown", action="store_true", help="a markdown table (for the README)")
    p.add_argument("--out", metavar="FILE.json", help="write the results; each case is journalled as it is solved")
    p.add_argument("--resume", action="store_true", help="with --out: reuse the cases already in its journal")
    p.add_argument("--score", action="store_true",
                   help="also solve the model's score variants and print the mean and worst relative deviation "
                        "from the measured values per column")
    p.set_defaults(func=cmd_validate)
