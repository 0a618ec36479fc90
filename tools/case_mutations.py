"""Generated hostile inputs: every shipped case, every leaf key, mutated by category.

Walks the YAML tree of each case (``cases/*/*.yaml``; the tests have no case
files of their own, they write the shipped ones with substitutions) and, for
every leaf and every mapping, makes mutations by category:

- ``type``: a string for a number, a number for a string, a list, a map, a bool, null;
- ``nonfinite``: .nan, .inf, -.inf (bare, and as ``"nan g"`` where the value has a unit);
- ``sign-size``: 0, -0, the negative, 1e308, 1e-320, a huge integer;
- ``units``: the unit left out, a unit of another dimension, an angle unit on a quantity without one,
  a misspelt unit;
- ``range``: reversed, excluding the value, one or three items, a map or a text, a range beside ``source:``;
- ``provenance``: ``assumed:`` without ``range:``, both ``source:`` and ``assumed:``, an empty source;
- ``deleted``: each key of each mapping removed;
- ``unknown-key``: a sibling key that no reader knows;
- ``option``: an option value not in its allowed set;
- ``set``: each parameter given on the command line (``--set NAME=VALUE``) with the value mutations above
  (there a value outside the case's range is legal: a study's override; the declared bounds still hold).

Each mutation knows whether its value is legal (the judge below: a value within the parameter's declared
bounds and its range, a key that may be left out) and which key a refusal must name. It is loaded
in process through the CLI's own ``main(["show", FILE])`` (the function every command uses to read a case)
and classified:

- ``ok``: exit 2 with one stderr line naming the file and the key, for an illegal mutation; exit 0 (or 3)
  for a legal one;
- ``refused-legal``: exit 2 for a legal mutation (listed for review);
- ``fail``: a traceback, another exit code, several lines, a refusal that does not name the key or the file,
  exit 0 for an illegal value (a silent misread), or more than ``--timeout`` seconds (a hang).

``--cli N`` runs ``samara show`` as a subprocess on N mutations per (model, category) to confirm exit code and
the one line; ``--solve N`` runs ``samara solve`` in process on N accepted mutations per cheap case (seed001,
samara_controls, spinning_airplane, the decelerator at its 10 x 5 mesh), where a legal value must end in exit
0 or 3.

    python tools/case_mutations.py                          # every case, every mutation, in process
    python tools/case_mutations.py --cases seed001/acer_palmatum_printed --show fail
    python tools/case_mutations.py --cli 1 --solve 3 --json out.json
    python tools/case_mutations.py --root ../main            # another checkout's samara_nlp, these cases
"""
from __future__ import annotations

import argparse
import contextlib
import copy
import io
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import yaml  # noqa: E402

LEAF_KEYS = ("value", "source", "assumed", "range", "sd", "note")
BOGUS = "bogus_key"
CHEAP = ("seed001", "samara_controls", "spinning_airplane", "decelerator/test6.yaml")   # 10 x 5 meshes
CATEGORIES = ("type", "nonfinite", "sign-size", "units", "range", "provenance", "deleted", "unknown-key", "option",
              "set")


@dataclass
class Mutation:
    case: str                  # cases/<model>/<name>.yaml, relative to the checkout
    path: tuple                # where in the document
    category: str
    label: str                 # what was done
    doc: object                # the mutated document
    legal: bool                # True: the mutated case is a legal input (exit 0 or 3 expected)
    why: str                   # why legal, or what a refusal must say
    key: str                   # the dotted key a refusal must name
    outcome: dict = field(default_factory=dict)
    extra: tuple = ()          # more arguments (``--set NAME=VALUE``): the case itself is unmutated
    origin: str = ""           # what a refusal names instead of the file (``--set``)

    @property
    def where(self) -> str:
        return ".".join(str(p) for p in self.path) or "(document)"


# ------------------------------------------------------------------ the case's declarations
def _spec(model):
    from samara_nlp.models import get_model
    try:
        return get_model(model)
    except KeyError:
        return None


def _split_number(text):
    """'0.35 g' -> (0.35, 'g'); '1.125' -> (1.125, ''); None when the text is not number-first."""
    s = str(text).strip()
    head, _, unit = s.partition(" ")
    try:
        return float(head), unit.strip()
    except ValueError:
        return None


def _in_bounds(ps, si):
    if ps is None:
        return True
    if ps.min is not None and (si < ps.min or (si == ps.min and not ps.min_inclusive)):
        return False
    if ps.max is not None and (si > ps.max or (si == ps.max and not ps.max_inclusive)):
        return False
    if ps.integer and si != round(si):
        return False
    return True


