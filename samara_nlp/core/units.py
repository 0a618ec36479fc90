"""One pint registry for the whole package; units live only at the edges.

Inside the engine every number is SI. Case files and reports convert through
this module, so `"16.5 in"` becomes 0.4191 (m) and `"7 deg"` 0.12217 (rad).

pint is the authority, but importing it and building its registry costs
0.5-0.8 s, more than a seed-001 solve. So :func:`to_si` first looks the two
unit texts up in ``unit_table.json``, a table pint itself wrote
(``tools/unit_table.py``; a test re-derives every row with pint): when both
are there and reduce to the same root units, the factor is theirs. Anything
else (an unknown unit, differing root units, any error) goes to pint, which
then also words the message. ``benchmarks/startup.py`` measures the saving
(``SAMARA_NLP_UNIT_TABLE=off`` sends every conversion to pint).
"""
from __future__ import annotations

import json
import math
import os
import re
import sys
from pathlib import Path

_TABLE_PATH = Path(__file__).with_name("unit_table.json")
_TABLE: dict | None = None


def _table() -> dict:
    """unit text -> {"factor": to root units, "root": {root unit: exponent}, "abbrev": pint's ~ form}."""
    global _TABLE
    if _TABLE is None:
        if os.environ.get("SAMARA_NLP_UNIT_TABLE") == "off":   # every conversion through pint (benchmarks)
            _TABLE = {}
            return _TABLE
        try:
            _TABLE = json.loads(_TABLE_PATH.read_text())["units"]
        except (OSError, ValueError, KeyError):   # no table: every conversion through pint
            _TABLE = {}
    return _TABLE


def _import_pint():
    """pint, imported without its optional dask support (unused here; importing dask costs
    0.17 s of every command's start): a ``None`` in ``sys.modules`` makes pint's
    ``find_spec("dask")`` report it absent, and is removed again at once."""
    blocked = "dask" not in sys.modules
    if blocked:
        sys.modules["dask"] = None
    try:
        import pint
    finally:
        if blocked:
            sys.modules.pop("dask", None)
    return pint


_PINT: dict = {}


def _registry():
    """(pint, its registry), made on first use."""
    if not _PINT:
        pint = _import_pint()
        try:   # pint caches its parsed definitions on disk: 0.07 s instead of 0.45 s for the registry
            ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True, cache_folder=":auto:")
        except Exception:  # an unwritable cache folder: parse the definitions every time
            ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
        _PINT.update(pint=pint, ureg=ureg, Quantity=ureg.Quantity, _ANGLE=ureg.radian)
    return _PINT


def __getattr__(name):
    """``pint``, ``ureg`` and ``Quantity`` are loaded when first asked for."""
    if name in ("pint", "ureg", "Quantity", "_ANGLE"):
        return _registry()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class UnitError(ValueError):
    """A value could not be read as a quantity of the expected kind."""


# A value is one number (an optional exponent) and one unit, nothing else. pint on its own
# would read "0.35 0.4 g" as 0.14 g (adjacent numbers multiply), "3<zero-width space>50 mg"
# as 150 mg (it drops what it does not know), a bare "g" as 1 g and "9**9**9 g" as a power
# tower it then tries to compute; so the text's form is checked first, and pint reads only the
# unit. Limits (documented in docs/limits.md): a value of at most MAX_VALUE_CHARS characters,
# exponents of at most two digits (a number's of three).
MAX_VALUE_CHARS = 100
# digits are ASCII 0-9 only: Python's \\d and float() also read fullwidth, Arabic-Indic and Devanagari
# digits ("３５ g" was 35 g), which a reader of the file may not recognise as the number it is
_NUMBER = r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]{1,3})?"
_NAME = r"(?:[^\W\d]|[%°µμΩ])[\w°µμΩ]*"
_EXP = r"(?:\s*(?:\*\*|\^)\s*[+-]?[0-9]{1,2})?"
_FACTOR = rf"(?:{_NAME}{_EXP})"
_SEP = r"(?:\s*[*/·]\s*|\s+)"
_PRODUCT = rf"{_FACTOR}(?:{_SEP}{_FACTOR})*"
_GROUP = rf"(?:{_FACTOR}|\(\s*{_PRODUCT}\s*\){_EXP})"
_UNIT = rf"(?:(?:1\s*)?/\s*)?{_GROUP}(?:{_SEP}{_GROUP})*"
_VALUE_RE = re.compile(rf"\s*(?P<number>{_NUMBER})\s*(?P<unit>{_UNIT})?\s*")
_NUMBER_RE = re.compile(rf"\s*{_NUMBER}")
# spaces that look like spaces are spaces; every other character outside the form is refused
_SPACES = str.maketrans({"\u00a0": " ", "\u2009": " ", "\u202f": " "})


