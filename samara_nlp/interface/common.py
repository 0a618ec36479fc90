"""What the commands share: exit codes, the input error, the case arguments, the solution's JSON
and text, value grids. No command imports :mod:`.cli` (it only assembles the parser and runs)."""
from __future__ import annotations

from ..core.errors import CaseError
from ..core.serialize import jsonable
from .tables import table

EXIT_OK, EXIT_INPUT, EXIT_NOT_CONVERGED, EXIT_INTERRUPTED = 0, 2, 3, 130


class InputError(Exception):
    """Bad command-line input that is not a case-file problem."""


def exit_code(exc) -> int:
    """The exit code of an error that reached the command line, by its class (the one table):
    bad input (:class:`~samara_nlp.core.errors.CaseError`, :class:`InputError`) 2; a computation
    that reached no answer (:class:`~samara_nlp.numerics.errors.NotConvergedError` and its kinds:
    no equilibrium, solver, path, integration, compile) 3."""
    from ..numerics.errors import NotConvergedError

    for cls, code in ((CaseError, EXIT_INPUT), (InputError, EXIT_INPUT), (NotConvergedError, EXIT_NOT_CONVERGED)):
        if isinstance(exc, cls):
            return code
    return EXIT_INPUT


def plain_text(rest: str) -> str:
    """A docstring's reST as the plain text ``--help`` shows: ``literal`` and :role:`target` lose their marks."""
    import re

    text = re.sub(r":\w+:`~?([^`]+)`", r"\1", rest)
    text = re.sub(r"``([^`]+)``", r"\1", text)
    return re.sub(r"\s+", " ", text).strip()


def add_case_arguments(p, *, case_help="case file (YAML)"):
    """The positional CASE and the repeatable --set NAME=VALUE every command takes."""
    p.add_argument("case", help=case_help)
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help='override a parameter or option, e.g. --set mass="0.45 g" (repeatable)')


def reference_dict(case) -> dict:
    return {label: {"source": ref.source, "values": dict(ref.values), **({"note": ref.note} if ref.note else {})}
            for label, ref in case.reference.items()}


def x_units(case, system) -> dict:
    units = {u.name: u.unit for u in case.spec.unknowns}
    return {n: units.get(n, "") for n in system.x_names}


def solution_dict(case, system, sol) -> dict:
    """The JSON contract of ``samara solve --json`` (keep field names stable)."""
    from ..core.names import SCHEMA_VERSION

    return jsonable({
        "schema_version": SCHEMA_VERSION,
        "model": case.model,
        "case": case.name,
        "title": case.title,
        "path": str(case.path) if case.path else None,
        "options": dict(case.options),
        "converged": bool(sol.converged),
        "iterations": int(sol.iterations),
        "residual_norm": sol.residual_norm,
        "tolerance": sol.tolerance,
        "method": sol.method,
        "message": sol.message,
        "x": sol.x,
        "x_units": x_units(case, system),
        "outputs": sol.outputs,
        "parameters": system.parameters(),
        "worst_residuals": [{"name": n, "value": v, "scaled": s} for n, v, s in sol.worst],
        "reference": reference_dict(case),
        # the equilibrium's stability by its model's criterion (eigenvalues of a model with dynamics, the
        # reduced spin-torque slope of a steady one): docs/studies.md "Stability"
        "stable": sol.stable,
        "stability": stability_dict(sol),
        "eigenvalues": None if sol.eigenvalues is None else
        [{"re": float(e.real), "im": float(e.imag)} for e in sol.eigenvalues],
    })


def outputs_table(case, sol) -> str:
    """Computed outputs beside each reference set, with deviations."""
    refs = list(case.reference.values())
    head = ["output", "computed"] + [r.label for r in refs] + [f"dev. {r.label}" for r in refs]
    rows = []
    for name, val in sol.outputs.items():
        vals, devs = [], []
        for r in refs:
            ref = r.values.get(name)
            vals.append(ref)
            devs.append(f"{100 * (val - ref) / ref:+.2f} %" if ref else "")
        rows.append([name, val] + vals + devs)
    text = table(head, rows)
    if refs:
        text += "\n\n" + "\n".join(f"{r.label}: {r.source}" + (f"\n  note: {r.note}" if r.note else "")
                                    for r in refs)
    return text


def stability_dict(sol) -> dict | None:
    """The JSON of a solution's stability: criterion, stable, n_unstable, value (None unconverged)."""
    if not sol.converged:
        return None
    return {"criterion": sol.stability_criterion or "none", "stable": sol.stable, "n_unstable": sol.n_unstable,
            "value": sol.stability_value}


def stability_text(sol, n=6) -> str:
    """The equilibrium's stability (and, with dynamics, its rightmost eigenvalues) for the terminal."""
    ev = sol.eigenvalues
    if ev is None:
        return sol.stability_text()
    head = "stable" if sol.stable else f"UNSTABLE ({sol.n_unstable} eigenvalue(s) with positive real part)"
    shown = ", ".join(f"{e.real:.6g}{e.imag:+.6g}i" if abs(e.imag) > 0 else f"{e.real:.6g}" for e in ev[:n])
    more = f" (and {len(ev) - n} more)" if len(ev) > n else ""
    return f"{head}; eigenvalues [1/s], rightmost first: {shown}{more}"