def _si(number, unit, ps_unit):
    """number with unit -> SI (through the project's own converter: the factor is not under test here)."""
    from samara_nlp.core.units import to_si
    return to_si(f"{number!r} {unit}".strip() if unit else number, ps_unit)[0]


# ------------------------------------------------------------------ walking the tree
def _entries(block, prefix=()):
    """Parameter or guess entries of a (nested) block: (path in block, dotted name, entry)."""
    if not isinstance(block, dict):
        return
    for k, v in block.items():
        if isinstance(v, dict) and "value" in v:
            yield prefix + (k,), ".".join(map(str, prefix + (k,))), v
        elif isinstance(v, dict):
            yield from _entries(v, prefix + (k,))


def _get(doc, path):
    node = doc
    for p in path:
        node = node[p]
    return node


def _set(doc, path, value):
    new = copy.deepcopy(doc)
    _get(new, path[:-1])[path[-1]] = value
    return new


def _delete(doc, path):
    new = copy.deepcopy(doc)
    del _get(new, path[:-1])[path[-1]]
    return new


def _mappings(node, path=()):
    """Every mapping of the document with its path (for deletions and unknown keys)."""
    if isinstance(node, dict):
        yield path, node
        for k, v in node.items():
            yield from _mappings(v, path + (k,))


def _leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _leaves(v, path + (i,))
    else:
        yield path, node


# ------------------------------------------------------------------ the judge
class Judge:
    """What a leaf at a path is, whether a replacement is legal there, and which key a refusal names."""

    def __init__(self, doc, spec):
        self.doc, self.spec = doc, spec
        self.entry_of = {}          # path of an entry -> (section, dotted name, ParamSpec)
        for section in ("parameters", "initial_guess"):
            for sub, name, _ in _entries(doc.get(section) or {}):
                self.entry_of[(section,) + sub] = (section, name, self._param(section, name))

    def _param(self, section, name):
        if self.spec is None:
            return None
        if section == "parameters":
            return self.spec.parameter(name)
        from samara_nlp.core.spec import ParamSpec
        us = self.spec.unknown(name)
        return None if us is None else ParamSpec(us.name, us.unit, us.description)

    def entry(self, path):
        """(entry path, section, name, ParamSpec, the rest of the path) when path is inside an entry."""
        for n in range(len(path), 0, -1):
            if path[:n] in self.entry_of:
                section, name, ps = self.entry_of[path[:n]]
                return path[:n], section, name, ps, path[n:]
        return None

    def key(self, path):
        """The dotted key a refusal of a mutation at ``path`` must name."""
        e = self.entry(path)
        if e:
            return f"{e[1]}.{e[2]}"
        keys = [str(p) for p in path if not isinstance(p, int)]
        if keys and keys[0] == "numerics":
            keys = keys[:2]
        return ".".join(keys)

    def kind(self, path):
        e = self.entry(path)
        if e:
            rest = e[4]
            if not rest:
                return "entry"
            return {"value": "value", "range": "range_item" if len(rest) > 1 else "range", "sd": "sd",
                    "source": "text", "assumed": "text", "note": "text"}.get(rest[0], "unknown")
        top = path[0] if path else None
        if top in ("title", "description"):
            return "text"
        if top == "model":
            return "model"
        if top == "score":
            return "bool"
        if top == "options" and len(path) == 2:
            return "option"
        if top == "numerics" and len(path) >= 2:
            if path[1] == "tolerance" and len(path) > 2 and path[2] != "value":
                return "text" if path[2] in ("source", "assumed", "note") else "unknown"
            return f"numerics.{path[1]}"
        if top == "reference" and len(path) >= 3:
            if path[2] == "values" and len(path) == 4:
                return "refvalue"
            if path[2] in ("source", "note"):
                return "text"
        return "unknown"

    # legality of a replacement value at a leaf
    def legal_value(self, path, new):
        """(legal, why) for ``new`` written at ``path``."""
        kind = self.kind(path)
        if kind in ("value", "range_item"):
            epath, section, name, ps, rest = self.entry(path)
            if ps is None:
                return False, "not a parameter of the model"
            entry = _get(self.doc, epath)
            if isinstance(new, bool) or new is None or isinstance(new, (list, dict)):
                return False, "not a number with a unit"
            try:
                si = self._read(new, ps)
            except Exception as exc:      # the project's converter refuses it: illegal by the value grammar
                return False, f"not a value of {ps.unit or 'no unit'} ({exc})"
            if si is None:
                return False, "not a value"
            if si != 0 and not 1e-30 <= abs(si) <= 1e30:
                return False, "magnitude outside 1e-30 ... 1e30 (docs/limits.md)"
            if not _in_bounds(ps, si):
                return False, "outside the parameter's declared bounds"
            if kind == "value":
                rng = entry.get("range")
                if isinstance(rng, list) and len(rng) == 2:
                    lo, hi = (self._read(r, ps) for r in rng)
                    if not lo <= si <= hi:
                        return False, "outside the entry's range"
                return True, f"within {ps.expectation()}" + (" and the entry's range" if "range" in entry else "")
            # a range end: the range must still hold the value and be increasing
            rng = list(entry["range"])
            rng[rest[1]] = new
            lo, hi = (self._read(r, ps) for r in rng)
            v = self._read(entry["value"], ps)
            if not lo < hi:
                return False, "a range that is not low < high"
            if not lo <= v <= hi:
                return False, "a range that excludes the value"
            return True, "the range still holds the value, within the declared bounds"
        if kind == "sd":
            return False, "(sd mutations are judged by category)"
        if kind == "refvalue":
            if isinstance(new, bool) or not isinstance(new, (int, float)):
                return False, "a number"
            if abs(new) > 1e30 or not math.isfinite(new) or not (new == 0 or 1e-30 <= abs(new)):
                return False, "a finite number of magnitude 1e-30 ... 1e30"
            return True, "a finite reference number (outputs may be signed)"
        if kind == "numerics.max_iterations":
            v = new.get("value") if isinstance(new, dict) else new
            ok = isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 10_000
            return ok, "1 ... 10 000 iterations" if ok else "a whole number 1 ... 10 000"
        if kind == "numerics.tolerance":
            v = new.get("value") if isinstance(new, dict) else new
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and 1e-15 <= v <= 1e-3
            return ok, "1e-15 <= tol <= 1e-3" if ok else "a tolerance 1e-15 ... 1e-3"
        return False, "a value of its declared kind"

    def _read(self, raw, ps):
        from samara_nlp.core.units import to_si
        if isinstance(raw, bool) or raw is None or isinstance(raw, (list, dict)):
            raise ValueError("not a value")
        return to_si(raw, ps.unit)[0]


