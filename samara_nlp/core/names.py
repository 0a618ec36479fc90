"""The naming rule of everything the project writes (CSV, parquet, JSON), and
the labels figures draw from it.

The rule (docs/schema.md):

1. A name is ``lower_snake_case`` words (dots join a nested case parameter,
   ``centerbody.weight``); established symbols keep their case
   (``omega_x1_rad_s``, ``aero_force_X_n``).
2. A quantity's name ends in its unit: ``sink_rate_m_s``, ``spin_rate_hz``,
   ``cone_angle_deg``, ``mass_kg`` (:data:`SUFFIXES`). Values are in that
   unit; a parameter's column is its name plus its SI unit (``mass`` ->
   ``mass_kg``, ``wing.span`` -> ``wing.span_m``).
3. A dimensionless quantity has no unit suffix and is a known name:
   :data:`DIMENSIONLESS`, an aerodynamic coefficient (``C_N``,
   ``C_m_wing``), a name whose last word says so (:data:`DIMENSIONLESS_WORDS`:
   ``tip_speed_ratio``, ``form_factor``, ``wake_ratio_3``), or a parameter
   the model declares dimensionless.
4. What is not a quantity (an index, a count, a flag, a text) is one of
   :data:`BOOKKEEPING`. Whether a row is a converged solution is always
   ``converged`` (true/false) with ``reason`` (empty when converged).
5. A long table, whose rows hold several outputs, names the output in a
   column ``output`` and its unit in a column ``unit``; its value columns
   (``computed``, ``reference_value``, ...) are in that unit.
6. Every JSON document carries ``"schema_version": SCHEMA_VERSION`` at its
   top; unknowns are a mapping ``"x": {name: SI value}`` with their units in
   ``"x_units"``, as ``samara solve --json`` has them.

:func:`unit_of` says what unit a name carries (None: the name breaks the
rule); :func:`label` turns a name into an axis label with its unit.
"""
from __future__ import annotations

import re

SCHEMA_VERSION = 1

# unit suffix -> the unit as shown in labels (longest suffixes are tried first)
SUFFIXES = {
    "m": "m", "mm": "mm", "ft": "ft", "px": "px", "m2": "m²", "mm2": "mm²",
    "m_s": "m/s", "ft_s": "ft/s", "m_s2": "m/s²", "mm_s": "mm/s",
    "kg": "kg", "g": "g", "kg_m2": "kg·m²", "kg_per_m2": "kg/m²", "kg_m3": "kg/m³",
    "rad": "rad", "deg": "deg", "rad_s": "rad/s", "deg_s": "deg/s", "hz": "Hz", "rpm": "rpm",
    "per_rad": "1/rad", "per_deg": "1/deg",
    "n": "N", "n_m": "N·m", "n_per_m": "N/m", "n_per_kg": "N/kg", "n_m_s": "N·m·s", "mn": "mN",
    "pa": "Pa", "s": "s", "s2": "s²", "pct": "%", "m2_s5": "m²/s⁵", "per_s": "1/s",
}
_BY_LENGTH = sorted(SUFFIXES, key=lambda s: -len(s))

# dimensionless quantities written without a suffix
DIMENSIONLESS = {
    "cl", "cd", "tip_loss", "mass_fraction", "aspect_ratio", "x_cp", "elasticity", "share",
    "max_chordwise_strain", "min_chordwise_strain", "max_spanwise_strain", "residual_norm", "tolerance",
    "t", "ds", "step_length", "statistic", "p_value", "eta_squared", "omega_squared", "cohens_d", "hedges_g",
    "effect_size", "z", "quantile", "probability", "p_value_below",
    "x1_x", "x1_y", "x1_z", "x2_x", "x2_y", "x2_z",          # unit vectors of a tracked seed's axes
    "weighted_residual", "omega_hat", "rtol", "atol",
    # the spinning airplane's normalised outputs ([spin-airplane]: w = Omega b / 2V, mu = m / rho S b, ...)
    "reduced_spin_rate", "relative_density", "inertia_iz_minus_ix", "inertia_iz_minus_iy", "inertia_ix_minus_iy",
    "wing_stall_extent", "fuselage_apparent_mass", "fuselage_eta", "cusp_test",
}