def user_unit(text, si_unit):
    """(unit, factor from SI) of a value as the user wrote it (``"0.45 g"`` -> ("g", 1000));
    the SI unit where the value has none or pint cannot print it."""
    from ..core.units import Quantity, parse_quantity

    try:
        q = parse_quantity(str(text))
        if q.unitless or not si_unit:
            return si_unit, 1.0
        factor = float(Quantity(1.0, si_unit).to(q.units).magnitude)
        if abs(factor - 1.0) < 1e-12:         # typed in the SI unit ("kg/m^3"): shown as the names write it
            return si_unit, 1.0
        return f"{q.units:~}", factor
    except Exception:       # the value was read already; a unit pint cannot print is shown in SI
        return si_unit, 1.0


def typed_units(case, texts) -> dict:
    """``{parameter: (unit, factor from SI)}`` as the user typed them in ``NAME=...`` options
    (``--grid "span=30 mm:45 mm:10"``, ``--range mass="0.33:0.38 g"``, ``--sd``, ``--design``): the
    first value that carries a unit; parameters typed in SI (or without a unit) are left out."""
    import re

    out = {}
    for text in texts or []:
        name, _, body = str(text).partition("=")
        prm = case.spec.parameter(name.strip())
        if prm is None or not body.strip():
            continue
        for piece in re.split(r"[:,]", body.strip().strip("'\"")):
            unit, factor = user_unit(piece.strip(), prm.unit)
            if unit != prm.unit:
                out[name.strip()] = (unit, factor)
                break
    return out


def shown_unit(case, name, typed=None):
    """(unit, factor from SI) to show parameter ``name`` in: the one typed on the command line
    (``typed``: :func:`typed_units`), else the one the case file writes it in."""
    if typed and name in typed:
        return typed[name]
    prm = case.parameters.get(name)
    si = case.spec.parameter(name).unit if case.spec.parameter(name) is not None else ""
    return user_unit(prm.written, si) if prm is not None else (si, 1.0)


def grid_units(case, texts) -> dict:
    """The unit the user typed for each axis of ``--grid``/``--lhs`` (``"span=30 mm:45 mm:10"`` ->
    ``{"span_m": "mm"}``), by column; axes typed in SI are left out."""
    from ..core.names import column

    return {column(n, case.spec.parameter(n).unit): u for n, (u, _) in typed_units(case, texts).items()}


def load_from_args(args):
    """The case named by ``args.case`` with the ``--set`` overrides applied."""
    from ..core.case import load_case, parse_assignments

    overrides = parse_assignments(getattr(args, "set", None), where="--set")
    return load_case(args.case, overrides=overrides, origin="--set", refuse_unused=True)


def grid_values(text, flag, unit):
    """``START:STOP:N`` or one value, with ``unit`` ("rad" for an angle, "" for a number)."""
    import numpy as np   # here, not at the top: `samara --help` imports every command module
    from ..core.units import UnitError, to_si

    kind = "an angle with its unit, e.g. '60 deg'" if unit else "a number, e.g. 0.3"
    body = str(text).strip()
    parts = [s.strip() for s in body.split(":")]
    from ..core.case import MAX_MAGNITUDE, MIN_MAGNITUDE

    def value(piece):       # 0 or of magnitude 1e-30 ... 1e30, as a case's numbers ('1e-320' was shown as 1e-320)
        v = to_si(piece, unit)[0]
        if v != 0 and not MIN_MAGNITUDE <= abs(v) <= MAX_MAGNITUDE:
            raise CaseError(flag, text, f"{kind}: 0 or of magnitude {MIN_MAGNITUDE:g} to {MAX_MAGNITUDE:g}, not {v:.3g}")
        return v

    try:
        if len(parts) == 1:
            return np.array([value(parts[0])])
        if len(parts) != 3 or not all(parts):
            raise CaseError(flag, text, f"START:STOP:N (e.g. {'30 deg:90 deg:13' if unit else '-0.9:0.9:19'}) or {kind}")
        lo, hi = value(parts[0]), value(parts[1])
    except UnitError as exc:
        raise CaseError(flag, text, f"{kind}; got {exc}") from None
    try:
        n = int(parts[2])
    except ValueError:
        n = 0
    if str(n) != parts[2].lstrip("+") or n < 1:
        raise CaseError(flag, text, f"a whole number of points N >= 1 after the second ':', not {parts[2]!r}")
    from ..core.limits import distinct

    if n == 1 and distinct(lo, hi):
        raise CaseError(flag, text, "N >= 2 when START and STOP differ")
    if n > 1 and not distinct(lo, hi):        # "40 deg:40 deg:3": one point computed and written N times
        raise CaseError(flag, text, f"START and STOP that differ for N = {n} points (START = STOP is one point: N = 1)")
    from ..core.limits import MAX_GRID_POINTS

    if n > MAX_GRID_POINTS:
        raise CaseError(flag, text, f"at most {MAX_GRID_POINTS} points, not N = {n}")
    return np.linspace(lo, hi, n)


def refuse_unicode_digits(argv):
    """Digits are 0-9: Python's int() and float() also read fullwidth, Arabic-Indic and Devanagari
    digits ("--tol １e-8"), which a reader of the command may not see as the number it is.
    An argument that names an existing file is left alone."""
    import os

    for i, a in enumerate(argv):
        value = a.split("=", 1)[1] if a.startswith("--") and "=" in a else a
        bad = next((ch for ch in value if ch.isdigit() and not ch.isascii()), None)
        if bad is not None and not os.path.lexists(value):
            # the option it is the value of, named ("--tol １e-8" said only "１e-8: digits 0-9")
            flag = (a.split("=", 1)[0] + ": " if a.startswith("--") and "=" in a else
                    f"{argv[i - 1]}: " if i and argv[i - 1].startswith("-") and "=" not in argv[i - 1] else "")
            raise InputError(f"{flag}{value}: digits 0-9, not {bad!r} (U+{ord(bad):04X})")
