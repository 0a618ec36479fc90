"""The default figures of `samara plot` (issue 25 item 11): a few panels on a bounded image, units,
zeros and special points marked, distinct colours, stability and branches drawn apart."""
import numpy as np
import pandas as pd
import pytest
from matplotlib.colors import to_hex

from samara_nlp.interface import plots
from samara_nlp.interface.cli import main

MAX_PX = 2600          # a default figure fits a report page at 200 dpi


@pytest.fixture
def figures(monkeypatch):
    """Every figure plot functions save, kept open for inspection (and still written)."""
    kept = []
    real = plots._save

    def save(fig, out, dpi):
        kept.append(fig)
        fig.canvas.draw()
        fig.savefig(out, dpi=dpi or plots.DPI, bbox_inches="tight")
        return out

    monkeypatch.setattr(plots, "_save", save)
    yield kept
    import matplotlib.pyplot as plt
    for f in kept:
        plt.close(f)


def _png_size(path):
    from matplotlib.image import imread

    h, w = imread(path).shape[:2]
    return w, h


def _data_lines(ax):
    return [ln for ln in ax.get_lines() if ln.get_linestyle() not in ("None", "none", "") and len(ln.get_xdata()) > 1
            and not (len(set(np.round(ln.get_ydata(), 12))) == 1 and len(ln.get_xdata()) == 2
                     and ln.get_xdata()[0] in (0, 1) and ln.get_xdata()[1] in (0, 1))]


@pytest.fixture(scope="module")
def branch_csv(tmp_path_factory):
    out = tmp_path_factory.mktemp("branch") / "mass.csv"
    code = main(["continue", "cases/seed001/acer_palmatum_printed.yaml", "--param", "mass", "--to", "0.45 g",
                 "--out", str(out), "--no-progress", "--quiet"])
    assert code == 0 and out.is_file()
    return out


def test_a_wide_trajectory_gives_a_few_panels_on_a_bounded_image(tmp_path, figures):
    """70 columns (states, 20 inflow elements, outputs in two units) -> at most 4 panels, the key ones."""
    t = np.linspace(0.0, 3.0, 301)
    cols = {"t_s": t, "sink_rate_m_s": 1.7 * (1 - np.exp(-3 * t)), "spin_rate_rad_s": 250 * (1 - np.exp(-t)),
            "spin_rate_hz": 250 * (1 - np.exp(-t)) / (2 * np.pi), "cone_angle_rad": 0.3 * np.exp(-t),
            "cone_angle_deg": np.degrees(0.3 * np.exp(-t)), "thrust_n": 3e-3 * (1 - np.exp(-4 * t)),
            "weight_n": np.full_like(t, 3e-3)}
    for k in range(1, 21):
        cols[f"inflow_{k}_m_s"] = 0.1 * k * t
        cols[f"wake_ratio_{k}"] = 0.01 * k * t
    for k in range(22):
        cols[f"extra_{k}_n"] = np.sin(t * (k + 1)) * 1e-3
    df = pd.DataFrame(cols)
    df["stage"] = np.where(t < 0.2, "free_fall", "flip")
    assert df.shape[1] >= 68
    out = plots.plot_table(df, tmp_path / "traj.png")
    w, h = _png_size(out)
    assert w <= MAX_PX and h <= MAX_PX, (w, h)
    fig = figures[-1]
    shown = [ax.get_ylabel() for ax in fig.axes if ax.get_visible() and ax.axison and ax.get_ylabel()]
    assert shown == ["sink rate [m/s]", "spin rate [Hz]", "cone angle [deg]", "thrust [mN]"], shown
    assert all("[s]" in ax.get_xlabel() for ax in fig.axes if ax.axison and ax.get_ylabel() in shown[2:])
    # the change of stage is marked on the panels
    assert any("free fall -> flip" in t.get_text() for t in fig.axes[0].texts)