# not quantities: indices, counts, flags and texts
BOOKKEEPING = {
    "schema_version", "notes", "case_branch", "point", "key", "branch", "step", "label", "stable", "n_unstable", "converged", "reason",
    "iterations", "corrector_iterations", "n_eigenvalues", "method", "message", "case", "model", "title", "path", "file", "output",
    "unit", "parameter", "kind", "rank", "assumed", "provenance", "source", "note", "reference", "root", "strip",
    "chord_node", "frame", "lost", "n", "df", "fold", "df_between", "df_within", "test", "factor", "groups", "grouping", "response", "sample",
    "distribution", "located", "written", "blades", "frames", "frames_used", "frames_lost", "steady_frames",
    "steady_state_reached", "rotation_source", "rotation_harmonic", "rotation_line", "rotation_evidence", "rotation_sense", "coning_reason", "precession_reason",
    "acceptable", "problems", "misfit_test", "done", "rate_outputs", "chi2_limit", "chi2_lower_limit", "residual_limit", "stop_reason", "seed", "design", "solver",
    "requested", "not_converged", "outside_bounds", "impossible_bodies", "complete", "dask", "workers", "points", "failed", "computed",
    "failures", "reused", "inside_bounds", "interrupted", "fit", "free", "region", "summary_input",
    "rows_without_response", "rows_without_factor", "lost_front", "lost_bottom", "stage", "wake_state", "windmill_brake",
    "cd0_bound_violated", "jacobian", "jacobian_evaluations", "rhs_evaluations", "residual_evaluations", "steps",

    "criterion", "settled", "tried", "retried", "recovered", "variant",
    # stability and branch identity (docs/studies.md): the value's unit is the criterion's (1/s for the
    # rightmost eigenvalue, the torque residual's per unit of spin for the spin-torque slope)
    "stability", "stability_criterion", "stability_value", "parent", "on_start_branch", "branch_reason",
    "branches", "n_stable", "n_unknown", "best_sample", "fold_distance", "directions", "direction", "distance",
    "fraction_of_box", "nearest", "accepted", "fold_margin", "sigma_min", "sigma_start", "fold_guard", "floor", "run", "constraint_violation",
    "equilibrium_residual", "iteration", "fold_curves", "second", "cusps", "from_branch_point", "values", "x",
    # long tables (rule 5): values in the unit of the row's output (or response) and `unit`
    "computed", "reference_value", "value", "output_value", "mean", "sd", "measured", "sigma", "row",
}

# the words of names the rule cannot read well from the name alone (units come from the suffix or UNITS)
LABELS = {
    "r_m": "radius r",
    "arm_m": "signed arm from the mass centre",
    "cl": "lift coefficient c_l",
    "cd": "drag coefficient c_d",
    "x_cp": "centre of pressure x_cp / c",
    "tip_loss": "tip-loss factor F",
    "V_N_m_s": "normal velocity V_N",
    "disk_loading_n_m2": "disk loading", "dFy_n_m": "dFy per span", "dFz_n_m": "dFz per span",
    "dT_n_m": "thrust per span dT",
    "V_T_m_s": "tangential velocity V_T",
    "w_cb_m_s": "centerbody interference w_CB",
    "tau_deg": "strip slope tau",
    "thrust_element_n": "element thrust dT",
    "torque_element_n_m": "element torque dQ",
    "spin_torque_slope_n_m_s": "d torque / d spin rate",
    "upflow_m_s": "upflow U_P",
    "inplane_m_s": "in-plane velocity U_T",
    "fps": "frame rate",
    "deviation_pct": "deviation",
}
# where a name's suffix does not give its unit (the seed decelerator's strip loads are per length)
UNITS = {"lift_per_span_n_m": "N/m", "drag_per_span_n_m": "N/m", "fps": "1/s",
         # per unit span and per unit disk area (the suffix rule reads n_m as N·m and n_m2 as m²)
         "dFy_n_m": "N/m", "dFz_n_m": "N/m", "dT_n_m": "N/m", "disk_loading_n_m2": "N/m²"}

# SI units as the models declare them -> suffix
_SI_SUFFIX = {
    "": "", "m": "m", "m/s": "m_s", "m/s^2": "m_s2", "kg": "kg", "rad": "rad", "rad/s": "rad_s", "1/rad": "per_rad",
    "kg/m^3": "kg_m3", "kg/m^2": "kg_per_m2", "kg*m^2": "kg_m2", "Pa": "pa", "N/m": "n_per_m", "N": "n",
    "N*m": "n_m", "s": "s", "Hz": "hz", "1/s": "hz",
}