# ------------------------------------------------------------------ mutations
WRONG_UNIT = {"kg": "m/s", "m": "kg", "rad": "kg", "m/s": "kg", "rad/s": "kg", "kg*m^2": "m", "kg/m^3": "m",
              "m/s^2": "kg", "N/m": "kg", "Pa": "kg", "s": "kg", "kg/m^2": "m", "1/rad": "kg", "N": "kg"}


def _number_forms(raw, ps):
    """(number, unit text) of an entry's value, for the numeric mutations."""
    if isinstance(raw, bool):
        return None
    if isinstance(raw, (int, float)):
        return float(raw), ""
    if isinstance(raw, str):
        return _split_number(raw)
    return None


def mutate_case(rel, doc):
    """Every mutation of one case document."""
    spec = _spec(doc.get("model")) if isinstance(doc, dict) else None
    judge = Judge(doc, spec)
    out = []

    def add(path, category, label, new_doc, legal, why, key=None):
        out.append(Mutation(rel, path, category, label, new_doc, legal, why, key or judge.key(path)))

    def at(path, category, label, new):
        legal, why = judge.legal_value(path, new)
        add(path, category, label, _set(doc, path, new), legal, why)

    for path, leaf in list(_leaves(doc)):
        kind = judge.kind(path)
        # ---- type
        if isinstance(leaf, str):
            at(path, "type", "a number for a string", 5)
        else:
            at(path, "type", "a string for a number", "abc")
        at(path, "type", "a list", [1, 2])
        at(path, "type", "a map", {"a": 1})
        if kind != "bool":
            at(path, "type", "a bool", True)
        if kind == "bool":
            add(path, "type", "the other bool", _set(doc, path, not leaf), True, "true or false")
        if kind in ("text",) and path[0] in ("title", "description"):
            add(path, "type", "null", _set(doc, path, None), True, "an optional text left empty (null = absent)")
        elif kind == "text" and path[-1] == "note":
            add(path, "type", "null", _set(doc, path, None), False, "a note is a text")
        else:
            at(path, "type", "null", None)
        # ---- numbers: non-finite, sign and size, units
        e = judge.entry(path)
        ps = e[3] if e else None
        if kind in ("value", "range_item", "sd"):
            forms = _number_forms(leaf, ps)
            if forms is None:
                continue
            num, unit = forms
            u = f" {unit}" if unit else ""

            def w(x):
                return f"{x}{u}" if unit else x
            for x in (math.nan, math.inf, -math.inf):
                if unit:
                    add(path, "nonfinite", f"{x} {unit}", _set(doc, path, f"{x}{u}"), False, "a finite number")
                add(path, "nonfinite", repr(x), _set(doc, path, x), False, "a finite number")
            if kind == "sd":
                # an sd: positive, finite, of a sane magnitude, with the parameter's unit
                for label, x in (("0", 0), ("negative", -abs(num) or -1.0), ("1e308", 1e308), ("1e-320", 1e-320)):
                    add(path, "sign-size", label, _set(doc, path, w(x)), False, "a positive sd of magnitude 1e-30 ... 1e30")
                add(path, "sign-size", "huge integer", _set(doc, path, w(10 ** 40)), False, "magnitude <= 1e30")
                if ps is not None and ps.unit:
                    add(path, "units", "unit left out", _set(doc, path, num), False, "a unit")
                    add(path, "units", "wrong dimension", _set(doc, path, f"{num} {WRONG_UNIT.get(ps.unit, 'kg')}"),
                        False, "the parameter's dimension")
                continue
            for label, new in (("0", w(0)), ("-0", f"-0{u}" if unit else -0.0), ("negative", w(-num if num else -1.0)),
                               ("1e308", w(1e308)), ("1e-320", w(1e-320))):
                at(path, "sign-size", label, new)
            at(path, "sign-size", "huge integer", w(10 ** 40) if unit else 10 ** 400)
            if ps is not None:
                if ps.unit and num != 0:
                    at(path, "units", "unit left out", num)
                at(path, "units", "wrong dimension", f"{num} {WRONG_UNIT.get(ps.unit, 'kg')}")
                if "rad" not in (ps.unit or ""):
                    at(path, "units", "an angle unit on a quantity without one", f"{num} {unit + '*rad' if unit else 'deg'}")
                at(path, "units", "a misspelt unit", f"{num} {(unit or 'deg') + 'zz'}")
        elif kind in ("refvalue", "numerics.tolerance", "numerics.max_iterations") and \
                isinstance(leaf, (int, float)) and not isinstance(leaf, bool):
            for x in (math.nan, math.inf, -math.inf):
                add(path, "nonfinite", repr(x), _set(doc, path, x), False, "a finite number")
            for label, x in (("0", 0), ("-0", -0.0), ("negative", -leaf if leaf else -1.0), ("1e308", 1e308),
                             ("1e-320", 1e-320), ("huge integer", 10 ** 400)):
                at(path, "sign-size", label, x)
            at(path, "units", "a unit on a bare number", f"{leaf} m")
        elif kind == "option" and spec is not None:
            add(path, "option", "not in the allowed set", _set(doc, path, "not_a_choice"), False,
                "one of the option's choices")
            add(path, "option", "upper case", _set(doc, path, str(leaf).upper()), False, "one of the choices as written")
        elif kind == "model":
            add(path, "option", "not a model", _set(doc, path, "no_such_model"), False, "a registered model")

    # ---- ranges and provenance, per entry
    for epath, (section, name, ps) in judge.entry_of.items():
        entry = _get(doc, epath)
        key = f"{section}.{name}"
        forms = _number_forms(entry.get("value"), ps)
        if "range" in entry and isinstance(entry["range"], list) and len(entry["range"]) == 2:
            lo, hi = entry["range"]
            add(epath + ("range",), "range", "reversed", _set(doc, epath + ("range",), [hi, lo]), False, "low < high", key)
            if forms and forms[0] != 0:
                num, unit = forms
                u = f" {unit}" if unit else ""
                far = [f"{abs(num) * 10}{u}", f"{abs(num) * 20}{u}"] if unit else [abs(num) * 10, abs(num) * 20]
                if num < 0:
                    far = [f"{-abs(num) * 20}{u}", f"{-abs(num) * 10}{u}"] if unit else [-abs(num) * 20, -abs(num) * 10]
                add(epath + ("range",), "range", "excludes the value", _set(doc, epath + ("range",), far), False,
                    "a range that holds the value", key)
            add(epath + ("range",), "range", "one item", _set(doc, epath + ("range",), [lo]), False, "[low, high]", key)
            add(epath + ("range",), "range", "three items", _set(doc, epath + ("range",), [lo, lo, hi]), False,
                "[low, high]", key)
            add(epath + ("range",), "range", "a map", _set(doc, epath + ("range",), {"low": lo, "high": hi}), False,
                "[low, high]", key)
            add(epath + ("range",), "range", "a text", _set(doc, epath + ("range",), f"{lo} to {hi}"), False,
                "[low, high]", key)
            add(epath + ("range",), "range", "equal ends", _set(doc, epath + ("range",), [entry["value"], entry["value"]]),
                False, "low < high", key)
        if "source" in entry:
            v = entry.get("value")
            add(epath + ("range",), "range", "a range beside source:", _set(doc, epath + ("range",), [v, v]), False,
                "range only beside assumed:", key)
            new = _delete(doc, epath + ("source",))
            _get(new, epath)["assumed"] = entry["source"]
            add(epath + ("assumed",), "provenance", "source: made assumed: without range:", new, False,
                "assumed: needs range:", key)
            add(epath + ("assumed",), "provenance", "both source: and assumed:",
                _set(doc, epath + ("assumed",), "a guess"), False, "exactly one of source:, assumed:", key)
            add(epath + ("source",), "provenance", "an empty source:", _set(doc, epath + ("source",), "  "), False,
                "a non-empty source", key)
        if "assumed" in entry and "range" in entry and forms and ps is not None:
            num, unit = forms
            u = f" {unit}" if unit else ""
            sd = abs(num) / 10 or 1.0
            base = _delete(doc, epath + ("range",))
            _get(base, epath)["sd"] = f"{sd:g}{u}" if unit else sd
            sp = epath + ("sd",)
            add(sp, "provenance", "range: replaced by an sd:", base, True, "an assumed value with its sd", key)
            for label, x in (("0", 0), ("negative", -sd), ("1e308", 1e308), ("1e-320", 1e-320), ("nan", math.nan),
                             ("inf", math.inf), ("huge integer", 10 ** 40)):
                add(sp, "sign-size" if label not in ("nan", "inf") else "nonfinite", f"sd {label}",
                    _set(base, sp, f"{x}{u}" if unit else x), False, "a positive sd of magnitude 1e-30 ... 1e30", key)
            for label, x in (("a text", "abc"), ("a list", [1, 2]), ("a map", {"a": 1}), ("a bool", True),
                             ("null", None)):
                add(sp, "type", f"sd {label}", _set(base, sp, x), False, "a standard deviation", key)
            if ps.unit:          # (a bare number is a legal sd of a pure number written in percent)
                add(sp, "units", "sd unit left out", _set(base, sp, sd), False, "the parameter's unit", key)
            add(sp, "units", "sd of another dimension", _set(base, sp, f"{sd:g} {WRONG_UNIT.get(ps.unit, 'kg')}"),
                False, "the parameter's dimension", key)
            if "rad" not in (ps.unit or ""):
                add(sp, "units", "sd with an angle unit", _set(base, sp, f"{sd:g} {unit + '*rad' if unit else 'deg'}"),
                    False, "no angle on a quantity without one", key)
            add(sp, "units", "sd misspelt unit", _set(base, sp, f"{sd:g} {(unit or 'deg') + 'zz'}"), False,
                "a known unit", key)
            withsrc = _delete(base, epath + ("assumed",))
            _get(withsrc, epath)["source"] = "a table"
            add(sp, "provenance", "sd: beside source:", withsrc, False, "sd only beside assumed:", key)
        if "assumed" in entry:
            if "sd" not in entry:
                add(epath + ("range",), "provenance", "assumed: without range:", _delete(doc, epath + ("range",)),
                    False, "assumed: needs range: or sd:", key)
            add(epath + ("assumed",), "provenance", "an empty assumed:", _set(doc, epath + ("assumed",), ""), False,
                "a non-empty rule", key)

    # ---- the same values on the command line: --set NAME=VALUE
    for epath, (section, name, ps) in judge.entry_of.items():
        if section != "parameters" or ps is None:
            continue
        opts = {o.name: o.default for o in spec.options}
        opts.update(doc.get("options") or {})
        if not ps.is_needed(opts):         # refused as a parameter these options do not use (its own entry)
            continue
        forms = _number_forms(_get(doc, epath).get("value"), ps)
        if forms is None:
            continue
        num, unit = forms
        u = f" {unit}" if unit else ""
        values = [("0", f"0{u}"), ("-0", f"-0{u}"), ("negative", f"{-num if num else -1.0}{u}"),
                  ("1e308", f"1e308{u}"), ("1e-320", f"1e-320{u}"), ("huge integer", f"1{'0' * 40}{u}"),
                  ("nan", f"nan{u}"), ("inf", f"inf{u}"), ("a text", "abc"), ("empty", ""),
                  ("wrong dimension", f"{num} {WRONG_UNIT.get(ps.unit, 'kg')}"), ("misspelt unit", f"{num} {(unit or 'deg') + 'zz'}")]
        if ps.unit and num != 0:
            values.append(("unit left out", f"{num}"))
        if "rad" not in (ps.unit or ""):
            values.append(("angle unit", f"{num} {unit + '*rad' if unit else 'deg'}"))
        for label, text in values:
            try:
                si = judge._read(text, ps)
                legal = (si == 0 or 1e-30 <= abs(si) <= 1e30) and _in_bounds(ps, si)
            except Exception:
                legal = False
            why = f"within {ps.expectation()} (an override may leave the case's range)" if legal else "refused"
            out.append(Mutation(rel, epath, "set", f"--set {label}", doc, legal, why, name,
                                extra=("--set", f"{name}={text}"), origin="--set"))

    # ---- deleted keys, unknown siblings
    for mpath, mapping in list(_mappings(doc)):
        kind = judge.kind(mpath) if mpath else "document"
        for k in list(mapping):
            p = mpath + (k,)
            legal, why = _deletion_legal(judge, spec, p)
            key = ".".join(map(str, p[:2])) if p[0] == "reference" and len(p) == 3 else None   # names the entry
            if p[0] == "reference" and len(p) == 4:
                key = ".".join(map(str, p[:3]))       # the last value of values: the mapping is named
            if p[0] == "options" and not legal:
                key = why.split()[-1]                 # the parameter the default option needs
            add(p, "deleted", f"'{k}' deleted", _delete(doc, p), legal, why, key)
        for stray, label in ((BOGUS, "an unknown sibling key"), (5, "a sibling key that is a number"),
                             (True, "a sibling key that is a bool")):
            if kind == "entry":
                key = f"{judge.key(mpath)}.{stray}"
            else:
                key = ".".join(map(str, mpath + (stray,)))
            if mpath[:1] == ("reference",) and len(mpath) == 2:
                key = ".".join(map(str, mpath))          # the entry's keys are listed, not the stray one
            add(mpath + (stray,), "unknown-key", label, _set(doc, mpath + (stray,), 1), False, "a known key", key)
    return out