def test_continuation_with_two_y_columns_draws_both(branch_csv, tmp_path, figures):
    code = main(["plot", str(branch_csv), "--y", "sink_rate_m_s,spin_rate_hz", "--out", str(tmp_path / "b.png")])
    assert code == 0
    fig = figures[-1]
    axes = [ax for ax in fig.axes if ax.get_ylabel()]
    assert [ax.get_ylabel() for ax in axes] == ["sink rate [m/s]", "spin rate [Hz]"]
    for ax in axes:
        assert _data_lines(ax), ax.get_ylabel()
    w, h = _png_size(tmp_path / "b.png")
    assert w <= MAX_PX and h <= MAX_PX


def test_continuation_default_marks_the_fold_and_stability(branch_csv, tmp_path, figures):
    df = pd.read_csv(branch_csv)
    assert (df["label"] == "fold").any() and df["stable"].any() and (~df["stable"]).any()
    plots.plot_table(df, tmp_path / "b.png")
    fig = figures[-1]
    ax = fig.axes[0]
    styles = {ln.get_linestyle() for ln in _data_lines(ax)}
    assert {"-", "--"} <= styles                     # stable solid, unstable dashed
    fold = df.loc[df["label"] == "fold", "mass_kg"].iloc[0] * 1e3
    assert any(t.get_text() == f"fold {fold:.4g} g" for t in ax.texts), [t.get_text() for t in ax.texts]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"spin-stable", "spin-unstable", "fold", "start (the case)"} <= set(legend)
    assert all(ax.get_ylabel().endswith("]") for ax in fig.axes)      # every panel with its unit


def test_spin_curve_marks_its_zeros_and_shows_them_despite_a_dive(tmp_path, figures):
    """A torque curve with equilibria at 30 and 45 rad/s that dives to -100 times their hump near a
    bound: the zeros are marked where the curve crosses (stable where the torque falls) and a panel
    near zero shows them."""
    w = np.linspace(1.0, 51.5, 60)
    q = 1e-8 * (w - 30.0) * (45.0 - w) - 3e-4 * np.exp((w - 51.5) / 0.6)
    df = pd.DataFrame({"spin_rate_rad_s": w, "spin_rate_hz": w / (2 * np.pi), "torque_n_m": q, "label": ""})
    zeros = plots.spin_zeros(w, q)
    assert np.allclose([z for z, _ in zeros], [30.0, 45.0], atol=0.3)
    assert zeros[0][1] > 0 > zeros[1][1]                   # spin-unstable, then spin-stable
    plots.plot_table(df, tmp_path / "spin.png")
    fig = figures[-1]
    assert len(fig.axes) == 2
    near = fig.axes[1]
    lo, hi = near.get_ylim()
    hump = 1e6 * np.max(np.abs(q[(w >= 30) & (w <= 45)]))       # drawn in µN·m
    assert lo < 0 < hi and hi < 5 * hump < 0.1 * 1e6 * np.abs(q).max()
    marks = [ln for ln in near.get_lines() if ln.get_marker() == "o" and len(ln.get_xdata()) == 1]
    assert np.allclose(sorted(float(ln.get_xdata()[0]) for ln in marks), [z for z, _ in zeros])
    faces = {round(float(ln.get_xdata()[0])): ln.get_markerfacecolor() for ln in marks}
    assert to_hex(faces[30]) == "#ffffff" and to_hex(faces[45]) != "#ffffff"
    assert {t.get_text() for t in near.texts} == {f"{z:.4g} rad/s" for z, _ in zeros}


def test_palette_colours_are_distinct():
    for n in (1, 6, 10, 11, 20, 30):
        cols = [to_hex(c) for c in plots.palette(n)]
        assert len(set(cols)) == n


def test_rotary_coefficients_give_each_angle_its_own_colour(tmp_path, figures):
    alphas = np.arange(30.0, 81.0, 5.0)
    w = np.linspace(-0.9, 0.9, 7)
    rows = []
    for a in alphas:
        for o in w:
            r = {"alpha_deg": a, "omega_hat": o, "beta_deg": 0.0}
            for key in plots.ROTARY_ORDER:
                r[key] = np.sin(np.radians(a)) * (1 + o ** 2)
                r[f"{key}_wing"] = r[key]
                r[f"{key}_wing_rotational"] = 0.1 * o
            rows.append(r)
    plots.plot_rotary_coefficients(pd.DataFrame(rows), tmp_path / "rot.png")
    ax = figures[-1].axes[0]
    solid = [to_hex(ln.get_color()) for ln in ax.get_lines() if ln.get_linestyle() == "-" and len(ln.get_xdata()) > 2]
    assert len(solid) == len(alphas) and len(set(solid)) == len(alphas)


