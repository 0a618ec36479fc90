"""Case files: YAML -> validated parameters in SI, each with its provenance.

A case file names its model and gives every number with a unit and a
``source:`` (where it was published) or an ``assumed:`` (why it was chosen)::

    model: samara_seed
    title: Acer palmatum samara, Appendix B code as printed
    options: {formulation: printed}
    parameters:
      mass: {value: 0.35 g, source: "[samara-flex] Table 1"}
    initial_guess:
      descent_velocity: {value: 1 m/s, source: "[samara-flex] App. B vpasolve start"}
    numerics: {method: newton}
    score: true            # counted by `samara validate --score` (false for a variant of another article)
    reference:
      report:
        source: "[samara-flex] Table 'First iteration results'"
        values: {sink_rate_m_s: 1.402}

Parameters may be grouped (``tip_mass: {weight: {...}}``); the group path
becomes a dotted name (``tip_mass.weight``), which is also the name ``--set``
takes. Every problem is reported as one :class:`CaseError` naming the file,
the key and what was expected.
"""
from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from .errors import CaseError
from .limits import MAX_ITERATIONS, check_tolerance, distinct, whole_number
from .spec import METHODS, ModelSpec, ParamSpec
from .units import UnitError, _split, to_si
from .yamlread import load_yaml, read_text, shown

_LEADING_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")

TOP_KEYS = {"model", "title", "description", "options", "parameters", "initial_guess", "numerics", "reference",
            "score"}
LEAF_KEYS = {"value", "source", "assumed", "range", "sd", "note"}
# every number of a case, in SI, is 0 or of a magnitude in this range (the shipped cases span 3e-8 to 1e9):
# "1e308 g" was a mass of 1e305 kg, "1e-320 g" a denormal
MIN_MAGNITUDE, MAX_MAGNITUDE = 1e-30, 1e30
NUMERICS = {
    "method": (str, METHODS),
    "tolerance": (float, None),
    "max_iterations": (int, None),
    # wall-clock seconds the solve chain may spend before it gives up and reports (a case known not to converge)
    "time_budget": ("s", None),
}
NUMERICS_ENTRY_KEYS = {"value", "source", "assumed", "note"}


@dataclass(frozen=True)
class Param:
    name: str
    value: float          # SI
    unit: str             # SI unit ("" for a pure number)
    written: str          # as written in the file (or on the command line)
    kind: str             # "source" | "assumed" | "override"
    provenance: str
    range: tuple | None = None   # plausible range of an assumed value (SI)
    sd: float | None = None      # standard deviation of an assumed value (SI)
    origin: str | None = None    # the option that set an override (--set, --to, --grid); None: the case file

    @property
    def assumed(self) -> bool:
        return self.kind == "assumed"


@dataclass(frozen=True)
class Reference:
    label: str
    source: str
    values: dict
    note: str = ""        # why computed and reference differ, where the case knows (shown beside the comparison)