def _deletion_legal(judge, spec, path):
    """(legal, why) for deleting the key at ``path``."""
    top = path[0]
    if len(path) == 1 and top != "options":
        if top == "model":
            return False, "the model is required"
        if top == "parameters":
            return False, "the required parameters"
        return True, f"'{top}' may be left out"
    if top == "options" or path == ("options",):
        opts = {o.name: o.default for o in spec.options}
        if len(path) == 2:
            opts.update({k: v for k, v in (judge.doc.get("options") or {}).items() if k != path[1]})
        given = {name for _, name, _ in _entries(judge.doc.get("parameters") or {})}
        missing = [p.name for p in spec.parameters if p.is_needed(opts) and p.name not in given]
        return (not missing), ("an option left out takes its default" if not missing else
                               f"the default needs parameters.{missing[0]}")
    if top == "numerics":
        if len(path) == 2:
            return True, "a solver setting left out takes its default"
        return (path[2] == "note"), "a note is optional" if path[2] == "note" else "a setting's value and provenance"
    if top == "reference":
        if len(path) == 2:
            return True, "a reference may be left out"
        if path[2] == "note":
            return True, "a note is optional"
        if path[2] == "values" and len(path) == 4:
            return (len(_get(judge.doc, path[:3])) > 1), "one reference value of several left out"
        return False, "a reference has source: and values:"
    e = judge.entry(path)
    if e is not None:
        epath, section, name, ps, rest = e
        entry = _get(judge.doc, epath)
        if not rest:
            if section == "initial_guess":
                return True, "an initial guess may be left out"
            if ps is None:
                return False, "unknown parameter"
            opts = {o.name: o.default for o in spec.options}
            opts.update(judge.doc.get("options") or {})
            return (not ps.is_needed(opts)), ("not needed with these options" if not ps.is_needed(opts)
                                              else "a required parameter")
        k = rest[0]
        if k == "note":
            return True, "a note is optional"
        if k == "range":
            return ("sd" in entry or "assumed" not in entry), "assumed: needs range: or sd:"
        if k == "sd":
            return ("range" in entry), "assumed: needs range: or sd:"
        return False, f"an entry needs its {k}:"
    # a group of parameters
    if top in ("parameters", "initial_guess"):
        if top == "initial_guess":
            return True, "initial guesses may be left out"
        group = ".".join(map(str, path[1:]))
        opts = {o.name: o.default for o in spec.options}
        opts.update(judge.doc.get("options") or {})
        needed = [p.name for p in spec.parameters if p.name.startswith(group + ".") and p.is_needed(opts)]
        return (not needed), "a group of required parameters" if needed else "a group not needed"
    return False, "a required key"