def _sweep_table(with_branches=True):
    """Two swept parameters; along mass a lower (stable) and an upper (unstable) branch meet in a fold
    near 0.395 g; one failed point in the middle of the lower branch at the 35 mm span."""
    rows = []
    for span in (0.035, 0.040):
        for m in np.linspace(0.30e-3, 0.45e-3, 16):
            for br, sign in (("lower", -1.0), ("upper", 1.0)):
                ok = m <= 0.395e-3 and not (br == "lower" and span == 0.035 and abs(m - 0.35e-3) < 1e-9)
                v = 1.28 + sign * np.sqrt(max(0.395e-3 - m, 0.0)) * 10 + 5 * (span - 0.035)
                rows.append(dict(point=len(rows), key=f"k{len(rows)}", mass_kg=m, span_m=span, converged=ok,
                                 iterations=3, sink_rate_m_s=v if ok else np.nan,
                                 **({"branch": br if ok else None, "stable": (br == "lower") if ok else None}
                                    if with_branches else {})))
    return pd.DataFrame(rows)


def test_sweep_never_joins_branches_or_across_a_failed_point(tmp_path, figures):
    df = _sweep_table()
    plots.plot_table(df, tmp_path / "sweep.png")
    ax = figures[-1].axes[0]
    lines = _data_lines(ax)
    assert lines
    ok = df[df["converged"]]
    for ln in lines:
        xs, ys = ln.get_xdata(), ln.get_ydata()
        rows = [ok[np.isclose(ok["mass_kg"] * 1e3, x) & np.isclose(ok["sink_rate_m_s"], y)] for x, y in zip(xs, ys)]
        assert all(len(r) == 1 for r in rows)
        assert len({r["branch"].iloc[0] for r in rows}) == 1, "a line joins two branches"
        assert len({r["span_m"].iloc[0] for r in rows}) == 1
        assert not (np.min(xs) < 0.35 < np.max(xs) and rows[0]["span_m"].iloc[0] == 0.035
                    and rows[0]["branch"].iloc[0] == "lower"), "a line crosses the failed point"
        stable = {bool(r["stable"].iloc[0]) for r in rows}
        assert ln.get_linestyle() == ("-" if stable == {True} else "--")
    colours = {}
    for ln in lines:
        r = ok[np.isclose(ok["mass_kg"] * 1e3, ln.get_xdata()[0]) & np.isclose(ok["sink_rate_m_s"], ln.get_ydata()[0])]
        colours.setdefault(r["branch"].iloc[0], set()).add(to_hex(ln.get_color()))
    assert len(colours["lower"]) == 1 and colours["lower"] != colours["upper"]      # coloured by branch
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"branch lower", "branch upper", "stable", "unstable"} <= set(legend)


def test_sweep_without_branch_columns_still_breaks_at_gaps(tmp_path, figures):
    df = _sweep_table(with_branches=False)
    df = df.drop_duplicates(["mass_kg", "span_m"]).reset_index(drop=True)    # one row per grid point
    df["point"] = range(len(df))
    plots.plot_table(df, tmp_path / "sweep.png")
    lines = _data_lines(figures[-1].axes[0])
    pieces = sorted((round(min(ln.get_xdata()), 3), round(max(ln.get_xdata()), 3)) for ln in lines)
    # 35 mm: a hole at the failed 0.35 g; 40 mm: one line; none past the last converged 0.39 g
    assert pieces == [(0.3, 0.34), (0.3, 0.39), (0.36, 0.39)], pieces