@dataclass
class Case:
    name: str
    model: str
    title: str
    spec: ModelSpec
    path: Path | None = None
    options: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)      # name -> Param
    initial_guess: dict = field(default_factory=dict)   # name -> Param
    numerics: dict = field(default_factory=dict)
    reference: dict = field(default_factory=dict)       # label -> Reference
    score: bool = True          # counted by `samara validate --score` (False: a variant of another article)

    def __getitem__(self, name: str) -> float:
        return self.parameters[name].value

    def get(self, name: str, default=None):
        p = self.parameters.get(name)
        return default if p is None else p.value

    @property
    def where(self) -> str:
        return str(self.path) if self.path else self.name

    def with_overrides(self, overrides: dict | None, *, origin: str = "overrides",
                       refuse_unused: bool = False) -> "Case":
        """A copy with parameters or options replaced (values with units). ``refuse_unused``: a parameter the
        options do not use is an error (the user's own overrides), not a value kept for other options."""
        if not overrides:
            return self
        new = copy.copy(self)
        new.parameters = dict(self.parameters)
        new.options = dict(self.options)
        new.operation_origin = origin
        for key, raw in overrides.items():
            if self.spec.option(key) is not None:
                new.options[key] = _check_option(self.spec, key, raw, f"{origin} {key}")
                continue
            ps = self.spec.parameter(key)
            if ps is None:
                raise CaseError(origin, key, "a parameter or option of model "
                                f"'{self.spec.name}' (known: {', '.join(_known(self.spec))})")
            value, written = read_value(ps, raw, origin, key)
            old = self.parameters.get(key)
            new.parameters[key] = Param(key, value, ps.unit, written, "override",
                                        f"set from {origin}" + (f" (file: {old.written})" if old else ""),
                                        origin=origin)
        _check_complete(new, origin)
        if refuse_unused:               # the user's own overrides: one these options do not use was ignored, exit 0
            for key in overrides:
                ps = self.spec.parameter(key)
                if ps is not None and ps.needed is not None and not ps.needed(new.options):
                    shown = ", ".join(f"{k}: {v}" for k, v in sorted(new.options.items())) or "the defaults"
                    raise CaseError(origin, key, f"a parameter the case's options use; {key} is not used with "
                                    f"{shown}")
        return new

    def with_values(self, values: dict, origin: str) -> "Case":
        """A copy with parameters set to SI values already read and bounded (a sweep's point), set from
        ``origin``."""
        new = copy.copy(self)
        new.parameters = dict(self.parameters)
        new.operation_origin = origin
        for key, value in values.items():
            ps = self.spec.parameter(key)
            old = self.parameters.get(key)
            new.parameters[key] = Param(key, float(value), ps.unit, f"{float(value):.6g} {ps.unit}".strip(),
                                        "override", f"set from {origin}" + (f" (file: {old.written})" if old else ""),
                                        origin=origin)
        return new

    def origin_of(self, key: str) -> str | None:
        """The option that set parameter ``key`` (``--set``, ``--to``, ...), or None if the case file did."""
        p = self.parameters.get(key)
        return None if p is None else p.origin

    TABLE_COLUMNS = ("name", "value", "unit", "si_value", "si_unit", "provenance")

    def table(self):
        """name, value as written, SI value and unit, provenance (a DataFrame)."""
        import pandas as pd

        return pd.DataFrame(self.rows(), columns=list(self.TABLE_COLUMNS))

    def rows(self) -> list[dict]:
        """The rows of :meth:`table` as dicts (no pandas: ``samara show`` prints them)."""
        rows = []
        for section, items in (("parameter", self.parameters), ("initial guess", self.initial_guess)):
            for p in items.values():
                w = p.written.strip()
                m = _LEADING_NUMBER.match(w)          # "0.35g": the unit glued to the number (was shown as "-")
                number, unit = (w[:m.end()], w[m.end():]) if m else (w, "")
                rows.append({
                    "name": p.name if section == "parameter" else f"initial_guess.{p.name}",
                    "value": number,
                    "unit": unit.strip() or "-",
                    "si_value": p.value,
                    "si_unit": p.unit or "-",
                    "provenance": f"{p.kind}: {p.provenance}",
                })
        return rows

    def structure(self) -> tuple:
        """The hashable part of the case that decides the graph's shape."""
        opts = tuple(sorted((k, v) for k, v in self.options.items()))
        struct = tuple(sorted((p.name, self.parameters[p.name].value) for p in self.spec.parameters
                              if p.structural and p.name in self.parameters))
        return (self.model, opts, struct)


