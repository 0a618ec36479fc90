"""What a new user meets outside the figures (issue 25 items 12, 13, 16): help text, dependencies,
output files that other tools read, log levels."""
import json
import re
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from samara_nlp.interface.cli import parser

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
REST = re.compile(r"``|:(mod|func|class|meth|attr):`")


def test_no_command_help_shows_rest_markup():
    ap = parser()
    commands = ap._subparsers._group_actions[0].choices
    assert "compile" in commands
    for name, p in commands.items():
        text = p.format_help()
        assert not REST.search(text), f"samara {name} --help shows reST markup: {REST.search(text).group(0)!r}"


def test_cryptography_only_in_the_dask_extra():
    deps = PYPROJECT["project"]["dependencies"]
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert not any(d.startswith("cryptography") for d in deps)
    assert any(d.startswith("cryptography") for d in extras["dask"])
    assert any(d.startswith("cryptography") for d in extras["dev"])
    # nothing outside the Dask executor names it
    users = [p.relative_to(ROOT) for top in ("samara_nlp", "models") for p in (ROOT / top).rglob("*.py")
             if "cryptography" in p.read_text(encoding="utf-8")]
    assert users == [Path("samara_nlp/studies/sweep/executors.py")], users


def test_every_figure_in_docs_is_linked():
    """docs/figures holds only figures some page shows."""
    pages = "".join(p.read_text(encoding="utf-8") for p in [ROOT / "README.md", *(ROOT / "docs").glob("*.md")])
    orphans = [str(f.relative_to(ROOT / "docs")) for f in (ROOT / "docs" / "figures").rglob("*.png")
               if str(f.relative_to(ROOT / "docs")) not in pages and f.name not in pages]
    assert not orphans, f"figures no page links: {orphans}"


# ---------------------------------------------------------------------------- 13: log levels, CasADi's messages
def test_log_options_before_or_after_the_command():
    ap = parser("show")
    assert ap.parse_args(["-v", "show", "c.yaml"]).verbose == 1
    assert ap.parse_args(["show", "c.yaml", "-vv"]).verbose == 2
    assert ap.parse_args(["--quiet", "show", "c.yaml"]).quiet is True
    assert ap.parse_args(["show", "c.yaml", "-q"]).quiet is True
    args = ap.parse_args(["show", "c.yaml"])
    assert getattr(args, "verbose", 0) == 0 and not getattr(args, "quiet", False)


def test_casadi_nan_warnings_go_to_the_log_not_the_terminal():
    """CasADi's own 'NaN detected' line is caught on its way to stderr and logged (DEBUG, without its
    time stamp); other text on stderr passes unchanged."""
    import contextlib
    import io

    import casadi as ca

    from samara_nlp.interface.logs import CasadiToLog, configured

    x = ca.SX.sym("x")
    rf = ca.rootfinder("rf", "newton", ca.Function("F", [x], [ca.sqrt(x) - 1]), {"error_on_fail": False})
    raw = io.StringIO()
    with contextlib.redirect_stderr(raw):
        rf(-1.0)
    assert "CasADi - " in raw.getvalue() and "NaN detected" in raw.getvalue()   # what would reach the terminal

    for verbose, shown in ((0, False), (2, True)):
        term = io.StringIO()
        err = CasadiToLog(term)
        with configured(verbose, stream=term), contextlib.redirect_stderr(err):
            rf(-1.0)
            print("samara: a message of the command", file=sys.stderr)
        err.flush()
        text = term.getvalue()
        assert "CasADi - " not in text, text
        assert "samara: a message of the command\n" in text
        assert ("samara: debug: casadi: rf:" in text and "NaN detected" in text) is shown, text


def test_quiet_hides_library_warnings_and_verbose_shows_info():
    import io
    import logging

    from samara_nlp.interface.logs import configured

    log = logging.getLogger("samara_nlp.studies.sweep")
    for kw, want in (({}, ["samara: warning: w"]), ({"quiet": True}, []),
                     ({"verbose": 1}, ["samara: i", "samara: warning: w"])):
        term = io.StringIO()
        with configured(stream=term, **kw):
            log.info("i")
            log.warning("w")
        assert term.getvalue().splitlines() == want, (kw, term.getvalue())
    assert logging.getLogger("samara_nlp").propagate and not logging.getLogger("samara_nlp").handlers