def test_branches_get_their_own_colours_and_every_special_point_a_mark(tmp_path, figures):
    """Two branches (the second switched onto at a branch point), a Hopf point on the first: each
    branch its colour, each kind of point its marker in the legend and its parameter value written."""
    p = np.linspace(0.0, 1.0, 11)
    a = pd.DataFrame({"branch": 0, "parameter": "mass", "mass_kg": p * 1e-3, "sink_rate_m_s": 1 + p,
                      "stable": p < 0.55, "label": ""})
    a.loc[0, "label"], a.loc[5, "label"], a.loc[8, "label"] = "start", "hopf", "branch_point"
    b = pd.DataFrame({"branch": 1, "parameter": "mass", "mass_kg": (0.8 + 0.02 * np.arange(6)) * 1e-3,
                      "sink_rate_m_s": 1.8 - 0.1 * np.arange(6), "stable": True, "label": ""})
    plots.plot_table(pd.concat([a, b], ignore_index=True), tmp_path / "b.png")
    ax = figures[-1].axes[0]
    by_colour = {}
    for ln in _data_lines(ax):
        by_colour.setdefault(to_hex(ln.get_color()), set()).update(np.round(ln.get_xdata(), 6))
    assert len(by_colour) == 2
    legend = {t.get_text() for t in ax.get_legend().get_texts()}
    assert {"branch 0", "branch 1", "Hopf", "branch point", "start (the case)", "stable", "unstable"} <= legend
    texts = {t.get_text() for t in ax.texts}
    assert {"Hopf 0.5 g", "branch point 0.8 g"} <= texts, texts


def test_sweep_rows_as_the_sweep_writes_them(tmp_path, figures):
    """The sweep's own columns: `branch` a label ('' where not converged), `parent`, `stable` a nullable
    boolean (NA where not converged). One branch: the colour stays the other parameter's, the legend
    names the branch."""
    df = _sweep_table(with_branches=False).drop_duplicates(["mass_kg", "span_m"]).reset_index(drop=True)
    df["point"] = range(len(df))
    ok = df["converged"].to_numpy()
    df["branch"] = np.where(ok, "A", "")
    df["parent"] = np.where(ok, 0, -1)
    df["stable"] = pd.array([bool(v) if c else pd.NA for v, c in zip(df["sink_rate_m_s"] < 1.2, ok)],
                            dtype="boolean")
    out = tmp_path / "s.parquet"
    df.to_parquet(out)
    plots.plot_table(plots.read_table(out), tmp_path / "s.png")
    ax = [a for a in figures[-1].axes if a.get_legend()][0]
    assert ax.get_legend().get_title().get_text() == "every point on branch A"
    colours = {to_hex(ln.get_color()) for ln in _data_lines(figures[-1].axes[0])}
    assert len(colours) == 2                      # one per span


@pytest.mark.parametrize("meta, warned", [
    ("[1, 2, 3]", "not a table's metadata (a JSON object, got list)"),
    ('{"display_units": [1]}', "metadata 'display_units': a JSON object expected"),
    ('{"display_units": {"sink_rate_m_s": 3}}', "column names mapped to unit strings"),
    ('{"case": 5}', "metadata 'case': a JSON string expected"),
    ('"text"', "not a table's metadata"),
    ("{garbage", "not readable table metadata"),
])
def test_a_sidecar_that_is_not_metadata_is_ignored_with_a_warning(meta, warned, branch_csv, tmp_path, capsys):
    """Another writer's F.csv.json (or a damaged one) was a traceback of plot's; it is left out, and said."""
    import shutil

    table = tmp_path / "m.csv"
    shutil.copy(branch_csv, table)
    (tmp_path / "m.csv.json").write_text(meta, encoding="utf-8")
    assert main(["plot", str(table), "--out", str(tmp_path / "m.png")]) == 0
    err = capsys.readouterr().err
    assert warned in err and "m.csv.json" in err and "Traceback" not in err, err
    assert (tmp_path / "m.png").stat().st_size > 0


