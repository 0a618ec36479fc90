"""``samara coefficients``: a model's rotary-balance coefficients, without solving anything.

    samara coefficients CASE --alpha "30 deg:90 deg:13" --omega -0.9:0.9:19 [--beta "0 deg"] --out T.parquet
    samara coefficients CASE --alpha "60 deg" --omega 0.3 --json

One row per (alpha, omega_hat): the six coefficients and every component's share, as the
model's rotary balance at zero spin radius would measure them ([spin-airplane] Figs. 7-10).
The JSON of one point is a contract for scripts (``schema_version`` 1)::

    {"schema_version": 1, "model", "case", "alpha_deg", "omega_hat", "beta_deg",
     "coefficients": {"C_N", "C_A", "C_m", "C_l", "C_n", "C_Y"},
     "components": {"wing": {...six...}, "wing_rotational": {...}, ...}}

Exit 0, or 2 on bad input (one line).
"""
from __future__ import annotations

import json
from pathlib import Path

from ...core.errors import CaseError
from ..common import InputError, add_case_arguments, grid_values, load_from_args

SCHEMA_VERSION = 1
SIX = ("C_N", "C_A", "C_m", "C_l", "C_n", "C_Y")
MAX_OMEGA_HAT = 10.0      # |Omega b / 2V|: ten times what rotary balances measure ([spin-airplane] Figs. 7-10)


BLOCK = 4096      # grid points per mapped call (between two a Ctrl-C is seen)


def table(case, alphas, omegas, beta=0.0):
    """The rotary-balance table of ``case`` on the grid (SI angles in, degrees out)."""
    import numpy as np
    import pandas as pd
    hook = case.spec.rotary_coefficients
    if hook is None:
        raise InputError(f"model '{case.model}' has no rotary-balance coefficients (a spinning-airplane model has)")
    fun, p, names = hook(case)
    names = list(names)
    A, W = np.meshgrid(alphas, omegas, indexing="ij")
    a, w = A.ravel(), W.ravel()
    n = a.size
    from ...numerics.interrupt import check as check_stop

    # in blocks, a Ctrl-C checked between them: one mapped call over 160 000 points ran 50 s past it
    tots, comps, maps = [], [], {}
    for lo in range(0, n, BLOCK):
        check_stop()
        m = min(BLOCK, n - lo)
        fm = maps.setdefault(m, fun.map(m))
        t, c = fm(a[lo:lo + m].reshape(1, -1), w[lo:lo + m].reshape(1, -1), np.full((1, m), beta),
                  np.tile(p.reshape(-1, 1), (1, m)))
        tots.append(np.asarray(t, float))
        comps.append(np.asarray(c, float).reshape(len(names), m, 6))   # mapped: 7 x (6 m), point-major columns
    tot = np.concatenate(tots, axis=1)                   # 6 x n
    comp = np.concatenate(comps, axis=1)
    data = {"model": case.model, "case": case.name, "alpha_deg": np.degrees(a), "omega_hat": w,
            "beta_deg": np.degrees(beta)}
    for k, key in enumerate(SIX):
        data[key] = tot[k]
    for c, name in enumerate(names):
        for k, key in enumerate(SIX):
            data[f"{key}_{name}"] = comp[c, :, k]
    return pd.DataFrame(data)


def point_json(df_row, components) -> dict:
    return {
        "schema_version": SCHEMA_VERSION,
        "model": df_row["model"], "case": df_row["case"],
        "alpha_deg": float(df_row["alpha_deg"]), "omega_hat": float(df_row["omega_hat"]),
        "beta_deg": float(df_row["beta_deg"]),
        "coefficients": {k: float(df_row[k]) for k in SIX},
        "components": {c: {k: float(df_row[f"{k}_{c}"]) for k in SIX} for c in components},
    }