# ---------------------------------------------------------------------------- 12: output files
PRINTED = str(ROOT / "cases" / "seed001" / "acer_palmatum_printed.yaml")


def test_parquet_metadata_round_trips(tmp_path):
    import pandas as pd
    import pyarrow.parquet as pq

    from samara_nlp.core.case import load_case
    from samara_nlp.core.names import SCHEMA_VERSION
    from samara_nlp.core.serialize import TABLE_META_KEY, read_table_meta
    from samara_nlp.interface.outputs import write_table

    case = load_case(PRINTED)
    df = pd.DataFrame({"mass_kg": [3.5e-4, 3.6e-4], "sink_rate_m_s": [1.40, 1.39], "label": ["start", ""]})
    out = tmp_path / "t.parquet"
    write_table(df, out, case=case, display_units={"mass_kg": "g"})
    raw = pq.read_schema(out).metadata[TABLE_META_KEY]
    meta = json.loads(raw)
    assert meta == read_table_meta(out)
    assert meta["schema_version"] == SCHEMA_VERSION and meta["case"] == "acer_palmatum_printed"
    assert meta["model"] == case.model and meta["case_path"].endswith("acer_palmatum_printed.yaml")
    assert meta["units"]["mass_kg"] == "kg" and meta["units"]["sink_rate_m_s"] == "m/s"
    assert meta["display_units"] == {"mass_kg": "g"}
    pd.testing.assert_frame_equal(pd.read_parquet(out), df)        # the data as it was


def test_csv_tables_are_plain_with_a_sidecar(tmp_path):
    """No '#' lines: pandas reads the file as it is; the notes (the tracking CSV's) go to F.csv.json."""
    import pandas as pd

    from samara_nlp.core.serialize import read_table_meta
    from samara_nlp.interface.outputs import write_table

    df = pd.DataFrame({"frame": [0, 1], "t_s": [0.0, 0.01], "x_m": [0.1, np.nan], "lost": [0, 1]})
    out = tmp_path / "track.csv"
    write_table(df, out, header_lines=["one pixel = 0.001 m"])
    assert out.read_text().splitlines()[0] == "frame,t_s,x_m,lost"
    pd.testing.assert_frame_equal(pd.read_csv(out), df)
    assert read_table_meta(out)["notes"] == ["one pixel = 0.001 m"]
    assert (tmp_path / "track.csv.json").is_file()


def test_sweep_writes_csv_and_keeps_the_typed_unit(tmp_path):
    """`sweep --out F.csv` like the other commands; the grid typed in mm stays in mm on the figure."""
    import pandas as pd

    from samara_nlp.core.serialize import read_table_meta
    from samara_nlp.interface.cli import main

    out = tmp_path / "s.csv"
    code = main(["sweep", PRINTED, "--grid", "span=36 mm:38 mm:3", "--out", str(out), "--quiet"])
    assert code == 0
    df = pd.read_csv(out)
    assert len(df) == 3 and df["converged"].all() and np.allclose(df["span_m"], [0.036, 0.037, 0.038])
    meta = read_table_meta(out)
    assert meta["display_units"] == {"span_m": "mm"} and meta["case"] == "acer_palmatum_printed"
    # resumable from the CSV like from a parquet file
    assert main(["sweep", PRINTED, "--grid", "span=36 mm:38 mm:3", "--out", str(out), "--resume", "--quiet",
                 "--json"]) == 0
    from samara_nlp.interface import plots

    fig = tmp_path / "s.png"
    assert main(["plot", str(out), "--out", str(fig)]) == 0
    seen = {}
    real = plots.axis

    def spy(name, values, unit=None):
        v, lab = real(name, values, unit)
        seen[name] = lab
        return v, lab

    import unittest.mock as mock

    with mock.patch.object(plots, "axis", spy):
        plots.plot_table(plots.read_table(out), tmp_path / "s2.png")
    assert seen["span_m"] == "span [mm]"