# ------------------------------------------------------------------ running
class Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise Timeout()


def run_in_process(argv, timeout):
    from samara_nlp.interface.cli import main
    out, err = io.StringIO(), io.StringIO()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    t0 = time.perf_counter()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as exc:
                code = exc.code
            except Timeout:
                code = "hang"
            except BaseException:             # noqa: BLE001 - a traceback escaping main
                import traceback
                err.write("Traceback (most recent call last):\n" + traceback.format_exc())
                code = 1
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    return code, err.getvalue(), time.perf_counter() - t0


def run_cli(argv, timeout, root):
    env = dict(os.environ, PYTHONPATH=str(root), OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1",
               PYTHONWARNINGS="ignore")
    t0 = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, "-m", "samara_nlp", *argv], capture_output=True, text=True,
                           errors="replace", timeout=timeout, env=env, stdin=subprocess.DEVNULL)
        return p.returncode, p.stderr, time.perf_counter() - t0
    except subprocess.TimeoutExpired:
        return "hang", "", time.perf_counter() - t0


def classify(m: Mutation, code, err, file):
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    if code == "hang":
        return "fail", "hang"
    if "Traceback (most recent call last)" in err:
        return "fail", "traceback"
    if code == 2:
        if len(lines) != 1:
            return "fail", f"{len(lines)} lines"
        low = lines[0].lower()
        if (m.origin or str(file)).lower() not in low:
            return "fail", "the file not named" if not m.origin else f"{m.origin} not named"
        if m.key.lower() not in low:
            return "fail", "the key not named"
        return ("refused-legal", "refused a legal value") if m.legal else ("ok", "refused, naming the key")
    if code in (0, 3):
        return ("ok", f"legal: {m.why}") if m.legal else ("fail", "silent misread (exit 0 on an illegal value)"
                                                           if code == 0 else "exit 3 on an illegal value")
    return "fail", f"exit {code}"