def run(args) -> int:
    import numpy as np
    from ..tables import table as text_table

    if args.out:
        from ..outputs import TABLE_SUFFIXES, check_writable

        check_writable(args.out, "--out", TABLE_SUFFIXES)
    alphas = grid_values(args.alpha, "--alpha", "rad")
    omegas = grid_values(args.omega, "--omega", "")
    betas = grid_values(args.beta, "--beta", "rad") if args.beta is not None else [0.0]
    if len(betas) != 1:     # a range was taken and only its first value used
        raise CaseError("--beta", args.beta, "one sideslip angle (run the command once per angle)")
    beta = float(betas[0])
    if np.max(np.abs(omegas)) > MAX_OMEGA_HAT:    # 1e20 gave "coefficients" with exit 0
        raise CaseError("--omega", args.omega, f"reduced spin rates with |omega_hat| <= {MAX_OMEGA_HAT:g} "
                        "(rotary-balance data span |omega_hat| < 1)")
    if abs(beta) > np.pi / 2:
        raise CaseError("--beta", args.beta, "a sideslip angle within -90 deg ... 90 deg")
    if np.max(np.abs(alphas)) > np.pi * (1 + 1e-12):    # the section tables' range: 200 deg gave other
        raise CaseError("--alpha", args.alpha, "angles of attack within -180 deg ... 180 deg (the section "
                        "tables' range; beyond it they are extrapolated, not periodic)")   # coefficients than -160
    from ...core.limits import MAX_GRID_POINTS

    if len(alphas) * len(omegas) > MAX_GRID_POINTS:
        raise CaseError("--alpha", args.alpha, f"at most {MAX_GRID_POINTS} points of --alpha x --omega, "
                        f"not {len(alphas) * len(omegas)}")
    case = load_from_args(args)
    from ...core.case import check_case

    check_case(case)        # the geometry the formulas need, as solve's (an aileron past its end gave numbers)
    if case.spec.rotary_coefficients is None:
        raise InputError(f"{case.where}: model '{case.model}' has no rotary-balance coefficients "
                         "(a spinning-airplane model has)")
    df = table(case, alphas, omegas, beta)
    if not np.all(np.isfinite(df[list(SIX)].to_numpy())):
        raise InputError(f"{case.where}: the coefficients are not finite on this grid (angles beyond the tables?)")
    comps = [c[len("C_N_"):] for c in df.columns if c.startswith("C_N_")]
    if args.out:
        from ..outputs import write_table

        write_table(df, args.out, case=case)               # nothing half-written
    if args.json:
        if len(df) == 1:
            doc = point_json(df.iloc[0], comps)
        else:
            doc = {"schema_version": SCHEMA_VERSION, "model": case.model, "case": case.name,
                   "points": [point_json(r, comps) for _, r in df.iterrows()]}
        print(json.dumps(doc, indent=2))
    elif not args.out:
        cols = ["alpha_deg", "omega_hat"] + list(SIX)
        print(f"{case.model}: {case.name}  ({case.title}), beta = {np.degrees(beta):g} deg")
        print(text_table(cols, df[cols].itertuples(index=False, name=None)))
    if args.out and not args.json:
        print(f"{len(df)} points written to {args.out}")
    return 0


def register(subparsers):
    p = subparsers.add_parser("coefficients", help="rotary-balance coefficients of a spinning-airplane case",
                              description="The six aerodynamic coefficients and every component's share on a grid "
                                          "of angle of attack and reduced spin rate (zero spin radius).")
    add_case_arguments(p)
    p.add_argument("--alpha", required=True, metavar="A|START:STOP:N", help='angle(s) of attack, e.g. "60 deg" or '
                   '"30 deg:90 deg:13"')
    p.add_argument("--omega", required=True, metavar="W|START:STOP:N",
                   help="reduced spin rate(s) omega_hat = Omega b / 2V (right spin > 0), e.g. 0.3 or -0.9:0.9:19")
    p.add_argument("--beta", metavar="ANGLE", help='sideslip, e.g. "5 deg" (default 0)')
    p.add_argument("--out", metavar="T.parquet", help="write the table (.parquet or .csv)")
    p.add_argument("--json", action="store_true", help="print JSON (one point: the stable contract above)")
    p.set_defaults(func=run)