def _first_stray(text: str) -> str:
    """Where the text leaves the form "NUMBER UNIT": the character and its position."""
    for i, ch in enumerate(text):
        if not ch.isprintable() or ch in "\u200b\u200c\u200d\ufeff\u2060":
            return f"the invisible or control character U+{ord(ch):04X} at position {i + 1}"
        if ch.isdigit() and not ch.isascii():
            return f"the digit {ch!r} (U+{ord(ch):04X}) at position {i + 1}; write digits as 0-9"
        if not (ch.isascii() or ch in "°µμΩ·" or ch.isalpha()):
            return f"the character {ch!r} (U+{ord(ch):04X}) at position {i + 1}" + (
                "; write the minus sign as '-'" if ch in "\u2212\u2013\u2014" else "")
    m = _NUMBER_RE.match(text)
    if m is None:
        if re.match(r"[+-]?(?:nan|inf)", text, re.I):
            return "a finite number is needed"
        return "no number at the start"
    rest = text[m.end():].strip()
    if _NUMBER_RE.match(rest) or re.search(r"(?<![\^*])\b\d", rest):
        return "a second number (write one number and one unit)"
    return "a unit that is not NAME, NAME^N, NAME*NAME or NAME/NAME"


def _split(value) -> tuple[float, str]:
    """A string checked to be one number and at most one unit: (number, unit text)."""
    if len(value) > MAX_VALUE_CHARS:
        raise UnitError(f"a number with a unit of at most {MAX_VALUE_CHARS} characters, "
                        f"not {len(value)} characters ({value[:20]!r}...)")
    text = value.translate(_SPACES).strip()
    if not text:
        raise UnitError("a number with a unit, not an empty string")
    m = _VALUE_RE.fullmatch(text)
    if m is None:
        raise UnitError(f"one number and one unit (e.g. '0.35 g'), not {value!r}: {_first_stray(text)}")
    number = float(m["number"])
    if number == 0.0 and any(ch in "123456789" for ch in m["number"].split("e")[0].split("E")[0]):
        # "1e-400" read as exactly 0 (accepted where 0 is legal; "1e-320" is refused by magnitude)
        raise UnitError(f"a number a float can hold, not {m['number']!r} (below 1e-308: it would be read as 0)")
    unit = (m["unit"] or "").strip()
    if unit[:1] in ("e", "E") and text[m.end("number")] in "eE":  # "3e g": an exponent without digits
        raise UnitError(f"one number and one unit, not {value!r}: an exponent needs its digits (3e2), "
                        "a unit needs a space before it if it starts with e")
    return number, unit