@pytest.mark.parametrize("suffix", ["pdf", "svg", "png"])
def test_the_same_figure_is_the_same_file(suffix, branch_csv, tmp_path):
    """PDF and SVG figures differed between runs (their creation dates, SVG's random clip ids)."""
    a, b = tmp_path / f"a.{suffix}", tmp_path / f"b.{suffix}"
    assert main(["plot", str(branch_csv), "--out", str(a)]) == 0
    assert main(["plot", str(branch_csv), "--out", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes()


def _node_table(nc, ns):
    """A fabric mesh as `solve --nodes` writes it: strip by strip, chord node 1 (leading edge) to ns."""
    rows = []
    for j in range(1, nc + 1):
        for k in range(1, ns + 1):
            xi = (k - 1) / (ns - 1)
            rows.append((j, k, -0.06 + 0.12 * xi - 0.005 * j, 0.1 + 0.03 * j - 0.002 * xi, 0.1 + 0.035 * j))
    return pd.DataFrame(rows, columns=["strip", "chord_node", "x1_m", "y1_m", "z1_m"])


def test_a_node_table_draws_one_spanwise_line_per_chord_node_and_the_planform(tmp_path, figures):
    """One line through the nodes in file order was a sawtooth (x1 leading to trailing edge in every strip)."""
    plots.plot_table(_node_table(6, 4), tmp_path / "nodes.png")
    fig = figures[-1]
    plan = [a for a in fig.axes if a.get_xlabel().startswith("y1 [") and a.get_ylabel().startswith("x1 [")]
    assert len(plan) == 1 and plan[0].get_xlabel()[3:] == plan[0].get_ylabel()[3:]     # one unit on both
    coord = [ax for ax in fig.axes if ax.axison and ax.get_ylabel() and ax is not plan[0]]
    assert [ax.get_ylabel().split(" [")[0] for ax in coord] == ["x1", "y1", "z1"]
    for ax in coord:
        lines = _data_lines(ax)
        assert len(lines) == 4                                              # a line per chord node
        assert all(np.all(np.diff(ln.get_xdata()) > 0) for ln in lines)     # each along the span
    assert len(_data_lines(plan[0])) == 4 + 6          # spanwise lines and chord lines
    legend = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert legend == ["1 (leading edge)", "2", "3", "4 (trailing edge)"]


def test_a_node_table_of_many_chord_nodes_gets_a_colourbar(tmp_path, figures):
    plots.plot_table(_node_table(5, 20), tmp_path / "nodes.png")
    labels = [ax.get_ylabel() for ax in figures[-1].axes]
    assert any("1 = leading edge" in lab and "20 = trailing edge" in lab for lab in labels), labels


def _history_table():
    t = np.linspace(0.0, 3.0, 121)
    return pd.DataFrame({"t_s": t, "sink_rate_m_s": 2.0 * (1 - np.exp(-3 * t)),
                         "spin_rate_hz": 5.7 * (1 - np.exp(-2 * t)), "thrust_n": 0.05 * (1 - np.exp(-4 * t))})


def _steady_lines(fig):
    return {ax.get_ylabel(): [ln.get_ydata()[0] for ln in ax.get_lines() if ln.get_linestyle() == "--"]
            for ax in fig.axes if ax.axison and ax.get_ylabel()}


@pytest.mark.parametrize("stable, word", [(True, "stable"), (False, "unstable"), (None, "stability not known")])
def test_a_time_history_draws_the_steady_state_its_metadata_holds(stable, word, tmp_path, figures):
    df = _history_table()
    df.attrs["samara"] = {"steady_state": {"stable": stable, "values": {
        "sink_rate_m_s": 2.0, "spin_rate_hz": 5.7, "thrust_n": 0.05, "cone_angle_deg": 44.0, "t_s": None}}}
    plots.plot_table(df, tmp_path / "sim.png")
    fig = figures[-1]
    lines = _steady_lines(fig)
    assert lines["sink rate [m/s]"] == [2.0] and lines["spin rate [Hz]"] == [5.7]
    assert lines["thrust [mN]"] == [pytest.approx(50.0)]            # in the panel's unit
    legend = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert legend == ["simulation", f"steady state ({word})"]


@pytest.mark.parametrize("meta", [{}, {"steady_state": {"stable": True, "values": {"other_m": 1.0}}}])
def test_a_time_history_without_a_steady_state_plots_as_before(meta, tmp_path, figures):
    df = _history_table()
    df.attrs["samara"] = meta
    plots.plot_table(df, tmp_path / "sim.png")
    fig = figures[-1]
    assert all(v == [] for v in _steady_lines(fig).values())
    assert not any(ax.get_legend() for ax in fig.axes)


def test_simulate_writes_the_steady_state_it_compared_the_run_with_and_plot_draws_it(tmp_path, figures):
    import json

    out = tmp_path / "sim.csv"
    assert main(["simulate", "cases/samara_drop/A41.yaml", "--t-end", "0.3 s", "--n-out", "30", "--out", str(out),
                 "--no-progress"]) == 0
    st = json.loads((tmp_path / "sim.csv.json").read_text())["steady_state"]
    assert st["stable"] is True and "compared" in st["what"]
    v = st["values"]
    # samara solve's equilibrium of A41 (2.05716 m/s, 44.1077 deg), in the table's columns and units
    assert v["sink_rate_m_s"] == pytest.approx(2.05716, rel=1e-5)
    assert v["cone_angle_deg"] == pytest.approx(44.1077, rel=1e-5)
    assert v["cone_angle_rad"] == pytest.approx(np.radians(v["cone_angle_deg"]))
    assert set(v) <= set(pd.read_csv(out).columns) and "t_s" not in v
    plots.plot_table(plots.read_table(out), tmp_path / "sim.png")
    assert _steady_lines(figures[-1])["sink rate [m/s]"] == [pytest.approx(v["sink_rate_m_s"])]


def test_a_steady_state_that_did_not_converge_is_not_written():
    from types import SimpleNamespace

    from samara_nlp.interface.commands.simulate import steady_state_meta

    assert steady_state_meta(None, SimpleNamespace(converged=False), None) is None
    assert steady_state_meta(None, None, None) is None


def test_annuli_behind_the_mass_centre_are_their_own_series(tmp_path, figures):
    """r_m of the annuli behind the mass centre runs back towards the axis: one line through all doubled back."""
    arm = np.array([-0.0157, -0.0073, 0.0011, 0.0095, 0.0179, 0.0263, 0.0347])
    df = pd.DataFrame({"r_m": np.abs(arm), "inflow_m_s": [0.76, 1.19, 1.65, 1.35, 1.21, 1.13, 1.08],
                       "tip_loss": [0.58, 0.58, 0.58, 0.59, 0.61, 0.63, 0.64], "arm_m": arm})
    plots.plot_table(df, tmp_path / "tab.png")
    fig = figures[-1]
    panels = [ax for ax in fig.axes if ax.axison and ax.get_ylabel()]
    assert [ax.get_ylabel() for ax in panels] == ["inflow [m/s]", "tip-loss factor F"]     # no arm panel
    for ax in panels:
        lines = _data_lines(ax)
        assert len(lines) == 2 and all(np.all(np.diff(ln.get_xdata()) > 0) for ln in lines)
    legend = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert legend == ["behind the mass centre", "ahead of it"]


def test_the_drop_profile_table_carries_the_signed_arm(tmp_path):
    out = tmp_path / "tab.csv"
    assert main(["solve", "cases/samara_drop/A41.yaml", "--table", str(out), "--quiet"]) == 0
    df = pd.read_csv(out)
    assert list(df.columns) == ["r_m", "dT_bet_n", "dT_momentum_n", "tip_loss", "inflow_m_s", "wake_ratio", "arm_m"]
    behind = df["arm_m"] < 0
    assert behind.iloc[:2].all() and not behind.iloc[2:].any()          # A41's first two annuli
    assert np.allclose(df["r_m"][behind], -df["arm_m"][behind])          # wholly behind: r = |arm|


def test_plot_alpha_names_each_angle_once():
    """--alpha '50 deg,50 deg' drew the angle twice, exit 0 (other list options refuse a repeat)."""
    import pandas as pd

    from samara_nlp.interface.commands.plot import _alphas
    from samara_nlp.interface.common import InputError

    df = pd.DataFrame({"alpha_deg": [40.0, 50.0, 60.0], "omega_hat": [0.1, 0.1, 0.1]})
    assert len(_alphas(df, "50 deg,60 deg", "t.csv")) == 2
    with pytest.raises(InputError, match="each angle once"):
        _alphas(df, "50 deg,50 deg", "t.csv")
