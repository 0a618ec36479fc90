"""Write samara_nlp/core/unit_table.json: the unit texts a case is likely to use, as pint reduces them.

The table lets a case load without importing pint (0.5-0.8 s; see benchmarks/startup.py);
pint stays the authority, and tests/test_unit_table.py re-derives every row with it.
Rows: every unit written in cases/ and examples/, every unit a model declares, and the
common units below. Run after adding a unit to a case or a model:

    python tools/unit_table.py
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

COMMON = [
    # length, area, volume
    "m", "mm", "cm", "km", "um", "in", "ft", "yd", "mi", "m^2", "mm^2", "cm^2", "in^2", "ft^2", "m^3", "cm^3",
    "in^3", "ft^3",
    # mass, density, mass per area and length
    "kg", "g", "mg", "lb", "oz", "slug", "kg/m^3", "g/cm^3", "slug/ft^3", "lb/ft^3", "kg/m^2", "g/m^2",
    "g/cm^2", "oz/yd^2", "lb/ft^2", "kg/m", "g/m",
    # inertia
    "kg*m^2", "kg m^2", "g*cm^2", "g*mm^2", "kg*mm^2", "slug*ft^2", "slug*ft**2", "lb*ft^2", "lb*in^2",
    # time, rate, angle, angular rate
    "s", "ms", "min", "h", "Hz", "1/s", "/s", "rad", "deg", "degree", "turn", "rad/s", "deg/s", "rpm",
    "1/rad", "/rad", "1/deg", "/deg",
    # speed, acceleration
    "m/s", "mm/s", "cm/s", "km/h", "ft/s", "in/s", "mph", "m/s^2", "ft/s^2", "m/s**2",
    # force, stress, stiffness, torque
    "N", "mN", "kN", "lbf", "ozf", "N/m", "lbf/ft", "lbf/in", "N/mm", "Pa", "kPa", "MPa", "GPa", "psi",
    "lbf/ft^2", "lbf/in^2", "N*m", "N m", "lbf*ft", "kg/(m*s)", "Pa*s", "m^2/s",
    # pure numbers
    "percent", "%",
]


def _yaml_units():
    import yaml

    from samara_nlp.core.units import _VALUE_RE

    found = set()

    def walk(o):
        if isinstance(o, dict):
            for v in o.values():
                walk(v)
        elif isinstance(o, list):
            for v in o:
                walk(v)
        elif isinstance(o, str):
            m = _VALUE_RE.fullmatch(o.strip())
            if m and m["unit"]:
                found.add(m["unit"].strip())

    for folder in ("cases", "examples"):
        for f in sorted((ROOT / folder).rglob("*.yaml")):
            walk(yaml.safe_load(f.read_text()))
    return found


def _model_units():
    from samara_nlp.models import get_model, model_names

    found = set()
    for name in model_names():
        spec = get_model(name)
        for p in list(spec.parameters) + list(getattr(spec, "unknowns", [])):
            if p.unit:
                found.add(p.unit)
    return found


def rows():
    from samara_nlp.core.units import pint_row

    texts = sorted(set(COMMON) | _yaml_units() | _model_units())
    out = {}
    for t in texts:
        row = pint_row(t)
        if row is not None:
            out[t] = row
    return out


def main():
    sys.path.insert(0, str(ROOT))
    import pint

    table = {"written_by": "tools/unit_table.py", "pint": pint.__version__, "units": rows()}
    path = ROOT / "samara_nlp" / "core" / "unit_table.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(table, indent=1, sort_keys=True) + "\n")
    tmp.replace(path)
    print(f"{path.relative_to(ROOT)}: {len(table['units'])} units (pint {pint.__version__})")


if __name__ == "__main__":
    main()