def parse_quantity(value):
    """Read a number or a string such as ``"0.35 g"`` as a pint Quantity.

    A string is one number (``350``, ``3.5e2``, ``.35``) and, optionally, one
    unit (``g``, ``kg/m^3``, ``slug*ft**2``, ``/rad``); anything else (two
    numbers, a bare unit, invisible characters, expressions) is refused."""
    P = _registry()
    pint, ureg, Quantity = P["pint"], P["ureg"], P["Quantity"]
    if isinstance(value, Quantity):
        return value
    if isinstance(value, bool):
        raise UnitError("a number, not a true/false value")
    if isinstance(value, (int, float)):
        try:
            return Quantity(float(value), ureg.dimensionless)
        except OverflowError:
            raise UnitError(f"a finite number, not an integer of {len(str(abs(value)))} digits") from None
    if not isinstance(value, str):
        raise UnitError(f"a number with a unit, not {type(value).__name__}")
    number, unit = _split(value)
    if not unit:
        return Quantity(number, ureg.dimensionless)
    if unit.startswith("/"):
        unit = "1" + unit
    try:
        u = ureg.parse_units(unit)
    except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError) as exc:
        raise UnitError(f"a number with a known unit, not {value!r} ({exc})") from None
    except Exception:  # pint raises several tokenizer errors for junk text
        raise UnitError(f"a number with a unit, not {value!r}") from None
    return Quantity(number, u)




def is_angle(q) -> bool:
    """True when the quantity's unit reduces to radians (deg, rad, turn, ...)."""
    if q.unitless:
        return False
    P = _registry()
    return P["ureg"].get_root_units(q.units)[1] == P["_ANGLE"]


def pint_row(text: str) -> dict | None:
    """The table row pint gives a unit text (None for a unit that is not a pure factor, e.g. degC)."""
    P = _registry()
    ureg = P["ureg"]
    u = ureg.parse_units("1" + text if text.startswith("/") else text)
    factor, root = ureg.get_root_units(u)
    if ureg.Quantity(0.0, u).to_root_units().magnitude != 0.0:   # an offset unit
        return None
    return {"factor": float(factor), "root": {str(k): float(v) for k, v in sorted(root._units.items())},
            "abbrev": "" if u == ureg.dimensionless else f"{u:~}"}


def _from_table(value, unit: str):
    """(SI value, unit as written) when the table settles the conversion; None leaves it to pint."""
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        return None
    if not isinstance(value, str):
        try:
            v = float(value)
        except OverflowError:     # an integer of 400 digits
            raise UnitError(f"a finite number, not an integer of {len(str(abs(value)))} digits") from None
        return (v, "") if unit == "" and math.isfinite(v) else None
    number, text = _split(value)
    if not math.isfinite(number):
        return None
    if not text:
        return (number, "") if unit == "" else None
    table = _table()
    a = table.get(text)
    b = table.get(unit) if unit else {"factor": 1.0, "root": {}}
    if a is None or b is None or a["root"] != b["root"]:
        return None
    return number * a["factor"] / b["factor"], a["abbrev"]


def to_si(value, unit: str, *, what: str = "value") -> tuple[float, str]:
    """Convert ``value`` to the SI unit ``unit``.

    Returns the SI magnitude and the unit text as written (for reports).
    ``unit`` is ``""`` for a dimensionless number, which may then be written
    bare. Any other unit must be written out; an angle must be written as an
    angle (``deg`` or ``rad``), since pint treats angles as dimensionless.
    """
    hit = _from_table(value, unit)
    if hit is not None:
        return hit
    P = _registry()
    pint, ureg = P["pint"], P["ureg"]
    q = parse_quantity(value)
    mag = float(q.magnitude)
    if math.isnan(mag) or math.isinf(mag):
        raise UnitError(f"a finite number, not {value!r}")
    target = ureg.Unit(unit) if unit else ureg.dimensionless
    written = "" if q.units == ureg.dimensionless else f"{q.units:~}"
    if not q.unitless:
        _check_angle_power(q, target, unit, value)
    if unit == "":
        try:
            return float(q.to(ureg.dimensionless).magnitude), written   # "35 percent" -> 0.35
        except pint.errors.DimensionalityError:
            raise UnitError(f"a dimensionless number, not {value!r}") from None
    if q.units == ureg.dimensionless or q.unitless:
        raise UnitError(f"a number with a unit of {_describe(unit)} (e.g. '{mag:g} {unit}'), not a bare number")
    wants_angle = ureg.get_root_units(target)[1] == P["_ANGLE"]
    if wants_angle and not is_angle(q):
        raise UnitError(f"an angle (deg or rad), not {value!r}")
    try:
        si = magnitude_in(q, target)
    except pint.errors.DimensionalityError:
        raise UnitError(f"a quantity of {_describe(unit)} (convertible to {unit}), not {value!r}") from None
    return float(si), written