# --------------------------------------------------------------------------
def load_case(path, overrides: dict | None = None, *, origin: str = "overrides", refuse_unused: bool = False) -> Case:
    """Read, validate and convert a case file; apply ``overrides`` if given."""
    # at call time: the registry's model folders build on core (the registry itself imports nothing)
    from ..models import get_model

    if isinstance(path, str) and path.endswith("/") and Path(path).is_file():   # Path() drops the '/': read
        raise CaseError(path, None, "a case file named without a trailing '/' (it is a file, not a directory)")
    path = Path(path)
    where = str(path)
    text = read_text(path, where, what="case file")
    if not text.strip():
        raise CaseError(where, None, "a YAML case file, but the file is empty")
    doc = load_yaml(text, where)
    if doc is None:
        raise CaseError(where, None, "a YAML case file, but it holds no data")
    if not isinstance(doc, dict):
        raise CaseError(where, None, f"a YAML mapping of case keys, not a {type(doc).__name__}")
    unknown = sorted(set(map(str, doc)) - TOP_KEYS)
    if unknown:
        raise CaseError(where, unknown[0], f"one of the case keys {', '.join(sorted(TOP_KEYS))}")
    if "model" not in doc:
        raise CaseError(where, "model", "the name of the model (key is missing)")
    model = doc["model"]
    if not isinstance(model, str):
        raise CaseError(where, "model", "a model name as text")
    try:
        spec = get_model(model)
    except KeyError as exc:
        raise CaseError(where, "model", str(exc.args[0])) from None
    for key in ("title", "description"):
        if doc.get(key) is not None and not isinstance(doc[key], str):
            raise CaseError(where, key, "a text")
    case = Case(name=path.stem, model=model, title=str(doc.get("title") or path.stem), spec=spec, path=path)
    case.options = _read_options(spec, doc.get("options"), where)
    case.parameters = _read_parameters(spec, doc.get("parameters"), where)
    case.initial_guess = _read_initial_guess(spec, doc.get("initial_guess"), where)
    case.numerics = _read_numerics(doc.get("numerics"), where)
    case.reference = _read_reference(spec, doc.get("reference"), where)
    if "score" in doc:
        if not isinstance(doc["score"], bool):
            raise CaseError(where, "score", "true or false (whether `samara validate --score` counts the case)")
        case.score = doc["score"]
    _check_complete(case, where)
    return case.with_overrides(overrides, origin=origin, refuse_unused=refuse_unused) if overrides else case


def check_case(case: Case) -> None:
    """The model's checks of values that are each in bounds but impossible together (ModelSpec.check)."""
    if case.spec.check is not None:
        case.spec.check(case)


def check_at(case: Case, values: dict, origin: str) -> None:
    """:func:`check_case` with parameters set to these SI values (a sweep's point, a sample, a design), from
    ``origin``; nothing for a model without checks."""
    if case.spec.check is not None:
        check_case(case.with_values(values, origin=origin))


def check_corners(case: Case, box: dict, origin: str, limit: int = 4096) -> None:
    """:func:`check_at` at the corners of ``box`` ({name: (low, high)}): the checks' bounds are monotone in
    each parameter (or, as Cauchy-Schwarz's, concave), so the corners hold every point between them."""
    import itertools

    if case.spec.check is None:
        return
    names = list(box)
    for corner in itertools.islice(itertools.product(*(box[n] for n in names)), limit):
        check_at(case, dict(zip(names, corner)), origin)


def require(case: Case, ok, relation: str, key: str, *others: str) -> None:
    """Refuse the case unless ``ok``: one line naming the value's origin and key, the relation it breaks
    and the values involved. ``relation`` reads the same whichever of ``key`` and ``others`` is blamed:
    the first of them set on the command line (``--set``, ``--to``, ...), else ``key`` in the case file."""
    if ok:
        return
    keys = (key, *others)
    # the operation's own value (a continuation's target, a grid's point ...) before an override it met (a
    # valid --set was blamed): the origin :meth:`Case.with_values` set last
    set_by = [k for k in keys if case.origin_of(k) is not None]
    own = getattr(case, "operation_origin", None)
    blamed = next((k for k in set_by if own is not None and case.origin_of(k) == own), set_by[0] if set_by else key)
    origin = case.origin_of(blamed)
    where, shown_key = (origin, blamed) if origin else (case.where, f"parameters.{blamed}")
    here = ", ".join(f"{k} = {case.parameters[k].written}" for k in keys if k in case.parameters)
    raise CaseError(where, shown_key, f"{relation}; here {here}" if here else relation)