def load_doc(path):
    from samara_nlp.core.yamlread import load_yaml, read_text
    return load_yaml(read_text(path, str(path)), str(path))


def dump(doc):
    return yaml.safe_dump(doc, sort_keys=False, allow_unicode=True, width=10_000)


def generate(cases):
    muts = []
    for c in cases:
        rel = str(c.relative_to(HERE))
        muts += mutate_case(rel, load_doc(c))
    return muts


def shipped_cases(only=None):
    cases = sorted((HERE / "cases").glob("*/*.yaml"))
    if only:
        keep = set(only)
        cases = [c for c in cases if f"{c.parent.name}/{c.stem}" in keep or c.parent.name in keep]
    return cases


def run(cases, *, timeout=10.0, cli=0, solve=0, root=HERE, progress=False):
    """Generate and run every mutation of ``cases``; returns the mutations with their outcomes."""
    import logging
    muts = generate(cases)
    cli_seen = Counter()
    with tempfile.TemporaryDirectory(prefix="mutations-") as d:
        d = Path(d)
        # the unmutated cases first: each must load (else every mutation's outcome means nothing)
        for c in cases:
            f = d / f"{c.parent.name}__{c.name}"
            f.write_text(dump(load_doc(c)), encoding="utf-8")
            code, err, _ = run_in_process(["show", str(f)], timeout)
            if code != 0:
                raise SystemExit(f"the unmutated {c} does not load after a YAML round trip: {err.strip()}")
        for i, m in enumerate(muts):
            f = d / f"m{i}.yaml"
            f.write_text(dump(m.doc), encoding="utf-8")
            code, err, sec = run_in_process(["show", str(f), *m.extra], timeout)
            logging.getLogger().handlers.clear()
            kind, reason = classify(m, code, err, f)
            m.outcome = {"code": code, "kind": kind, "reason": reason, "seconds": round(sec, 3),
                         "stderr": err.strip().splitlines()[-1][:300] if err.strip() else ""}
            model = m.case.split("/")[1]
            if cli and cli_seen[(model, m.category, kind)] < cli:
                cli_seen[(model, m.category, kind)] += 1
                ccode, cerr, _ = run_cli(["show", str(f), *m.extra], 60, root)
                ck, cr = classify(m, ccode, cerr, f)
                m.outcome["cli"] = {"code": ccode, "kind": ck, "reason": cr,
                                    "agrees": (ccode == code and ck == kind)}
            if progress and i % 500 == 0:
                print(f"  {i}/{len(muts)}", file=sys.stderr)
        if solve:
            _solve_sample(muts, solve, d)
    return muts