def test_continuation_in_pounds_is_drawn_in_pounds(tmp_path):
    from samara_nlp.core.serialize import read_table_meta
    from samara_nlp.interface import plots
    from samara_nlp.interface.cli import main

    out = tmp_path / "lb.parquet"
    assert main(["continue", PRINTED, "--param", "mass", "--to", "0.0008 lb", "--out", str(out), "--quiet"]) == 0
    assert read_table_meta(out)["display_units"] == {"mass_kg": "lb"}
    df = plots.read_table(out)
    v, lab = None, None
    token = plots._TYPED.set(df.attrs["samara"]["display_units"])
    try:
        v, lab = plots.axis("mass_kg", df["mass_kg"].to_numpy())
    finally:
        plots._TYPED.reset(token)
    assert lab == "mass [lb]" and np.allclose(v, df["mass_kg"] / 0.45359237)


# ---------------------------------------------------------------------------- 16: a drop video to try
SAMPLE = ROOT / "cases" / "seed002" / "rendered_drop"


def test_the_shipped_sample_drop_is_small_and_tracks_back_to_its_motion(tmp_path, capsys):
    """`samara track` on the shipped rendered videos, then `kinematics`: the prescribed helix comes back
    (descent 20 mm/s, spin 4 Hz, cone 20 deg); the tracking CSV is one pandas.read_csv reads."""
    import pandas as pd

    from samara_nlp.interface.cli import main

    sys.path.insert(0, str(ROOT / "tools"))
    try:
        from render_sample_drop import FPS, MOTION, SCALE
    finally:
        sys.path.remove(str(ROOT / "tools"))
    files = [SAMPLE / "front.avi", SAMPLE / "bottom.avi"]
    assert sum(f.stat().st_size for f in files) < 1_000_000
    out = tmp_path / "drop.csv"
    code = main(["track", "--front", str(files[0]), "--bottom", str(files[1]), "--fps", f"{FPS:g}",
                 "--scale", f"{SCALE * 1e3:g} mm", "--out", str(out), "--quiet"])
    assert code == 0
    df = pd.read_csv(out)
    assert len(df) == 300 and int(df["lost"].sum()) == 0 and {"t_s", "x_m", "y_m", "z_m"} <= set(df.columns)
    capsys.readouterr()
    assert main(["kinematics", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    k = doc                       # one drop: its values at the top level
    assert k["descent_speed_m_s"] == pytest.approx(MOTION["descent_speed"], rel=0.02)
    assert k["rotation_rate_hz"] == pytest.approx(MOTION["spin_rate"], rel=0.005)
    assert k["cone_angle_deg"] == pytest.approx(np.degrees(MOTION["cone"]), abs=2.0)


def test_written_files_get_the_usual_mode(tmp_path):
    """An atomically written output is readable like any file the user makes (umask), not 0600."""
    import os
    import stat

    import pandas as pd

    from samara_nlp.interface.outputs import write_table

    old = os.umask(0o022)
    try:
        write_table(pd.DataFrame({"t_s": [0.0]}), tmp_path / "a.parquet")
        assert stat.S_IMODE(os.stat(tmp_path / "a.parquet").st_mode) == 0o644
    finally:
        os.umask(old)


def test_echoes_keep_the_typed_unit(capsys):
    """`uncertainty --range mass="0.33:0.38 g"` and `optimize --design span="30 mm:45 mm"` echo g and mm,
    not kg and m; a parameter not typed is shown in the case file's unit."""
    from samara_nlp.interface.cli import main

    assert main(["uncertainty", PRINTED, "--range", "mass=0.33:0.38 g", "--samples", "0", "--quiet"]) == 0
    rows = {ln.split()[0]: ln.split() for ln in capsys.readouterr().out.splitlines() if ln.startswith("mass ")}
    assert rows["mass"][2:6] == ["0.35", "0.33", "0.38", "0.0144338"] and rows["mass"][6] == "g"
    from samara_nlp.interface.common import shown_unit, typed_units
    from samara_nlp.core.case import load_case

    case = load_case(PRINTED)
    assert typed_units(case, ["span=30 mm:45 mm", "mass=0.0008 lb"]) == {
        "span": ("mm", pytest.approx(1e3)), "mass": ("lb", pytest.approx(1 / 0.45359237))}
    assert shown_unit(case, "span")[0] == "mm"          # the case file writes 36.8 mm
    assert typed_units(case, ["air_density=1.1:1.3 kg/m^3", "span=0.03 m:0.04 m"]) == {}    # typed in SI