def parse_assignments(items, where: str = "overrides") -> dict:
    """``["mass=0.45 g", ...]`` (NAME=VALUE items) -> ``{"mass": "0.45 g"}``."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise CaseError(where, item, "NAME=VALUE, for example mass=\"0.45 g\"")
        k, v = item.split("=", 1)
        k, v = k.strip(), v.strip()
        if len(v) >= 2 and v[0] == v[-1] and v[0] in "\"'":
            v = v[1:-1]
        if not k:
            raise CaseError(where, item, "NAME=VALUE with a name")
        if k in out:
            raise CaseError(where, item, f"one value per name ({k} is given twice)")
        out[k] = v
    return out


# --------------------------------------------------------------------------
def _known(spec: ModelSpec):
    return [p.name for p in spec.parameters] + [o.name for o in spec.options]


def _check_option(spec, key, raw, where, shown_key=None):
    """An option's value, one of its choices; ``shown_key`` is the key the refusal names (``options.X`` in a
    file: the bare name was not the key a reader finds in it)."""
    o = spec.option(key)
    value = raw
    if isinstance(raw, str):
        for c in o.choices:
            if str(c) == raw.strip():
                value = c
    if isinstance(value, (list, dict)) or value not in o.choices:
        raise CaseError(where, shown_key or key, f"one of {', '.join(map(str, o.choices))}, not {shown(raw)}")
    return value


def _read_options(spec, block, where):
    opts = {o.name: o.default for o in spec.options}
    if block is None:
        return opts
    if not isinstance(block, dict):
        raise CaseError(where, "options", "a mapping of option names to choices")
    for k, v in block.items():
        if spec.option(str(k)) is None:
            known = ", ".join(o.name for o in spec.options) or "none"
            raise CaseError(where, f"options.{k}", f"an option of model '{spec.name}' (known: {known})")
        opts[str(k)] = _check_option(spec, str(k), v, where, f"options.{k}")
    return opts


def _flatten(block, prefix, where, section):
    """Nested groups -> {dotted name: leaf mapping}."""
    out = {}
    if not isinstance(block, dict):
        raise CaseError(where, prefix.rstrip(".") or section,
                        "a mapping of names to {value, source|assumed} entries")
    for k, v in block.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict) and "value" in v:
            out[name] = v
        elif isinstance(v, dict):
            out.update(_flatten(v, name + ".", where, section))
        else:
            raise CaseError(where, f"{section}.{name}",
                            "a mapping {value: ..., source: ...} or {value: ..., assumed: ...}, "
                            f"not a bare {type(v).__name__}")
    return out


def read_value(ps: ParamSpec, raw, where, key):
    """One value checked against its parameter spec: (SI value, text as written).
    Raises CaseError naming ``where`` and ``key``."""
    if isinstance(raw, bool) or raw is None or isinstance(raw, (list, dict)):
        raise CaseError(where, key, ps.expectation())
    if ps.integer and isinstance(raw, str):
        # a count is a bare number: pint reads '1000 %' as 10, '1e7 ppm' as 10 and '10 count' as 10
        try:
            unit_text = _split(raw)[1]
        except UnitError:
            unit_text = ""                   # not one number: to_si below gives the reason
        if unit_text:
            raise CaseError(where, key, f"{ps.expectation()}: a bare whole number, without a unit; got {raw!r}")
    try:
        value, written_unit = to_si(raw, ps.unit)
    except UnitError as exc:
        raise CaseError(where, key, f"{ps.expectation()}; got {exc}") from None
    if value != 0 and not MIN_MAGNITUDE <= abs(value) <= MAX_MAGNITUDE:    # "1e308 g", "1e-320 g"
        raise CaseError(where, key, f"{ps.expectation()}; got {raw!r}: a value of magnitude {MIN_MAGNITUDE:g} to "
                        f"{MAX_MAGNITUDE:g} in SI units ({value:.3g} {ps.unit or ''})".rstrip())
    if ps.integer:
        if abs(value - round(value)) > 1e-12:
            raise CaseError(where, key, f"an integer, not {raw!r}")
        value = float(round(value))
    if ps.min is not None and (value < ps.min or (value == ps.min and not ps.min_inclusive)):
        raise CaseError(where, key, f"{ps.expectation(written_unit)}; got {raw!r} (unphysical)")
    if ps.max is not None and (value > ps.max or (value == ps.max and not ps.max_inclusive)):
        raise CaseError(where, key, f"{ps.expectation(written_unit)}; got {raw!r} (unphysical)")
    written = raw if isinstance(raw, str) else f"{raw:g}"
    return value, written


def _read_leaf(ps, leaf, where, key):
    extra = sorted(set(map(str, leaf)) - LEAF_KEYS)
    if extra:
        raise CaseError(where, f"{key}.{extra[0]}", f"one of {', '.join(sorted(LEAF_KEYS))}")
    has_s, has_a = "source" in leaf, "assumed" in leaf
    if has_s == has_a:
        raise CaseError(where, key, "exactly one of 'source:' (where the number was published) "
                        "or 'assumed:' (why it was chosen)")
    kind = "source" if has_s else "assumed"
    prov = leaf[kind]
    if not isinstance(prov, str) or not prov.strip():
        raise CaseError(where, f"{key}.{kind}", "a non-empty text")
    if "note" in leaf and not isinstance(leaf["note"], str):
        raise CaseError(where, f"{key}.note", "a text")
    value, written = read_value(ps, leaf["value"], where, f"{key}.value")
    rng = sd = None
    if "range" in leaf:
        r = leaf["range"]
        if not isinstance(r, list) or len(r) != 2:
            raise CaseError(where, f"{key}.range", "a list [low, high] of two values with units")
        lo, _ = read_value(ps, r[0], where, f"{key}.range[0]")
        hi, _ = read_value(ps, r[1], where, f"{key}.range[1]")
        if not (lo < hi and distinct(lo, hi)):
            raise CaseError(where, f"{key}.range", "low < high")
        rng = (lo, hi)
    if "sd" in leaf:
        try:
            sd, _ = to_si(leaf["sd"], ps.unit if ps.unit not in ("K",) else ps.unit)
        except UnitError as exc:
            raise CaseError(where, f"{key}.sd", f"a standard deviation with a unit of {ps.unit or 'none'}; got {exc}") from None
        if not sd > 0:
            raise CaseError(where, f"{key}.sd", "a positive standard deviation")
        if not MIN_MAGNITUDE <= sd <= MAX_MAGNITUDE:     # "1e308 g" and "1e-320 g" were sampled from, exit 0
            raise CaseError(where, f"{key}.sd", f"a standard deviation of magnitude {MIN_MAGNITUDE:g} to "
                            f"{MAX_MAGNITUDE:g} in SI units, not {sd:.3g} {ps.unit}".rstrip())
    if (rng or sd) and kind != "assumed":
        raise CaseError(where, key, "'range:'/'sd:' only beside 'assumed:' values")
    if rng and not rng[0] <= value <= rng[1]:
        raise CaseError(where, f"{key}.range", f"a plausible range that holds the value ({written} is outside "
                        f"[{r[0]}, {r[1]}])")
    if kind == "assumed" and rng is None and sd is None:   # an assumed number says how far off it may be
        raise CaseError(where, key, "a 'range: [low, high]' (or an 'sd:') beside 'assumed:' (the plausible "
                        "values of an assumed number)")
    return Param(ps.name, value, ps.unit, written, kind, prov.strip(), rng, sd)


def _read_parameters(spec, block, where):
    if block is None:
        block = {}
    leaves = _flatten(block, "", where, "parameters")
    out = {}
    for name, leaf in leaves.items():
        ps = spec.parameter(name)
        if ps is None:
            raise CaseError(where, f"parameters.{name}",
                            f"a parameter of model '{spec.name}' (known: {', '.join(p.name for p in spec.parameters)})")
        out[name] = _read_leaf(ps, leaf, where, f"parameters.{name}")
    return out


def _read_initial_guess(spec, block, where):
    if block is None:
        return {}
    leaves = _flatten(block, "", where, "initial_guess")
    out = {}
    for name, leaf in leaves.items():
        us = spec.unknown(name)
        if us is None:
            raise CaseError(where, f"initial_guess.{name}",
                            f"an unknown of model '{spec.name}' (known: {', '.join(u.name for u in spec.unknowns)})")
        ps = ParamSpec(us.name, us.unit, us.description)
        out[name] = _read_leaf(ps, leaf, where, f"initial_guess.{name}")
    return out


def _read_numerics(block, where):
    if block is None:
        return {}
    if not isinstance(block, dict):
        raise CaseError(where, "numerics", "a mapping of solver settings")
    out = {}
    for k, v in block.items():
        if k not in NUMERICS:
            raise CaseError(where, f"numerics.{k}", f"one of {', '.join(NUMERICS)}")
        typ, choices = NUMERICS[k]
        if isinstance(v, dict):          # a setting with its provenance, read as a parameter's entry is
            v = _numerics_entry(v, where, f"numerics.{k}")
        if typ is str:
            if v not in choices:
                raise CaseError(where, f"numerics.{k}", f"one of {', '.join(choices)}")
        elif k == "tolerance":
            v = check_tolerance(v, where, f"numerics.{k}")
        elif isinstance(typ, str):                          # a quantity with a unit, e.g. "10 min"
            from .units import UnitError, _split, to_si
            try:
                if isinstance(v, (int, float)) and not isinstance(v, bool):   # "5": seconds or minutes?
                    raise UnitError(f"a number with its unit, not the bare number {v!r}")
                v = to_si(v, typ)[0]
            except UnitError as exc:
                raise CaseError(where, f"numerics.{k}", f"a duration such as '10 min' or '600 s'; {exc}") from None
            if not v > 0 or math.isnan(v):
                raise CaseError(where, f"numerics.{k}", "a positive duration")
            if not 1e-3 <= v <= 30 * 86400:     # 1e-300 s stopped every solve at once; 1e300 s is none
                raise CaseError(where, f"numerics.{k}", "a duration from 1 ms to 30 days")
        else:
            v = whole_number(v, where, 1, MAX_ITERATIONS, key=f"numerics.{k}")
        out[k] = v
    return out


def _numerics_entry(entry, where, key):
    """``{value: ..., source|assumed: ..., note: ...}``: its value. The provenance was not read at all: a
    ``bogus: 1`` or ``assumed: 5`` beside the value loaded, exit 0."""
    extra = sorted(set(map(str, entry)) - NUMERICS_ENTRY_KEYS)
    if extra:
        raise CaseError(where, f"{key}.{extra[0]}", f"one of {', '.join(sorted(NUMERICS_ENTRY_KEYS))} (a solver "
                        "setting has no range)")
    if "value" not in entry:
        raise CaseError(where, key, "a setting, or a mapping {value: ..., source|assumed: ...}")
    if ("source" in entry) == ("assumed" in entry):
        raise CaseError(where, key, "exactly one of 'source:' or 'assumed:' beside its value (why it was chosen)")
    for sub in ("source", "assumed", "note"):
        if sub in entry and (not isinstance(entry[sub], str) or (sub != "note" and not entry[sub].strip())):
            raise CaseError(where, f"{key}.{sub}", "a non-empty text")
    return entry["value"]


def _reference_number(v) -> float | None:
    """A reference value as a float, or None when it is not a number of the case's magnitudes: 0 or 1e-30 ...
    1e30 (``1e-320`` was compared with, exit 0; an integer of 400 digits was an OverflowError traceback)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    try:
        f = float(v)
    except OverflowError:
        return None
    if not math.isfinite(f) or (f != 0 and not MIN_MAGNITUDE <= abs(f) <= MAX_MAGNITUDE):
        return None
    return f