SOLVE_ORDER = ("sign-size", "set", "units", "range", "provenance", "deleted", "type", "option", "nonfinite",
               "unknown-key")


def _solve_sample(muts, n, d):
    """``samara solve`` (in process) on up to ``n`` accepted legal mutations of each cheap case, taken in turn
    from each category (sign-size first): a legal value must end in exit 0 or 3, never a traceback."""
    import logging
    pools = {}
    for i, m in enumerate(muts):
        if m.legal and m.outcome.get("code") == 0 and any(c in m.case for c in CHEAP):
            pools.setdefault(m.case, {}).setdefault(m.category, []).append(i)
    for case, by in pools.items():
        picked, lists = [], [by.get(c, []) for c in SOLVE_ORDER]
        while len(picked) < n and any(lists):
            for lst in lists:
                if lst and len(picked) < n:
                    picked.append(lst.pop(0))
        for i in picked:
            m = muts[i]
            f = d / f"m{i}.yaml"
            scode, serr, sec = run_in_process(["solve", str(f), "--no-progress", "-q", *m.extra], 180)
            logging.getLogger().handlers.clear()
            lines = [ln for ln in serr.strip().splitlines() if ln.strip()]
            bad = scode not in (0, 3) or "Traceback" in serr or (scode == 3 and len(lines) != 1)
            sr = f"solve: exit {scode}" + (f": {lines[-1][:200]}" if lines else "")
            m.outcome["solve"] = {"code": scode, "kind": "fail" if bad else "ok", "reason": sr,
                                  "seconds": round(sec, 2)}
            if bad:
                m.outcome.update(kind="fail", reason=sr)