def _check_angle_power(q, target, unit: str, value) -> None:
    """Refuse a unit whose power of the radian is not the parameter's: pint holds angles
    dimensionless, so ``2 deg`` read as a drag coefficient gave 0.0349 and ``2.7 percent`` a lift
    slope of 0.027 /rad. A frequency for a rotation rate (Hz for rad/s) is the one exception
    (:func:`magnitude_in` counts it as revolutions)."""
    P = _registry()
    ureg = P["ureg"]
    have = dict(ureg.get_root_units(q.units)[1]._units)
    want = dict(ureg.get_root_units(target)[1]._units)
    if have.get("radian", 0) == want.get("radian", 0):
        return
    rate, frequency = {"radian": 1, "second": -1}, {"second": -1}
    if {tuple(sorted(have.items())), tuple(sorted(want.items()))} == {tuple(sorted(rate.items())),
                                                                     tuple(sorted(frequency.items()))}:
        return
    if not unit:
        raise UnitError(f"a dimensionless number, not {value!r}: an angle unit on a number without one")
    raise UnitError(f"a quantity of {_describe(unit)} (convertible to {unit}), not {value!r}: "
                    f"{'an angle unit where none belongs' if have.get('radian', 0) else 'no angle in its unit'}")


def magnitude_in(q, unit) -> float:
    """The magnitude of ``q`` in ``unit``, with one meaning of a frequency written for a rotation
    rate: ``Hz`` (and ``1/s``, ``1/min``) counts revolutions, as the outputs' ``spin_rate_hz``
    do, so 1 Hz is 2 pi rad/s (and 1 rad/s is 1/(2 pi) Hz). pint alone reads 1 Hz as 1 rad/s
    (radians are dimensionless to it), a silent 2 pi error."""
    P = _registry()
    ureg = P["ureg"]
    target = ureg.Unit(unit) if isinstance(unit, str) else unit
    if q.unitless:
        return float(q.to(target).magnitude)
    def root(u):   # compared by their exponents: pint holds radian / second == 1 / second
        return dict(ureg.get_root_units(u)[1]._units)

    rate, frequency = {"radian": 1, "second": -1}, {"second": -1}
    have, want = root(q.units), root(target)
    if have == frequency and want == rate:
        return float(2 * math.pi * q.to("1/s").magnitude * ureg.Quantity(1.0, "rad/s").to(target).magnitude)
    if have == rate and want == frequency:
        return float(q.to("rad/s").magnitude / (2 * math.pi) * ureg.Quantity(1.0, "1/s").to(target).magnitude)
    return float(q.to(target).magnitude)


def _describe(unit: str) -> str:
    P = _registry()
    ureg, angle = P["ureg"], P["_ANGLE"]
    u = ureg.Unit(unit)
    dim = str(u.dimensionality)
    if u.dimensionless:
        root = ureg.get_root_units(u)[1]
        if root == angle:
            return "angle"
        if root == 1 / angle:
            return "per angle (1/rad or 1/deg)"
        return "dimensionless number"
    names = {
        "[length]": "length", "[mass]": "mass", "[time]": "time",
        "[length] / [time]": "speed", "[length] / [time] ** 2": "acceleration",
        "[mass] / [length] ** 3": "density", "[mass] / [length] / [time] ** 2": "pressure (stress)",
        "[length] * [mass] / [time] ** 2": "force", "[mass] / [time] ** 2": "force per length",
        "[length] ** 2 * [mass]": "moment of inertia", "[mass] / [length] ** 2": "mass per area",
        "1 / [time]": "rate",
    }
    return names.get(dim, dim)


def convert(value: float, from_unit: str, to_unit: str) -> float:
    """Convert a magnitude between two units (for reports; Hz counts revolutions, :func:`magnitude_in`)."""
    return magnitude_in(_registry()["Quantity"](value, from_unit), to_unit)