def _read_reference(spec, block, where):
    if block is None:
        return {}
    if not isinstance(block, dict):
        raise CaseError(where, "reference", "a mapping of labels to {source, values}")
    out = {}
    for label, entry in block.items():
        key = f"reference.{label}"
        if not isinstance(entry, dict) or set(entry) - {"source", "values", "note"} or "values" not in entry:
            raise CaseError(where, key, "a mapping with 'source:' and 'values:' (and optionally 'note:')")
        src = entry.get("source")
        if not isinstance(src, str) or not src.strip():
            raise CaseError(where, f"{key}.source", "the publication the values come from")
        values = entry["values"]
        if not isinstance(values, dict) or not values:
            raise CaseError(where, f"{key}.values", "a mapping of output names to numbers")
        vals = {}
        for name, v in values.items():
            if name not in spec.outputs:
                raise CaseError(where, f"{key}.values.{name}",
                                f"an output of model '{spec.name}' (known: {', '.join(spec.outputs)})")
            f = _reference_number(v)       # .inf was compared with, exit 0
            if f is None:
                raise CaseError(where, f"{key}.values.{name}", f"a number in the unit the output's name gives, 0 "
                                f"or of magnitude {MIN_MAGNITUDE:g} to {MAX_MAGNITUDE:g}, not {shown(v)}")
            vals[name] = f
        note = entry.get("note", "")
        if not isinstance(note, str):
            raise CaseError(where, f"{key}.note", "a text saying how to read the comparison")
        out[str(label)] = Reference(str(label), src.strip(), vals, " ".join(note.split()))
    return out


def _check_complete(case: Case, where):
    for ps in case.spec.parameters:
        if ps.is_needed(case.options) and ps.name not in case.parameters:
            raise CaseError(where, f"parameters.{ps.name}",
                            f"{ps.expectation()} ({ps.description}); the key is missing")