def summary(muts):
    by = Counter((m.category, m.outcome["kind"]) for m in muts)
    rows = []
    for c in CATEGORIES:
        rows.append((c, by[(c, "ok")], by[(c, "refused-legal")], by[(c, "fail")]))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", help="comma-separated MODEL or MODEL/NAME (default: every shipped case)")
    ap.add_argument("--timeout", type=float, default=10.0, help="seconds per mutation in process (a hang)")
    ap.add_argument("--cli", type=int, default=0, help="confirm N mutations per (model, category, outcome) as a process")
    ap.add_argument("--solve", type=int, default=0, help="solve N accepted mutations per cheap case")
    ap.add_argument("--show", default="fail", help="outcomes to list one by one (fail,refused-legal,ok)")
    ap.add_argument("--json", metavar="FILE", help="write every mutation's outcome")
    ap.add_argument("--root", help="checkout whose samara_nlp to run (default: this one); the cases are this one's")
    a = ap.parse_args(argv)
    root = Path(a.root).resolve() if a.root else HERE
    if a.root:
        sys.path.insert(0, str(root))
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    cases = shipped_cases(a.cases.split(",") if a.cases else None)
    t0 = time.perf_counter()
    muts = run(cases, timeout=a.timeout, cli=a.cli, solve=a.solve, root=root, progress=True)
    import samara_nlp
    print(f"samara_nlp: {Path(samara_nlp.__file__).parent}")
    show = set(a.show.split(","))
    classes = Counter()
    for m in muts:
        if m.outcome["kind"] in show:
            print(f"{m.outcome['kind']:13s} {m.case}  {m.where}  [{m.category}: {m.label}]  "
                  f"exit {m.outcome['code']}: {m.outcome['reason']} | {m.outcome['stderr'][:160]}")
        if m.outcome["kind"] == "fail":
            classes[(m.category, m.outcome["reason"].split(":")[0])] += 1
    keys = {tuple(str(p) for p in m.path if not isinstance(p, int)) for m in muts}
    print()
    print(f"{len(cases)} cases, {len(keys)} keys, {len(muts)} mutations, {time.perf_counter() - t0:.0f} s")
    print("| category | ok | refused legal | fail |")
    print("|---|---:|---:|---:|")
    for c, ok, rl, fail in summary(muts):
        print(f"| {c} | {ok} | {rl} | {fail} |")
    tot = Counter(m.outcome["kind"] for m in muts)
    print(f"| all | {tot['ok']} | {tot['refused-legal']} | {tot['fail']} |")
    if classes:
        print("\nfail classes (category, reason): " + "; ".join(f"{c} {r}: {n}" for (c, r), n in classes.most_common()))
    cli = [m for m in muts if "cli" in m.outcome]
    if cli:
        print(f"\nCLI confirmations: {len(cli)}, agreeing with the in-process outcome: "
              f"{sum(m.outcome['cli']['agrees'] for m in cli)}")
    solved = [m for m in muts if "solve" in m.outcome]
    if solved:
        print(f"solves of accepted mutations: {len(solved)}, "
              f"exit 0/3: {sum(m.outcome['solve']['kind'] == 'ok' for m in solved)}")
    if a.json:
        Path(a.json).write_text(json.dumps([{"case": m.case, "path": m.where, "category": m.category,
                                             "label": m.label, "legal": m.legal, "key": m.key, **m.outcome}
                                            for m in muts], indent=1, default=str))
    return 1 if tot["fail"] else 0


if __name__ == "__main__":
    sys.exit(main())
