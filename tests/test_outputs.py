"""Every file the project writes: one naming rule (units in the names, `converged`/`reason`),
`schema_version` in every JSON, and `samara plot` draws every table (docs/schema.md)."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from samara_nlp.core.names import follows_rule, unit_of

from conftest import CASES, run_cli

PRINTED = CASES / "seed001" / "acer_palmatum_printed.yaml"
CONSISTENT = CASES / "seed001" / "acer_palmatum.yaml"
TRAJ = CASES / "seed002" / "rabault_double_wing_seed_drop_example_trajectory.csv"
SUMMARY = CASES / "seed002" / "rabault_double_wing_seed_drops_summary.csv"
FREE_FLIGHT = CASES / "seed002" / "acer_palmatum_free_flight.csv"


def _run(*args, stdout=None):
    res = run_cli(*args)
    assert res.returncode in (0, 3), (args, res.stderr)
    if stdout is not None:
        stdout.write_text(res.stdout)
    return res


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """Run every writer once; {name: path} of what they wrote (stdout JSON saved to files)."""
    d = tmp_path_factory.mktemp("written")
    w = {}

    def out(name):
        w[name] = d / name
        return w[name]

    _run("solve", PRINTED, "--json", "--table", out("solve_table.csv"), stdout=out("solve.json"))
    _run("show", PRINTED, "--json", stdout=out("show.json"))
    _run("continue", PRINTED, "--param", "mass", "--to", "0.40 g", "--out", out("branch.csv"), "--json",
         stdout=out("continue.json"))
    _run("continue", PRINTED, "--param", "span", "--to", "38 mm", "--out", out("branch.parquet"))
    _run("spin", PRINTED, "--range", "20:40 rad/s", "--out", out("spin.csv"))
    _run("roots", PRINTED, "--json", stdout=out("roots.json"))
    _run("sweep", PRINTED, "--grid", "mass=0.30 g:0.34 g:3", "--grid", "span=36 mm:38 mm:2",
         "--out", out("sweep.parquet"), "--json", stdout=out("sweep.json"))
    _run("validate", PRINTED, CONSISTENT, "--out", out("validate.json"), "--json", stdout=out("validate_stdout.json"))
    _run("sensitivity", PRINTED, "--top", "3", "--json", stdout=out("sensitivity.json"))
    rng = ["--range", "mass=0.34:0.36 g", "--sd", "air_density=0.01 kg/m^3"]
    _run("uncertainty", CONSISTENT, *rng, "--samples", "6", "--samples-table", out("samples.csv"), "--json",
         stdout=out("uncertainty.json"))
    _run("uncertainty", CONSISTENT, *rng, "--samples", "3", "--samples-table", out("samples.parquet"))
    _run("optimize", CONSISTENT, "--design", "span=34 mm:40 mm", "--minimize", "sink_rate_m_s", "--json",
         stdout=out("optimize.json"))
    _run("kinematics", TRAJ, "--mass", "2.16 g", "--json", "--series", out("series.csv"), stdout=out("kin.json"))
    drops = d / "drops"
    drops.mkdir()
    for k in range(3):
        (drops / f"drop{k}.csv").write_text(TRAJ.read_text())
    (d / "meta.csv").write_text("file,mass_g\n" + "".join(f"drop{k}.csv,{2 + 0.1 * k}\n" for k in range(3)))
    _run("kinematics", drops, "--meta", d / "meta.csv", "--out", out("drops.csv"), "--json",
         stdout=out("kin_many.json"))
    _run("stats", SUMMARY, "--response", "u", "--by", "mass_g", "--out", out("stats.csv"), "--json",
         stdout=out("stats.json"))
    _run("stats", SUMMARY, "--response", "u", "--by", "mass_g", "--out", out("stats_out.json"))
    _run("fit", CONSISTENT, "--data", FREE_FLIGHT, "--free", "lift_slope_2d", "--json", stdout=out("fit.json"))
    airplane = CASES / "spinning_airplane" / "model_a_tail3.yaml"
    _run("coefficients", airplane, "--alpha", "40 deg:80 deg:3", "--omega=-0.4:0.4:3", "--out", out("rotary.csv"))
    _run("coefficients", airplane, "--alpha", "60 deg", "--omega", "0.3", "--json", stdout=out("rotary.json"))
    _run("simulate", CASES / "samara_drop" / "acer_palmatum.yaml", "--t-end", "0.05 s", "--n-out", "20",
         "--out", out("simulate.parquet"), "--json", stdout=out("simulate.json"))
    _track(d, out)
    return w


def _track(d, out):
    from samara_nlp.drops import render as R

    motion = R.Helix(descent_speed=0.02, spin_rate=4.0, cone=math.radians(20), coning_amplitude=math.radians(4),
                     coning_rate=3.0)
    F, B, _ = R.render(R.Samara(), motion, fps=300, frames=40, scale=5e-4, z_top=0.024)
    R.write_frames(F, d / "front", kind="folder")
    R.write_frames(B, d / "bottom", kind="folder")
    _run("track", "--front", d / "front", "--bottom", d / "bottom", "--fps", "300", "--scale", "0.5 mm",
         "--out", out("track.csv"), "--json", stdout=out("track.json"))


def _tables(written):
    return {k: p for k, p in written.items() if p.suffix in (".csv", ".parquet")}


def _read(path):
    if path.suffix == ".parquet":
        return pd.read_parquet(path)
    first = path.read_text(encoding="utf-8").split("\n", 1)[0]
    return pd.read_csv(path, comment="#" if first.startswith("#") else None)


def _model_dimensionless():
    from samara_nlp.models import get_model, model_names

    out = set()
    for m in model_names():
        spec = get_model(m)
        out |= {p.name for p in spec.parameters if p.unit == ""}
    return out


def _keys(doc, path=""):
    """Every key of a JSON document, with its path; values of mappings keyed by names
    (x, outputs, design, ...) are not field names and are skipped."""
    data_maps = {"x", "x_units", "outputs", "design", "design_units", "start_design", "parameters", "options",
                 "values", "reference", "sd", "ci95", "parameter_units", "start", "recheck", "ipopt", "residuals",
                 "components", "coefficients", "final"}
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield path, k
            if k not in data_maps:
                yield from _keys(v, f"{path}.{k}")
    elif isinstance(doc, list):
        for v in doc[:3]:
            yield from _keys(v, path)


def test_every_writer_ran(written):
    missing = [k for k, p in written.items() if not p.exists() or p.stat().st_size == 0]
    assert not missing
    assert len(_tables(written)) >= 11 and sum(p.suffix == ".json" for p in written.values()) >= 15


def test_every_json_has_schema_version(written):
    for name, p in written.items():
        if p.suffix == ".json":
            doc = json.loads(p.read_text())
            assert isinstance(doc, dict) and doc.get("schema_version") == 1, name
            assert list(doc)[0] == "schema_version", name


def test_every_column_carries_its_unit(written):
    dimless = _model_dimensionless()
    for name, p in _tables(written).items():
        df = _read(p)
        bad = [c for c in df.columns if not follows_rule(str(c), dimless)]
        assert not bad, f"{name}: columns without a unit or a known dimensionless name: {bad}"


def test_every_json_key_follows_the_rule(written):
    dimless = _model_dimensionless()
    for name, p in written.items():
        if p.suffix != ".json":
            continue
        bad = sorted({f"{path}.{k}" for path, k in _keys(json.loads(p.read_text()))
                      if not follows_rule(str(k), dimless) and not _known_field(str(k))})
        assert not bad, f"{name}: {bad}"


def _known_field(k):
    # words of the JSON documents that are neither quantities nor in the bookkeeping list
    return k in {"results", "runs", "branches", "points", "special_points", "roots", "tests", "drops", "samples",
                 "contributions", "linearised", "sampled", "sensitivities", "constraints", "active_constraints",
                 "starts", "worst_residuals", "error_estimate", "value", "scaled", "name", "objective", "sense",
                 "interrupted", "elasticity", "derivative", "change_over_range", "out", "data", "correlation", "ssr", "dof", "s2",
                 "covariance_kind", "mean", "sd", "p5", "p50", "p95", "nominal", "low", "high", "si_value", "si_unit",
                 "formulation", "status", "success", "evaluations", "recheck", "feasible", "active",
                 "d_objective_d_bound", "objective_change_per_percent", "units", "scale_m", "x", "outputs",
                 "kind", "residual_norm", "parameters", "options", "reference", "design", "start_design",
                 "start_objective", "ipopt", "wall_s", "x_units", "design_units", "parameter_units", "sd", "ci95",
                 "tolerance", "response", "fps", "start", "bound", "multiplier", "op", "coefficients",
                 "components", "search", "eigenvalues", "re", "im",
                 "equilibrium", "integrator", "stats", "stages", "final"} or \
        k.startswith("p") and k[1:].isdigit()


@pytest.mark.parametrize("name", ["solve_table.csv", "branch.csv", "branch.parquet", "spin.csv", "sweep.parquet",
                                  "samples.csv", "samples.parquet", "series.csv", "drops.csv", "stats.csv",
                                  "track.csv", "validate.json", "rotary.csv", "simulate.parquet"])
def test_samara_plot_draws_every_table(written, tmp_path, name):
    for suffix in (".png", ".svg") if name in ("branch.csv", "sweep.parquet") else (".png",):
        fig = tmp_path / f"{name}{suffix}"
        res = run_cli("plot", written[name], "--out", fig, "--dpi", "80")
        assert res.returncode == 0, (name, res.stderr)
        assert fig.stat().st_size > 3000


def test_units_on_axes_from_the_names_map(written):
    from samara_nlp.core.names import label
    from samara_nlp.interface.plots import axis

    assert label("sink_rate_m_s") == "sink rate [m/s]"
    assert label("mass_kg") == "mass [kg]"
    v, lab = axis("mass_kg", np.array([3.0e-4, 3.6e-4]))                  # drawn in the unit one types
    assert lab == "mass [g]" and np.allclose(v, [0.30, 0.36])
    v, lab = axis("mass_kg", np.array([3.0e-4]), unit="mg")
    assert lab == "mass [mg]" and np.allclose(v, [300.0])
    assert unit_of("torque_n_m") == "N·m" and unit_of("dT") is None


def test_validate_rows_do_not_change_keys_with_the_labels(written):
    doc = json.loads(written["validate.json"].read_text())
    keys = {tuple(sorted(r)) for r in doc["results"]}
    assert len(keys) == 1 and {"reference", "reference_value", "deviation_pct", "unit"} <= set(next(iter(keys)))
    assert doc["complete"] is True and {r["reference"] for r in doc["results"]} == {"report", "free_flight",
                                                                                   "printed_code"}


def test_sweep_and_samples_say_converged_the_same_way(written):
    sw = pd.read_parquet(written["sweep.parquet"])
    sm = pd.read_csv(written["samples.csv"])
    for df in (sw, sm):
        assert df["converged"].dtype == bool and "reason" in df and "status" not in df
    assert {"mass_kg", "span_m"} <= set(sw.columns) and "mass" not in sw.columns
    assert sm["inside_bounds"].all()


@pytest.mark.parametrize("name, unit", [
    ("V_N_m_s", "m/s"), ("spin_torque_slope_n_m_s", "N·m·s"), ("disk_loading_n_m2", "N/m²"), ("dFy_n_m", "N/m"),
    ("profile.dT_n_m", "N/m"), ("torque_n_m", "N·m"), ("reduced_spin_rate", ""), ("fold", ""),
])
def test_a_name_carries_its_own_unit(name, unit):
    """An audit of the outputs: the suffix rule matched in any case and took the longest suffix, so the
    decelerator's V_N_m_s was N·m·s, a disk loading m² and the controls' loads per span N·m (in the
    metadata and on the plots' axes)."""
    from samara_nlp.core.names import label, unit_of

    assert unit_of(name) == unit
    assert label(name).endswith(f"[{unit}]") if unit else "[" not in label(name)


def test_a_text_table_shows_a_missing_number_as_not_available():
    """sensitivity's text printed 'nan' where its JSON says null."""
    from samara_nlp.interface.tables import fmt

    assert fmt(float("nan")) == "n/a" and fmt(float("inf")) == "inf" and fmt(-float("inf")) == "-inf"