# the last word of a dimensionless quantity's name (a trailing element index dropped first:
# wake_ratio_3, cl_75): tip_speed_ratio, profile_drag_coefficient, form_factor, implied_cl, ...
DIMENSIONLESS_WORDS = {"coefficient", "ratio", "number", "factor", "fraction", "cl", "cd", "cd0", "loss",
                       "efficiency", "margin", "bound", "strain", "count"}
_INDEX = re.compile(r"_\d+$")
# aerodynamic coefficients (dimensionless by definition): C_N, C_m, C_N_wing_rotational, ...
_COEFFICIENT = re.compile(r"^C_[A-Za-z]{1,2}(_[a-z0-9]+)*$")
_WORD = re.compile(r"^[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)*(\.[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)*)*$")


def suffix_for(si_unit: str) -> str:
    """The name suffix of an SI unit as the models declare them (``"kg/m^3"`` -> ``"kg_m3"``)."""
    if si_unit in _SI_SUFFIX:
        return _SI_SUFFIX[si_unit]
    return re.sub(r"[^a-z0-9]+", "_", si_unit.lower().replace("^", "")).strip("_")


def column(name: str, si_unit: str) -> str:
    """The column of a quantity named ``name`` in SI unit ``si_unit``: ``column("mass", "kg") == "mass_kg"``."""
    suf = suffix_for(si_unit)
    return f"{name}_{suf}" if suf else name


def split(name: str):
    """``(quantity, suffix)``: ``"sink_rate_m_s"`` -> ``("sink_rate", "m_s")``; suffix ``""``
    for a dimensionless or bookkeeping name, None when the name carries no known unit."""
    base = name.rsplit(".", 1)[-1]
    if base in BOOKKEEPING or base in DIMENSIONLESS or _COEFFICIENT.match(base):
        return name, ""
    stem = _INDEX.sub("", base)
    if stem in BOOKKEEPING or stem in DIMENSIONLESS or stem.rsplit("_", 1)[-1] in DIMENSIONLESS_WORDS:
        return name, ""
    # the suffix as written first (V_N_m_s is m/s, not n_m_s, N·m·s), then in any case
    for key in (lambda b: b, str.lower):
        for suf in _BY_LENGTH:
            if key(base).endswith("_" + suf) and len(base) > len(suf) + 1:
                return name[: -len(suf) - 1], suf
    return name, None


def unit_of(name: str, dimensionless=()) -> str | None:
    """The unit a written name carries: ``"m/s"`` for ``sink_rate_m_s``, ``""`` for a
    dimensionless or bookkeeping name (or one listed in ``dimensionless``, e.g. a
    model's dimensionless parameters), None when the name breaks the rule."""
    base = name.rsplit(".", 1)[-1]
    if name in UNITS or base in UNITS:
        return UNITS.get(name, UNITS.get(base))
    if name in dimensionless:
        return ""
    q, suf = split(name)
    if suf is None:
        return None
    return SUFFIXES.get(suf, "") if suf else ""


def follows_rule(name: str, dimensionless=()) -> bool:
    """True when ``name`` is well formed and carries a unit, or is dimensionless or bookkeeping."""
    return bool(_WORD.match(name)) and unit_of(name, dimensionless) is not None


def label(name: str, unit: str | None = None) -> str:
    """An axis label: ``"sink_rate_m_s"`` -> ``"sink rate [m/s]"``; ``unit`` replaces the
    unit shown (the values must have been converted to it)."""
    q, suf = split(name)
    words = LABELS.get(name) or q.replace(".", " ").replace("_", " ")
    base = name.rsplit(".", 1)[-1]
    if base in UNITS and name not in LABELS:        # the words without the suffix the rule misreads
        words = LABELS.get(base) or words
    shown = unit if unit is not None else (UNITS.get(name) or UNITS.get(base) or (SUFFIXES.get(suf, "") if suf else ""))
    return f"{words} [{shown}]" if shown else words


__all__ = ["SCHEMA_VERSION", "SUFFIXES", "DIMENSIONLESS", "BOOKKEEPING", "LABELS", "column", "split", "unit_of",
           "follows_rule", "label", "suffix_for"]
