"""Drops ([samara-dyn]): the Rabault example, smoothing and spectra on
synthetic data, the render -> track -> kinematics loop, statistics, and
the commands' bad-input contract."""
import json
import math
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from samara_nlp.interface.cli import main
from samara_nlp.drops import analyse, read_trajectory
from samara_nlp.drops import render as R
from samara_nlp.drops.io import DropDataError
from samara_nlp.interface.outputs import write_table
from samara_nlp.drops.kinematics import GRAVITY, kalman_smooth, spectral_peak
from samara_nlp.drops.statistics import Data, anova, compare, t_test
from samara_nlp.drops.tracking import orientation, track

DATA = Path(__file__).resolve().parents[1] / "cases" / "seed002"      # copies of shared/data (sources in their headers)
RABAULT = DATA / "rabault_double_wing_seed_drop_example_trajectory.csv"
SUMMARY = DATA / "rabault_double_wing_seed_drops_summary.csv"
needs_data = pytest.mark.skipif(not RABAULT.exists(), reason="shared data not present")


# ---------------------------------------------------------------------------- Rabault example
@needs_data
def test_rabault_example_speed_and_rotation_within_2_percent_of_the_source():
    k = analyse(read_trajectory(RABAULT), 2.16e-3).values
    assert k["descent_speed_m_s"] == pytest.approx(0.159334, rel=0.02)
    assert k["rotation_rate_hz"] == pytest.approx(1.8926, rel=0.02)
    assert k["rotation_harmonic"] == 2 and k["rotation_source"] == "tips labelled by position"
    assert k["rotation_line"].startswith("extent of the tips") and "agree" in k["rotation_evidence"]
    assert k["rotation_sense"].startswith("not observed")
    assert k["transition_time_s"] is None          # the stored record is the steady part
    assert k["frames_used"] == 77
    # steady descent: thrust carries the weight to within the acceleration's uncertainty
    assert k["thrust_n"] == pytest.approx(2.16e-3 * GRAVITY, abs=3 * k["thrust_sd_n"] + 1e-5)


@needs_data
def test_rabault_source_speed_divides_by_the_number_of_rows():
    """The source's u = (y0 - y_end) * 30 / N / 1000 with N = 77 is the number
    of rows (frames), not of intervals (76): measured, the formula with the
    file's rows reproduces the stored value."""
    df = pd.read_csv(RABAULT, comment="#")
    y = df["y_seed_mm"].to_numpy()
    assert len(df) == 77
    assert (y[0] - y[-1]) * 30 / len(df) / 1000 == pytest.approx(0.159334, abs=5e-7)
    chord = (y[0] - y[-1]) / 1000 / (df["t_s"].iloc[-1] - df["t_s"].iloc[0])
    assert chord == pytest.approx(0.159334 * 77 / 76, rel=2e-4)


# ---------------------------------------------------------------------------- rotation: which line
def _old_halving_rule(t, table):
    """The rule before issue 28: the strongest line of the tips' own offsets, halved."""
    offs = [(table[f"x_tip{j}_px"] - table["x_seed_px"]).to_numpy(float) for j in (1, 2)]
    return spectral_peak(t, offs).frequency_hz / 2


# an unfolded seed whose tracked point sits 12 mm off the wings' midpoint (the pod),
# so each tip's once-per-revolution line is the stronger, as in 118 of the study's 280
# unfolded drops; a folded (psi = 35 deg) one whose extent line dominates
@pytest.mark.parametrize("kind, fold_deg, pod_mm, spin_hz, old_fails", [
    ("unfolded", 0.0, 12.0, 1.3, True), ("folded", 35.0, 3.0, 0.6, False)])
def test_rendered_double_wing_drops_rotation_from_the_right_line(kind, fold_deg, pod_mm, spin_hz, old_fails, tmp_path):
    seed = R.Samara(span=0.03, root_chord=0.0056, max_chord=0.008, nut_radius=0.003, pitch=0.0)
    motion = R.Helix(descent_speed=0.12, spin_rate=spin_hz, root_radius=0.0, cone=0.0, coning_amplitude=0.0)
    tab = R.double_wing_side_tracks(seed, motion, fps=30.0, frames=120, scale=0.8e-3, fold=math.radians(fold_deg),
                                    pod_offset=pod_mm * 1e-3, noise_px=0.3)
    p = tmp_path / f"{kind}.csv"
    tab.to_csv(p, index=False)
    k = analyse(read_trajectory(p), 2e-3).values
    old = _old_halving_rule(tab["t_s"].to_numpy(), tab)
    assert (abs(old / spin_hz - 0.5) < 0.05) is old_fails      # the case the old rule reads at half the rate
    assert k["rotation_rate_hz"] == pytest.approx(spin_hz, rel=0.01)
    assert k["rotation_source"] == "tips labelled by position" and k["rotation_harmonic"] == 2
    assert "agree" in k["rotation_evidence"]
    assert k["descent_speed_m_s"] == pytest.approx(0.12, rel=0.01)


RABAULT_DIR = os.environ.get("SAMARA_RABAULT_DIR")
RABAULT_ARCHIVE = Path(__file__).resolve().parent / "data" / "rabault_study_drops.tar.xz"


@pytest.fixture(scope="module")
def rabault_study(tmp_path_factory):
    """Every drop of the study, analysed: the shipped copy (tests/data, its
    README names the source), or SAMARA_RABAULT_DIR (the folder of the
    study's all_results_experiments.pkl, or of trajectory tables with
    meta.csv); benchmarks/rabault_drops.py reads and measures."""
    import importlib.util
    import tarfile

    folder = RABAULT_DIR
    if not folder:
        out = tmp_path_factory.mktemp("rabault")
        with tarfile.open(RABAULT_ARCHIVE) as tar:
            if hasattr(tarfile, "data_filter"):          # Python >= 3.11.4 / 3.10.12
                tar.extractall(out, filter="data")
            else:
                tar.extractall(out)
        folder = out / "rabault_study_drops"
    spec = importlib.util.spec_from_file_location("rabault_drops", Path(__file__).resolve().parents[1] / "benchmarks"
                                                  / "rabault_drops.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    drops = mod.load_study(folder)
    assert len(drops) == 448 or RABAULT_DIR, len(drops)
    return mod, mod.measure(drops)


def test_kinematics_on_the_study_drops_against_the_study_own_values(rabault_study):
    """Issue 28's done-when, on the real unfolded and folded drops: descent
    median error < 2 %, p90 < 5 %; rotation median < 2 % and at least 95 %
    of the drops within 10 % of the study's f_mean (a drop without a rate
    counts as a miss), for each fold angle present."""
    mod, res = rabault_study
    s = mod.summary(res)
    print("\n", s)
    assert s["u_median_pct"] < 2 and s["u_p90_pct"] < 5
    assert s["f_median_pct"] < 2 and s["f_within_10pct"] >= 0.95
    for psi, g in res.groupby("psi_deg"):                   # unfolded (0) and folded (35) alike
        gs = mod.summary(g)
        assert gs["f_within_10pct"] >= 0.95, (psi, gs)
        assert gs["u_p90_pct"] < 5, (psi, gs)


# ---------------------------------------------------------------------------- smoothing and spectra
def _terminal_fall(V=1.0, fps=500.0, T=1.2, noise=2e-4, wobble=0.0, spin=10.0, seed=0):
    t = np.arange(int(T * fps)) / fps
    z = -(V ** 2 / GRAVITY) * np.log(np.cosh(GRAVITY * t / V))        # v = V tanh(g t / V): a(0) = g
    z = z + wobble * np.sin(2 * np.pi * spin * t)
    v = V * np.tanh(GRAVITY * t / V)
    return t, z + np.random.default_rng(seed).normal(0, noise, t.size), v


def test_kalman_smoother_recovers_speed_and_noise_on_noisy_synthetic_fall():
    t, z, v = _terminal_fall(noise=2e-4)
    sm = kalman_smooth(t, z)
    err = -sm.v - v
    fd = np.diff(z) * 500 - 0.5 * (v[1:] + v[:-1])
    assert math.sqrt(sm.r) == pytest.approx(2e-4, rel=0.15)           # noise level by maximum likelihood
    assert np.sqrt(np.mean(err ** 2)) < 0.1 * np.sqrt(np.mean(fd ** 2))  # 10x better than differences
    assert np.mean(np.abs(err) < 3 * sm.v_sd) > 0.9                     # honest uncertainties
    assert -sm.a[5] == pytest.approx(GRAVITY, rel=0.1)                  # free fall at the start


def test_missing_heights_are_not_invented_but_bridged_with_uncertainty():
    t, z, v = _terminal_fall(noise=1e-4)
    z[300:320] = np.nan
    sm = kalman_smooth(t, z)
    assert np.all(sm.z_sd[305:315] > sm.z_sd[100])
    assert np.all(np.abs(-sm.v[300:320] - v[300:320]) < 0.02)


@pytest.mark.parametrize("f_true", [3.37, 7.9123])
def test_spectral_peak_interpolates_between_bins(f_true):
    fs, n = 100.0, 256                                   # bins of 0.39 Hz
    t = np.arange(n) / fs
    x = np.sin(2 * np.pi * f_true * t + 0.4) + 0.1 * np.random.default_rng(1).normal(size=n)
    pk = spectral_peak(t, [x])
    assert abs(pk.frequency_hz - f_true) < 0.02 * pk.resolution_hz
    assert pk.sd_hz < 0.05 * pk.resolution_hz
    xg = x.copy()
    xg[::7] = np.nan                                     # gaps: Lomb-Scargle, same answer
    assert spectral_peak(t, [xg]).frequency_hz == pytest.approx(f_true, abs=0.02 * pk.resolution_hz)
    assert spectral_peak(t, [np.random.default_rng(2).normal(size=n)]) is None   # noise has no peak


@pytest.mark.parametrize("n, complex_signal", [(77, False), (1000, False), (1000, True)])
def test_noise_alone_rarely_gives_a_line_however_long_the_record(n, complex_signal):
    """10 x the median alone: pure noise gave a precise rate in 7 of 10 records of 1000 frames. With the
    threshold that grows with the frequencies searched, at most 2 % of 200 noise records (0.1-0.8 %
    expected), while a line of 1.5 (77 frames) or 0.25 (1000 frames) times the noise is still found."""
    rng = np.random.default_rng(7)
    t = np.arange(n) / 30.0

    def noise():
        return np.exp(1j * rng.uniform(0, 2 * np.pi, n)) if complex_signal else rng.normal(size=n)

    hits = sum(spectral_peak(t, [noise()], complex_signal=complex_signal) is not None for _ in range(200))
    assert hits <= 4, hits
    line = (np.exp(2j * np.pi * 3.1 * t) if complex_signal else np.sin(2 * np.pi * 3.1 * t)) * (1.5 if n < 100 else 0.25)
    pk = spectral_peak(t, [line + noise()], complex_signal=complex_signal)
    assert pk is not None and pk.frequency_hz == pytest.approx(3.1, abs=pk.resolution_hz / 4)


def _held_and_landed(hold=0.0, rest=0.0, fps=500.0):
    from samara_nlp.drops.io import Trajectory

    t, z, _ = _terminal_fall(V=1.0, fps=fps, T=1.2, noise=2e-4)
    rng = np.random.default_rng(3)
    n0, n1 = int(hold * fps), int(rest * fps)
    z = np.concatenate([z[0] + rng.normal(0, 2e-4, n0), z, z[-1] + rng.normal(0, 2e-4, n1)])
    return Trajectory(path="synthetic", t=np.arange(z.size) / fps, height=z)


@pytest.mark.parametrize("hold, rest", [(0.0, 0.4), (0.3, 0.0), (0.3, 0.4)])
def test_frames_at_rest_before_release_or_after_landing_are_left_out(hold, rest, caplog):
    """On the floor the seed's rest was taken for the steady descent (0.0001 m/s for 1.0, exit 0); a
    seed held before its release counted in the transition time (0.50 s for 0.21)."""
    clean = analyse(_held_and_landed(), None).values
    k = analyse(_held_and_landed(hold, rest), None).values
    assert k["descent_speed_m_s"] == pytest.approx(clean["descent_speed_m_s"], rel=2e-3)
    assert k["transition_time_s"] == pytest.approx(clean["transition_time_s"], abs=0.01)
    assert (k["rest_before_release_s"] or 0) == pytest.approx(hold, abs=0.01)
    assert (k["rest_after_landing_s"] or 0) == pytest.approx(rest, abs=0.02)
    assert clean["rest_before_release_s"] is None and clean["rest_after_landing_s"] is None
    assert "at rest" in caplog.text


def test_a_spin_harmonic_folded_back_by_the_frame_rate_is_not_coning():
    """500 frames/s, a 40 Hz spin: its 10th harmonic shows at 100 Hz in the elevation (was coning)."""
    from samara_nlp.drops.io import Trajectory

    fps, n = 500.0, 1000
    t = np.arange(n) / fps
    rng = np.random.default_rng(5)
    alpha = 2 * np.pi * 40.0 * t
    beta = np.radians(15) + 0.02 * np.cos(2 * np.pi * 400.0 * t) + rng.normal(0, 1e-3, n)
    tr = Trajectory(path="synthetic", t=t, height=-0.3 * t + rng.normal(0, 1e-5, n), alpha=alpha, beta=beta)
    k = analyse(tr, None).values
    assert k["rotation_rate_hz"] == pytest.approx(40.0, rel=1e-3)
    assert k["coning_rate_hz"] is None and "harmonic 10" in k["coning_reason"] and "folded" in k["coning_reason"]


def test_the_rotation_rate_uncertainty_from_orientation_is_honest():
    """40 synthetic drops (500 frames/s, 1 s, 20 rev/s, 5 deg azimuth noise): the windowed peak's Cramer-Rao
    bound was 2.4 times below its scatter (the truth within 2 sd in 60 %); the phase slope's error is its
    scatter, and the estimate closer."""
    from samara_nlp.drops.io import Trajectory

    rng = np.random.default_rng(11)
    fps, n = 500.0, 500
    t = np.arange(n) / fps
    err, sd = [], []
    for _ in range(40):
        a = np.mod(2 * np.pi * 20.0 * t + rng.uniform(0, 6) + rng.normal(0, np.radians(5), n), np.pi)
        b = np.radians(20) + rng.normal(0, np.radians(1), n)
        tr = Trajectory(path="synthetic", t=t, height=-1.0 * t + rng.normal(0, 1e-3, n), alpha=a, beta=b)
        k = analyse(tr, None).values
        err.append(k["rotation_rate_hz"] - 20.0)
        sd.append(k["rotation_rate_sd_hz"])
    err, sd = np.array(err), np.array(sd)
    assert 0.7 < err.std(ddof=1) / np.median(sd) < 1.4
    assert np.mean(np.abs(err) <= 2 * sd) >= 0.85
    assert err.std(ddof=1) < 2.6e-3                     # the windowed peak alone: 3.2e-3


def test_transition_regions_on_synthetic_free_fall_with_spin_wobble(tmp_path):
    V, spin = 1.0, 10.0
    t, z, _ = _terminal_fall(V=V, wobble=3e-4, spin=spin, noise=1e-4)
    # tips followed physically (harmonic 1), 2 blades
    phase = 2 * np.pi * spin * t
    df = pd.DataFrame({"t_s": t, "z_mm": z * 1e3, "x_mm": 0.5 * np.cos(phase),
                       "x_tip1_mm": 12 * np.cos(phase), "x_tip2_mm": -12 * np.cos(phase)})
    p = tmp_path / "fall.csv"
    df.to_csv(p, index=False)
    k = analyse(read_trajectory(p), 0.3e-3).values
    t_true = V / GRAVITY * np.arccosh(1 / np.sqrt(0.02))          # a = g sech^2 reaches 0.02 g
    assert k["transition_time_s"] == pytest.approx(t_true, abs=0.5 / spin + 0.02)
    assert k["free_fall_end_s"] == pytest.approx(V / GRAVITY * np.arccosh(np.sqrt(2)), abs=0.5 / spin + 0.02)
    assert k["descent_speed_m_s"] == pytest.approx(V, rel=0.01)
    assert k["rotation_rate_hz"] == pytest.approx(spin, rel=0.005)
    # the tracks are followed (they cross); the rate comes from their extent, which repeats
    # every half revolution whatever the labels, confirmed by the once-per-revolution mean offset
    assert k["rotation_source"] == "tips followed" and k["rotation_harmonic"] == 2
    assert "agree" in k["rotation_evidence"]
    assert k["precession_radius_m"] == pytest.approx(0.5e-3, rel=0.05)


def test_reader_conventions_frame_column_pixels_and_depth(tmp_path):
    """frame + fps, a depth-positive vertical in px with a scale, tips labelled by position, 3 blades."""
    fps, f_rot, n = 200.0, 5.0, 400
    t = np.arange(n) / fps
    depth_px = 40 + 0.05 / 1e-4 * t                                 # 0.05 m/s, 0.1 mm per px
    ph = 2 * np.pi * f_rot * t
    tips = np.stack([np.cos(ph + 2 * np.pi * j / 3) for j in range(3)])
    srt = np.sort(tips, axis=0)                                     # labelled by position
    df = pd.DataFrame({"frame": np.arange(n), "y_px": depth_px, "x_px": 100 + 0 * t,
                       **{f"x_tip{j + 1}_px": 100 + 30 * srt[j] for j in range(3)}})
    p = tmp_path / "tri.csv"
    df.to_csv(p, index=False)
    with pytest.raises(DropDataError, match="fps"):
        read_trajectory(p)
    with pytest.raises(DropDataError, match="calibrated"):
        read_trajectory(p, fps=fps)
    tr = read_trajectory(p, fps=fps, scale=1e-4)
    k = analyse(tr, None).values
    assert k["descent_speed_m_s"] == pytest.approx(0.05, rel=1e-3)
    # a symmetric three-bladed seed: the tips' extent repeats every sixth of a revolution
    assert k["rotation_harmonic"] == 6 and k["rotation_rate_hz"] == pytest.approx(f_rot, rel=0.005)
    assert k["rotation_source"] == "tips labelled by position"
    assert k["thrust_n"] is None


@pytest.mark.parametrize("coning_hz, duration_s, expect", [
    (3.0, 1.5, "rate"), (8.0, 1.5, "spin harmonic"), (3.0, 0.8, "cycles")])
def test_coning_rate_only_with_enough_cycles_and_off_the_spin_harmonics(coning_hz, duration_s, expect, tmp_path):
    """Elevation wobbling at 3 Hz on a 4 Hz spin: a coning rate; at 8 Hz (twice
    the spin, what a wing's projection makes): none, a spin harmonic; 2.4
    cycles in the record: none, too few cycles."""
    fps, spin = 300.0, 4.0
    t = np.arange(int(duration_s * fps)) / fps
    rng = np.random.default_rng(5)
    a = np.mod(2 * np.pi * spin * t + 0.3, np.pi)                       # undirected, as track writes it
    b = np.radians(20 + 4 * np.sin(2 * np.pi * coning_hz * t)) + rng.normal(0, 0.003, t.size)
    b = np.where(np.mod(np.floor((2 * np.pi * spin * t + 0.3) / np.pi), 2) == 0, b, -b)   # the undirected fits' flips
    df = pd.DataFrame({"t_s": t, "z_m": -0.02 * t + rng.normal(0, 1e-5, t.size), "x_m": 0 * t, "y_m": 0 * t,
                       "alpha_rad": a, "beta_rad": b})
    p = tmp_path / "cone.csv"
    df.to_csv(p, index=False)
    k = analyse(read_trajectory(p), None).values
    assert k["rotation_rate_hz"] == pytest.approx(spin, rel=1e-3)
    assert k["cone_angle_deg"] == pytest.approx(20.0, abs=0.5)
    if expect == "rate":
        assert k["coning_rate_hz"] == pytest.approx(coning_hz, rel=0.02) and k["coning_reason"] is None
    else:
        assert k["coning_rate_hz"] is None and expect in k["coning_reason"]


# ---------------------------------------------------------------------------- geometry of the two views
def test_alpha_beta_from_two_views_invert_the_projection():
    rng = np.random.default_rng(3)
    a = rng.uniform(0.35, np.pi - 0.35, 50)
    b = rng.uniform(-1.2, 1.2, 50)
    x1 = np.stack([np.cos(b) * np.cos(a), np.cos(b) * np.sin(a), np.sin(b)], -1)
    theta_b = np.arctan2(x1[:, 1], x1[:, 0]) % np.pi
    theta_f = np.arctan2(x1[:, 2], x1[:, 1]) % np.pi              # front view: the (y, z) plane
    alpha, beta, e1, e2 = orientation(theta_b, theta_f)
    np.testing.assert_allclose(alpha, a, atol=1e-12)
    np.testing.assert_allclose(beta, b, atol=1e-12)
    np.testing.assert_allclose(np.abs(np.sum(e1 * x1, -1)), 1, atol=1e-12)
    np.testing.assert_allclose(np.sum(e1 * e2, -1), 0, atol=1e-12)


# ---------------------------------------------------------------------------- the closed loop
@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    d = tmp_path_factory.mktemp("drop")
    seed = R.Samara()
    motion = R.Helix(descent_speed=0.02, spin_rate=4.0, cone=math.radians(20), coning_amplitude=math.radians(4),
                     coning_rate=3.0)
    F, B, truth = R.render(seed, motion, fps=300, frames=420, scale=5e-4, z_top=0.024)
    R.write_frames(F, d / "front", kind="folder")
    R.write_frames(B, d / "bottom.avi", kind="video", fps=300)
    return d, seed, motion, truth


def test_render_track_kinematics_recovers_descent_spin_and_coning(rendered):
    d, seed, motion, truth = rendered
    df = track(d / "front", d / "bottom.avi", fps=300, scale=5e-4, progress=False)
    # the seed leaves the front view at the bottom in the last frames: flagged, not invented
    assert df["lost"].iloc[-1] == 1 and df["lost"].iloc[:300].sum() == 0
    assert df.loc[df["lost_front"] == 1, "z_m"].isna().all()
    write_table(df, d / "traj.csv")
    k = analyse(read_trajectory(d / "traj.csv"), 0.4e-3).values
    assert k["frames_lost"] == int(df["lost"].sum()) > 0
    assert k["descent_speed_m_s"] == pytest.approx(0.02, rel=0.01)
    assert k["rotation_rate_hz"] == pytest.approx(4.0, rel=0.005)            # counter-clockwise: positive
    assert k["cone_angle_deg"] == pytest.approx(20.0, abs=2.0)
    assert k["coning_rate_hz"] == pytest.approx(3.0, rel=0.03) and k["coning_reason"] is None
    assert k["coning_amplitude_deg"] == pytest.approx(4.0, abs=1.0)
    assert k["precession_radius_m"] == pytest.approx(R.tracked_radius(seed, motion), rel=0.1)
    assert k["transition_time_s"] is None                                   # steady from the first frame


# ---------------------------------------------------------------------------- the loop closed on a simulated drop
SIM_FPS, SIM_SCALE = 1500.0, 7.5e-4            # the slides' camera rate; 0.75 mm per px (the 36.8 mm span: 49 px)
SIM_T0, SIM_DURATION = 5.0, 0.15               # s: 1.3 s into autorotation (from 3.69 s), 7 revolutions


@pytest.fixture(scope="module")
def simulated_drop(tmp_path_factory):
    """The A. palmatum drop of cases/samara_drop simulated from rest, its
    settled part rendered (seconds 4.00-4.15: 225 frame pairs, 124 x 371 px
    front, 124 x 124 px bottom) and tracked."""
    import casadi as ca

    import samara_nlp
    from conftest import CASES
    from samara_nlp.models.samara_controls.blade import samara_flex_chord
    from samara_nlp.simulate import simulate

    case = samara_nlp.load_case(CASES / "samara_drop" / "acer_palmatum.yaml")
    system = samara_nlp.build(case)
    tb = simulate(system.dynamics, SIM_T0 + SIM_DURATION + 0.01, n_out=int((SIM_T0 + SIM_DURATION) * 2000))
    assert tb.attrs["status"] == "completed"
    P = {k: case.parameters[k].value for k in ("span", "root_chord", "roll_angle", "mass")}
    chord = np.asarray(ca.evalf(samara_flex_chord(np.linspace(0, 1, 201), P["span"], P["root_chord"]))).ravel()
    # the case's planform; the nut's size is not in the case (drawing only); the
    # model's roll psi > 0 is leading edge down, the render's pitch > 0 is up
    seed = R.Samara(span=P["span"], root_chord=P["root_chord"], max_chord=float(chord.max()),
                    nut_radius=P["root_chord"] / 2, pitch=-P["roll_angle"])
    motion = R.SimulatedMotion.from_table(tb, t_start=SIM_T0)
    n = int(round(SIM_DURATION * SIM_FPS))
    margin = 0.01                                                        # m above and below the fall
    fall = float(motion.height(0.0) - motion.height((n - 1) / SIM_FPS))
    width = int(2 * (P["span"] + seed.nut_radius) / SIM_SCALE) + 10
    F, B, truth = R.render(seed, motion, fps=SIM_FPS, frames=n, scale=SIM_SCALE, z_top=margin,
                           front=(width, int((fall + 2 * margin) / SIM_SCALE) + 10), bottom=(width, width))
    d = tmp_path_factory.mktemp("simulated_drop")
    # folders: OpenCV's MJPG/AVI writer drops frames at 1500 fps (its muxer's time base; measured)
    R.write_frames(F, d / "front", kind="folder")
    R.write_frames(B, d / "bottom", kind="folder")
    df = track(d / "front", d / "bottom", fps=SIM_FPS, scale=SIM_SCALE, progress=False)
    write_table(df, d / "traj.csv")
    k = analyse(read_trajectory(d / "traj.csv"), P["mass"]).values
    # the simulation's own values over the rendered window (the table's rows, not the motion's splines)
    win = tb[(tb["t_s"] >= SIM_T0) & (tb["t_s"] <= SIM_T0 + truth["t_s"][-1])]
    sim = {"descent_speed_m_s": float(win["sink_rate_m_s"].mean()),
           "spin_rate_rad_s": float(win["spin_rate_rad_s"].mean()),
           "cone_angle_deg": float(win["cone_angle_deg"].mean()),
           "spin_spread": float(np.ptp(win["spin_rate_rad_s"]) / win["spin_rate_rad_s"].mean())}
    return seed, motion, df, k, sim


def test_simulated_drop_render_track_kinematics_recovers_the_simulated_motion(simulated_drop):
    """[samara-dyn] unsteady-BEM drop -> frames -> track -> kinematics. The
    model's spin phi_dot > 0 is clockwise seen from above (its Z points
    down); kinematics counts counter-clockwise positive, so the recovered
    rotation rate is -phi_dot / 2 pi."""
    seed, motion, df, k, sim = simulated_drop
    print(f"\nrecovered vs simulated: descent {k['descent_speed_m_s']:.5f} vs {sim['descent_speed_m_s']:.5f} m/s, "
          f"rotation {k['rotation_rate_hz']:.4f} +- {k['rotation_rate_sd_hz']:.4f} vs "
          f"{-sim['spin_rate_rad_s'] / (2 * np.pi):.4f} Hz, cone {k['cone_angle_deg']:.3f} "
          f"(frame sd {k['cone_angle_sd_deg']:.2f}) vs {sim['cone_angle_deg']:.3f} deg, precession radius "
          f"{k['precession_radius_m'] * 1e3:.2f} vs {R.tracked_radius(seed, motion) * 1e3:.2f} mm, "
          f"coning peak {k['coning_rate_hz']} Hz amplitude {k['coning_amplitude_deg']} deg")
    assert sim["spin_spread"] < 0.002                        # settled: the spin varies < 0.2 % over the window
    # the settled drop does not cone; the elevation's line at twice the spin is the wing's
    # projection, not a coning rate (issue 28: it used to be reported as one)
    assert k["coning_rate_hz"] is None and "spin harmonic" in k["coning_reason"]
    assert df["lost"].sum() == 0 and k["frames_used"] == 225
    assert k["transition_time_s"] is None                   # the record starts in autorotation
    # 0.5 %: the height is the front ellipse's centre, ~0.3 px of noise over a 335 px fall (measured 0.02 %)
    assert k["descent_speed_m_s"] == pytest.approx(sim["descent_speed_m_s"], rel=0.005)
    # 0.1 %: 20x the measured error (0.002 %); its sign is the direction of the spin
    assert k["rotation_rate_hz"] == pytest.approx(-sim["spin_rate_rad_s"] / (2 * np.pi), rel=0.001)
    # 0.75 deg: the front-view ellipse of a nearly flat wing (1.2 deg) is tilted by the
    # pitched chord's projection, which depends on the azimuth (measured: frame sd 1 deg,
    # a spurious peak at twice the spin; mean off by -0.2 deg here, -0.4..+0.4 deg at
    # 0.5-1 mm per px). The pipeline cannot see the cone's sign (undirected axis, mean >= 0).
    assert k["cone_angle_deg"] == pytest.approx(abs(sim["cone_angle_deg"]), abs=0.75)
    # the tracked centre circles the axis at about half the wing (first order)
    assert k["precession_radius_m"] == pytest.approx(R.tracked_radius(seed, motion), rel=0.1)
    # steady: thrust carries the weight within the acceleration's uncertainty
    assert k["thrust_n"] == pytest.approx(k["mass_kg"] * GRAVITY, abs=3 * k["thrust_sd_n"] + 1e-6)


def test_simulated_motion_matches_the_table_it_integrates():
    """Height and azimuth are the integrals of the interpolated rates; a constant table is a helix."""
    t = np.linspace(0.0, 1.0, 11)
    m = R.SimulatedMotion(t, 1.5 + 0 * t, 200.0 + 0 * t, np.radians(10) + 0 * t, t_start=0.2, phase=0.1, z0=0.3)
    h = R.Helix(descent_speed=1.5, spin_rate=-200.0 / (2 * np.pi), cone=np.radians(10), coning_amplitude=0.0,
                root_radius=0.0, phase=0.1, z0=0.3)
    tt = np.linspace(0.0, 0.8, 17)
    for f in ("height", "azimuth", "elevation", "descent_speed_at"):
        np.testing.assert_allclose(getattr(m, f)(tt), getattr(h, f)(tt), rtol=1e-12, atol=1e-12)
    assert m.leading_edge == -1.0                       # clockwise from above: the leading edge trails in azimuth
    # a spin-up: the azimuth turned is the integral of the rate, t^2 here
    m2 = R.SimulatedMotion(t, 0 * t, 2 * t, 0 * t)
    np.testing.assert_allclose(m2.azimuth(tt) - 0.3, -tt ** 2, atol=1e-12)
    with pytest.raises(ValueError, match="past the simulated"):
        m.height(0.9)


# ---------------------------------------------------------------------------- statistics
def _drops(seed=0):
    rng = np.random.default_rng(seed)
    rows = []
    for mass in (0.3, 0.4, 0.5, 0.6):
        for area in (80, 120):
            for _ in range(int(rng.integers(4, 9))):
                rows.append({"mass_g": mass, "area_mm2": area,
                             "transition_time_s": 0.2 + 0.3 * mass - 0.001 * area + rng.normal(0, 0.03)})
    return pd.DataFrame(rows)


def test_tests_from_summaries_equal_the_tests_on_the_drops():
    from scipy import stats

    drops = _drops()
    g = drops.groupby(["mass_g", "area_mm2"])["transition_time_s"]
    summ = pd.DataFrame({"n_drops": g.size(), "tt_mean_s": g.mean(), "tt_std_s": g.std(ddof=0)}).reset_index()
    for factor in ("mass_g", "area_mm2"):
        raw = Data(drops, "transition_time_s")
        fromsum = Data(summ, "tt", std_kind="population")
        a_raw, a_sum = anova(raw.groups(factor, "several")), anova(fromsum.groups(factor, "several"))
        scipy_f = stats.f_oneway(*[v.to_numpy() for _, v in drops.groupby(factor)["transition_time_s"]])
        assert a_raw["statistic"] == pytest.approx(scipy_f.statistic, rel=1e-10)
        assert a_sum["statistic"] == pytest.approx(scipy_f.statistic, rel=1e-10)
        assert a_sum["p_value"] == pytest.approx(scipy_f.pvalue, rel=1e-8)
        t_raw, t_sum = t_test(raw.groups(factor, "two")), t_test(fromsum.groups(factor, "two"))
        assert t_sum["statistic"] == pytest.approx(t_raw["statistic"], rel=1e-10)
        assert t_sum["hedges_g"] == pytest.approx(t_raw["hedges_g"], rel=1e-10)
    # the t-test's groups and d against scipy on the median split of mass
    med = np.median(drops.mass_g)
    lo = drops.loc[drops.mass_g <= med, "transition_time_s"]
    hi = drops.loc[drops.mass_g > med, "transition_time_s"]
    ref = stats.ttest_ind(lo, hi, equal_var=False)
    r = t_test(Data(drops, "transition_time_s").groups("mass_g", "two"))
    assert r["statistic"] == pytest.approx(ref.statistic, rel=1e-10)
    sp = math.sqrt(((lo.size - 1) * lo.var() + (hi.size - 1) * hi.var()) / (lo.size + hi.size - 2))
    assert r["cohens_d"] == pytest.approx((lo.mean() - hi.mean()) / sp, rel=1e-10)


@needs_data
def test_rabault_summary_statistics():
    df = pd.read_csv(SUMMARY, comment="#")
    rows = {(r["response"], r["factor"], r["test"]): r for r in compare(df, "f", ["psi_deg", "mass_g"])}
    t = rows[("f_mean_Hz", "psi_deg", "welch_t")]
    assert t["n"] == [280, 168] and t["p_value"] < 1e-50 and t["hedges_g"] > 2   # folding slows the spin
    a = rows[("f_mean_Hz", "mass_g", "one_way_anova")]
    assert 0 < a["eta_squared"] < 1 and a["p_value"] < 1e-20


# ---------------------------------------------------------------------------- commands
@needs_data
def test_kinematics_json_contract(capsys):
    assert main(["kinematics", str(RABAULT), "--mass", "2.16 g", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("schema_version", "descent_speed_m_s", "rotation_rate_hz", "coning_rate_hz", "thrust_n",
                "specific_thrust_n_per_kg", "transition_time_s", "frames_used"):
        assert key in out
    assert out["coning_rate_hz"] is None and out["transition_time_s"] is None
    assert out["coning_reason"].startswith("no orientation")


def test_kinematics_many_files_then_stats(tmp_path, capsys):
    for i, (V, m) in enumerate([(1.0, 0.3), (1.1, 0.4), (0.9, 0.3), (1.2, 0.4), (1.0, 0.3), (1.15, 0.4)]):
        t, z, _ = _terminal_fall(V=V, seed=i, T=1.0, wobble=2e-4)
        pd.DataFrame({"t_s": t, "z_m": z}).to_csv(tmp_path / f"drop{i}.csv", index=False)
    meta = pd.DataFrame({"file": [f"drop{i}.csv" for i in range(6)], "mass_g": [0.3, 0.4, 0.3, 0.4, 0.3, 0.4]})
    meta.to_csv(tmp_path / "meta.csv", index=False)
    out = tmp_path / "drops.parquet"
    assert main(["kinematics", str(tmp_path / "drop*.csv"), "--meta", str(tmp_path / "meta.csv"),
                 "--out", str(out)]) == 0
    df = pd.read_parquet(out)
    assert len(df) == 6 and df["transition_time_s"].notna().all()
    np.testing.assert_allclose(df["thrust_n"], df["mass_g"] * 1e-3 * (GRAVITY - df["acceleration_m_s2"]))
    capsys.readouterr()
    assert main(["stats", str(out), "--response", "descent_speed_m_s", "--by", "mass_g", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["schema_version"] == 1
    res = res["tests"]
    assert res[0]["test"] == "welch_t" and res[0]["n"] == [3, 3] and res[0]["p_value"] < 0.05


def test_kinematics_batch_interrupted_keeps_its_drops_and_resumes(tmp_path, capsys, monkeypatch):
    """Ctrl-C in the 4th of 6 drops: the 3 done are in the journal beside --out, nothing else is written; --resume
    analyses only the other 3 and the table equals an uninterrupted run's."""
    import samara_nlp.drops.kinematics as K

    for i, V in enumerate([1.0, 1.1, 0.9, 1.2, 1.0, 1.15]):
        t, z, _ = _terminal_fall(V=V, seed=i, T=1.0, wobble=2e-4)
        pd.DataFrame({"t_s": t, "z_m": z}).to_csv(tmp_path / f"drop{i}.csv", index=False)
    whole, out = tmp_path / "whole.parquet", tmp_path / "drops.parquet"
    args = ["kinematics", str(tmp_path / "drop*.csv"), "--mass", "0.3 g"]
    assert main(args + ["--out", str(whole)]) == 0
    real, calls = K.analyse, []

    def interrupted(*a, **kw):
        calls.append(1)
        if len(calls) == 4:
            raise KeyboardInterrupt
        return real(*a, **kw)

    monkeypatch.setattr(K, "analyse", interrupted)
    assert main(args + ["--out", str(out)]) == 130
    journal = tmp_path / "drops.parquet.parts" / "drops.jsonl"
    assert not out.exists() and len(journal.read_text().splitlines()) == 3
    assert "rerun with --resume" in capsys.readouterr().err
    calls.clear()
    monkeypatch.setattr(K, "analyse", lambda *a, **kw: (calls.append(1), real(*a, **kw))[1])
    assert main(args + ["--out", str(out), "--resume"]) == 0
    assert len(calls) == 3 and not journal.parent.exists()
    a, b = pd.read_parquet(whole), pd.read_parquet(out)
    pd.testing.assert_frame_equal(a.drop(columns="file"), b.drop(columns="file"), check_dtype=False)


def _write(p, text):
    p.write_text(text)
    return p


BAD_TRAJ = {
    "missing_time": ("t_s,z_mm\n0,1\n,0.9\n0.2,0.8\n", "t_s: a time in every row"),
    "non_monotone": ("t_s,z_mm\n0,1\n0.2,0.9\n0.1,0.8\n", "strictly increasing"),
    "nan_position": ("t_s,z_mm\n0,1\n0.1,nan\n0.2,0.8\n", "z_mm: a number in row 2"),
    "no_time": ("z_mm\n1\n0.9\n", "a time column"),
    "text_in_number": ("t_s,z_mm\n0,1\n0.1,abc\n0.2,0.8\n", "z_mm: numbers; row 2"),
    "too_few_frames": ("t_s,z_mm\n" + "".join(f"{i / 30},{-i}\n" for i in range(10)), "at least 16 frames"),
    "empty": ("", "empty"),
}


@pytest.mark.parametrize("name", list(BAD_TRAJ))
def test_kinematics_bad_trajectory_one_line_exit_2_nothing_written(name, tmp_path, capsys):
    text, words = BAD_TRAJ[name]
    p = _write(tmp_path / f"{name}.csv", text)
    out = tmp_path / "out.csv"
    assert main(["kinematics", str(p), "--mass", "0.4 g", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(p) in err and words in err, err
    assert not out.exists() and not list(tmp_path.glob(".out*"))


@pytest.mark.parametrize("args, words", [
    (["--mass", "0.4 m"], "--mass: 0.4 m: a quantity of mass"),
    (["--mass", "-1 g"], "--mass: -1 g: a positive value"),
    (["--mass", "0.4"], "--mass: 0.4: a number with a unit of mass"),
    (["--blades", "0"], "--blades: 0: a whole number 1 <= N <= 64"),
    (["--out", "x.txt"], "--out: x.txt: a file name ending in .csv or .parquet"),
])
def test_kinematics_bad_options(args, words, tmp_path, capsys):
    t, z, _ = _terminal_fall(T=0.2)
    p = tmp_path / "ok.csv"
    pd.DataFrame({"t_s": t, "z_m": z}).to_csv(p, index=False)
    assert main(["kinematics", str(p)] + args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err, err


def _frames(d, sizes):
    import cv2

    d.mkdir()
    for i, (w, h) in enumerate(sizes):
        cv2.imwrite(str(d / f"{i:04d}.png"), np.full((h, w), 200, np.uint8))
    return d


@pytest.mark.parametrize("case, words", [
    ("unreadable_video", "--front: {front}: a video file OpenCV can read"),
    ("empty_folder", "--front: {front}: a folder with images"),
    ("mixed_sizes", "frames of one size"),
    ("bad_scale", "--scale: 0.1 kg: a quantity of length"),
    ("bad_fps", "--fps: fast: one number and one unit"),
    ("fps_rad", "--fps: 300 rad/s: a frame rate in frames per second (Hz, 1/s), without 'rad'"),
    ("fps_percent", "--fps: 300 percent/s: a frame rate in frames per second"),
    ("scale_px", "--scale: 0.5 px: the size of one pixel as a length"),
    ("no_seed", "frames showing the seed; it was found in none"),
])
def test_track_bad_input(case, words, tmp_path, capsys):
    bottom = _frames(tmp_path / "bottom", [(40, 30)] * 3)
    front = tmp_path / "front"
    scale, fps = "0.1 mm", "1500"
    if case == "unreadable_video":
        front = _write(tmp_path / "front.avi", "not a video")
    elif case == "empty_folder":
        front.mkdir()
    elif case == "mixed_sizes":
        _frames(front, [(40, 30), (40, 30), (41, 30)])
    else:
        _frames(front, [(40, 30)] * 3)
        scale = {"bad_scale": "0.1 kg", "scale_px": "0.5 px"}.get(case, scale)
        fps = {"bad_fps": "fast", "fps_rad": "300 rad/s", "fps_percent": "300 percent/s"}.get(case, fps)
    out = tmp_path / "traj.csv"
    rc = main(["track", "--front", str(front), "--bottom", str(bottom), "--fps", fps, "--scale", scale,
               "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and words.format(front=front) in err, err
    assert not out.exists()


@needs_data
@pytest.mark.parametrize("args, words", [
    (["--response", "speed"], "speed: a response column"),
    (["--response", "u", "--by", "mass"], "mass: a factor column"),
    (["--response", "u", "--by", "mass_g", "--where", "psi_deg=7"], "rows matching the filter"),
    (["--response", "u", "--by", "mass_g", "--bins", "1"], "--bins: 1: a whole number 2 <= N <= 100"),
])
def test_stats_bad_input(args, words, capsys):
    if "--by" not in args:
        args = args + ["--by", "mass_g"]
    assert main(["stats", str(SUMMARY)] + args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err, err


@needs_data
@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_stats_table_of_tests_in_every_format(suffix, tmp_path, capsys):
    """A t-test's df is a number and an ANOVA's a pair: the table holds both as numbers (the parquet
    output was a traceback of pyarrow's on the mixed column)."""
    out = tmp_path / f"tests{suffix}"
    assert main(["stats", str(SUMMARY), "--response", "u", "--by", "mass_g", "--out", str(out)]) == 0
    df = pd.read_parquet(out) if suffix == ".parquet" else pd.read_csv(out)
    t, f = df.set_index("test").loc["welch_t"], df.set_index("test").loc["one_way_anova"]
    for c in ("df", "df_between", "df_within", "p_value", "statistic"):
        assert df[c].dtype.kind == "f", c
    assert t["df"] > 2 and np.isnan(t["df_between"])
    assert np.isnan(f["df"]) and f["df_between"] >= 1 and f["df_within"] > f["df_between"]
    capsys.readouterr()
    assert main(["stats", str(SUMMARY), "--response", "u", "--by", "mass_g", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    anova_row = next(r for r in doc["tests"] if r["test"] == "one_way_anova")
    assert [f["df_between"], f["df_within"]] == anova_row["df"]


def _rabault_frame():
    return pd.read_csv(RABAULT, comment="#")


def _clean_speed():
    return analyse(read_trajectory(RABAULT), 2.16e-3).values["descent_speed_m_s"]


@needs_data
@pytest.mark.parametrize("row, value", [(0, 0.0), (-1, 999.0), (30, 0.0)])
def test_one_wild_frame_neither_flips_nor_biases_the_descent(row, value, tmp_path, caplog):
    """A tracking glitch at the first or last frame decided the direction alone (-0.160 m/s, exit 0); one
    mid-record biased the steady fit (0.147 for 0.160). It is read as lost, and said."""
    df = _rabault_frame()
    col = next(c for c in df.columns if c.startswith("y_seed"))
    df.loc[df.index[row], col] = value
    p = tmp_path / "glitch.csv"
    df.to_csv(p, index=False)
    u = analyse(read_trajectory(p), 2.16e-3).values["descent_speed_m_s"]
    assert u == pytest.approx(_clean_speed(), rel=0.01)
    assert "read as lost" in caplog.text


@needs_data
def test_a_clean_record_has_no_glitches(caplog):
    read_trajectory(RABAULT)
    assert "read as lost" not in caplog.text and "glitch" not in caplog.text


@needs_data
@pytest.mark.parametrize("name", ["Z_mm", "height_mm", "Z_seed_mm"])
def test_a_height_column_in_other_case_or_named_height_is_the_vertical(name, tmp_path):
    """Z_mm and height_mm were ignored and the sideways y read as the height (0.012 m/s, exit 0)."""
    df = _rabault_frame()
    col = next(c for c in df.columns if c.startswith("y_seed"))
    h = df[col] if df[col].iloc[-1] < df[col].iloc[0] else -df[col]           # a height falls
    out = pd.DataFrame({"t_s": df["t_s"], "x_mm": 0.0, "y_mm": np.linspace(0, 30, len(df)), name: h})
    p = tmp_path / "h.csv"
    out.to_csv(p, index=False)
    tr = read_trajectory(p)
    assert tr.vertical_axis == "z"
    assert analyse(tr, 2.16e-3).values["descent_speed_m_s"] == pytest.approx(_clean_speed(), rel=1e-6)


def test_a_height_column_not_read_is_refused_rather_than_using_y(tmp_path, capsys):
    p = tmp_path / "h.csv"
    p.write_text("t_s,x_mm,y_mm,Height (mm)\n0,0,0,100\n0.1,0,1,90\n0.2,0,2,80\n", encoding="utf-8")
    assert main(["kinematics", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Height (mm)" in err and str(p) in err, err


@needs_data
def test_kinematics_many_files_refuses_a_missing_one_before_writing(tmp_path, capsys):
    out = tmp_path / "o" / "drops.parquet"
    out.parent.mkdir()
    assert main(["kinematics", str(RABAULT), str(tmp_path / "nope.csv"), "--mass", "2.16 g", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "nope.csv: no such file" in err, err
    assert list(out.parent.iterdir()) == []


@needs_data
def test_kinematics_mass_against_the_meta_table_masses(tmp_path, capsys):
    """--mass 2.16 g beside a --meta table giving 0.54 g: the table's mass was silently overridden."""
    import shutil

    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    shutil.copy(RABAULT, a)
    shutil.copy(RABAULT, b)
    meta = tmp_path / "meta.csv"
    meta.write_text("file,mass_g\na.csv,0.54\nb.csv,2.16\n", encoding="utf-8")
    assert main(["kinematics", str(a), str(b), "--meta", str(meta), "--mass", "2.16 g", "--json"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--mass" in err and "a.csv 0.54 g" in err, err
    meta.write_text("file,mass_g\na.csv,2.16\nb.csv,2.16\n", encoding="utf-8")
    assert main(["kinematics", str(a), str(b), "--meta", str(meta), "--mass", "2.16 g", "--json"]) == 0


@needs_data
def test_time_stamps_rounded_to_a_millisecond_are_uniform_samples(tmp_path, caplog):
    """30 frames/s stamped in whole ms (steps of 33 and 34 ms) was refused as non-uniform sampling."""
    df = _rabault_frame()
    df.insert(0, "t_ms", np.round(df.pop("t_s") * 1e3))
    p = tmp_path / "ms.csv"
    df.to_csv(p, index=False)
    u = analyse(read_trajectory(p), 2.16e-3).values
    ref = analyse(read_trajectory(RABAULT), 2.16e-3).values
    assert u["descent_speed_m_s"] == pytest.approx(ref["descent_speed_m_s"], rel=1e-3)
    assert u["rotation_rate_hz"] == pytest.approx(ref["rotation_rate_hz"], rel=1e-3)
    assert "rounded time stamps" in caplog.text


@needs_data
def test_a_frame_missing_from_the_table_is_refused_naming_the_column(tmp_path, capsys):
    df = _rabault_frame().drop(index=[40])
    p = tmp_path / "gap.csv"
    df.to_csv(p, index=False)
    assert main(["kinematics", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{p}: t_s: uniform sampling" in err and "'lost' column" in err, err


@needs_data
def test_stats_says_which_rows_it_leaves_out_and_refuses_an_empty_response(tmp_path, caplog, capsys):
    df = pd.read_csv(SUMMARY, comment="#")
    mean = next(c for c in df.columns if c.startswith("u_mean"))
    df.loc[3, mean] = np.nan
    p = tmp_path / "gap.csv"
    df.to_csv(p, index=False)
    rows = compare(pd.read_csv(p), "u", ["mass_g"], where=str(p))
    assert rows[0]["rows_without_response"] == 1 and "1 row(s) without a value or a count" in caplog.text
    df[mean] = np.nan
    df.to_csv(p, index=False)
    assert main(["stats", str(p), "--response", "u", "--by", "mass_g"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{mean}: a response with values; it is empty in all" in err, err


def _mass_table(y):
    mass = np.repeat([0.2, 0.3, 0.4], 8)
    return pd.DataFrame({"mass_g": mass, "area_mm2": np.linspace(50, 150, mass.size), "speed_m_s": y(mass)})


@pytest.mark.parametrize("y, words", [
    (lambda m: np.full(m.size, 0.7), ["constant response (0.7 in all 24 drops"] * 2),
    (lambda m: 1e20 + m * 1e5, ["constant response (1e+20 in all 24 drops"] * 2),     # one ulp of 1e20 apart
    (lambda m: m + 0.5, [None, "no spread within the groups"]),
], ids=["constant", "constant-to-rounding", "constant-within"])
def test_stats_a_response_without_spread_is_no_test(y, words, tmp_path, capsys):
    """F = inf, p = 0 and t = NaN (with numpy's warnings) were printed as results, exit 0; 1e20 + 1e5 m gave
    t = +0, p = 1 beside F = inf, p = 0."""
    import warnings

    p = tmp_path / "d.csv"
    _mass_table(y).to_csv(p, index=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rc = main(["stats", str(p), "--response", "speed_m_s", "--by", "mass_g", "--json"])
    cap = capsys.readouterr()
    assert rc == 3 and "Warning" not in cap.err and "NaN" not in cap.out and "Infinity" not in cap.out
    t, a = json.loads(cap.out)["tests"]
    for row, w in zip((t, a), words):
        if w is None:
            assert "error" not in row and math.isfinite(row["statistic"])
        else:
            assert w in row["error"] and "statistic" not in row, row


def test_stats_on_a_large_offset_equal_the_tests_on_the_deviations():
    """Sums of squares from centred data: 3e15 + whole numbers (exact in doubles) give the tests of the whole
    numbers (naive sums gave t = -1.707 for -1.733)."""
    from scipy import stats

    rng = np.random.default_rng(3)
    dev = lambda m: rng.integers(0, 40, m.size) + 10.0 * (m > 0.25)
    df = _mass_table(dev)
    ref = {"t": stats.ttest_ind(df.speed_m_s[df.mass_g <= 0.3], df.speed_m_s[df.mass_g > 0.3], equal_var=False),
           "F": stats.f_oneway(*(df.speed_m_s[df.mass_g == m] for m in (0.2, 0.3, 0.4)))}
    shifted = df.assign(speed_m_s=df.speed_m_s + 3e15)
    t = t_test(Data(shifted, "speed_m_s").groups("mass_g", "two"))
    a = anova(Data(shifted, "speed_m_s").groups("mass_g", "several"))
    assert t["statistic"] == pytest.approx(ref["t"].statistic, rel=1e-12)
    assert a["statistic"] == pytest.approx(ref["F"].statistic, rel=1e-12)
    assert a["mean"][0] == pytest.approx(3e15 + df.speed_m_s[df.mass_g == 0.2].mean(), abs=1)


def test_stats_says_a_header_only_table_has_no_rows_and_bins_are_too_many(tmp_path, capsys):
    p = tmp_path / "h.csv"
    p.write_text("file,mass_g,speed_m_s\n")
    assert main(["stats", str(p), "--response", "speed_m_s", "--by", "mass_g"]) == 2
    err = capsys.readouterr().err.strip()         # was "rows matching the filter; none do", with no filter
    assert err.splitlines() == [f"samara: error: {p}: a table with rows; it has its header only"], err
    q = tmp_path / "d.csv"
    _mass_table(lambda m: m + np.random.default_rng(0).normal(0, 0.01, m.size)).to_csv(q, index=False)
    assert main(["stats", str(q), "--response", "speed_m_s", "--by", "area_mm2", "--bins", "30", "--json"]) == 3
    cap = capsys.readouterr()                     # was "ANOVA needs at least two non-empty groups"
    err = json.loads(cap.out)["tests"][1]["error"]
    assert "quantile bins of area_mm2 are empty: too many bins for its 24 drops (--bins 23 leaves none" in err, err
    assert main(["stats", str(q), "--response", "speed_m_s", "--by", "area_mm2", "--bins", "23"]) == 0


# ---------------------------------------------------------------------------- fitting
@pytest.fixture(scope="module")
def seed001():
    import samara_nlp

    from conftest import CASES

    case = samara_nlp.load_case(CASES / "seed001" / "acer_palmatum.yaml")
    return case, samara_nlp.build(case)


def _synthetic_drops(system, truth, masses, rel_sd, seed=0):
    import samara_nlp

    rng = np.random.default_rng(seed)
    rows = []
    for m in masses:
        o = samara_nlp.solve(system.with_parameters({**truth, "mass": m})).outputs
        rows.append({"mass_g": m * 1e3,
                     "descent_speed_m_s": o["sink_rate_m_s"] * (1 + rel_sd * rng.normal()),
                     "descent_speed_sd_m_s": rel_sd * o["sink_rate_m_s"],
                     "spin_rate_hz": o["spin_rate_hz"] * (1 + rel_sd * rng.normal()),
                     "spin_rate_hz_sd": rel_sd * o["spin_rate_hz"]})
    return pd.DataFrame(rows)


@pytest.mark.slow
def test_fit_recovers_known_parameters_within_their_intervals(seed001):
    from samara_nlp.numerics.checks import fd_jacobian
    from samara_nlp.studies.fit import fit

    case, system = seed001
    truth = {"lift_slope_2d": 5.6, "pitch_angle": math.radians(-6.0)}
    df = _synthetic_drops(system, truth, [0.30e-3, 0.35e-3, 0.40e-3, 0.45e-3], 0.01)
    r = fit(system, case, df, list(truth))
    assert r.converged and r.dof == 6
    for k, v in truth.items():
        lo, hi = r.ci[k]
        assert lo < v < hi, (k, v, r.ci[k])
        assert r.sd[k] < 0.05 * abs(v)
    # the exact reduced Jacobian against differences of re-solved equilibria
    import samara_nlp

    def resid(theta):
        out = []
        for _, row in df.iterrows():
            s = samara_nlp.solve(system.with_parameters({"lift_slope_2d": theta[0], "pitch_angle": theta[1],
                                                          "mass": row.mass_g * 1e-3}))
            out += [(s.outputs["sink_rate_m_s"] - row.descent_speed_m_s) / row.descent_speed_sd_m_s,
                    (s.outputs["spin_rate_hz"] - row.spin_rate_hz) / row.spin_rate_hz_sd]
        return np.array(out)

    th = np.array([r.parameters["lift_slope_2d"], r.parameters["pitch_angle"]])
    Jfd = fd_jacobian(resid, th, rel_step=1e-5)
    np.testing.assert_allclose(r.jacobian, Jfd, rtol=1e-4, atol=1e-6 * np.abs(Jfd).max())


def test_fit_command_json_and_unreachable_data(seed001, tmp_path, capsys):
    from conftest import CASES

    case, system = seed001
    p = tmp_path / "drops.csv"
    _synthetic_drops(system, {"lift_slope_2d": 5.4}, [0.32e-3, 0.38e-3], 0.005, seed=4).to_csv(p, index=False)
    assert main(["fit", str(CASES / "seed001" / "acer_palmatum.yaml"), "--data", str(p),
                 "--free", "lift_slope_2d", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    lo, hi = out["ci95"]["lift_slope_2d"]
    assert lo < 5.4 < hi and out["dof"] == 3
    # a sink rate the model cannot reach by its lift slope: not reported as a solution
    q = tmp_path / "slow.csv"
    pd.DataFrame({"sink_rate_m_s": [0.3]}).to_csv(q, index=False)
    rc = main(["fit", str(CASES / "seed001" / "acer_palmatum.yaml"), "--data", str(q), "--free", "lift_slope_2d"])
    assert rc == 3
    assert main(["fit", str(CASES / "seed001" / "acer_palmatum.yaml"), "--data", str(q), "--free", "C_D0"]) == 2
    assert "--free: C_D0: a parameter of model samara_seed" in capsys.readouterr().err


# ---------------------------------------------------------------------------- tracking under real lighting
LIGHT_FPS, LIGHT_SCALE, LIGHT_FRAMES = 1500.0, 5e-4, 300        # the slides' camera rate, 0.5 mm per px
LIGHT_MOTION = R.Helix(descent_speed=0.5, spin_rate=12.0, cone=math.radians(20), coning_amplitude=math.radians(3),
                       coning_rate=2.0)
LIGHT_W = int(2 * (R.Samara().span + R.Samara().nut_radius) / LIGHT_SCALE) + 16
LIGHT_H = int((0.5 * LIGHT_FRAMES / LIGHT_FPS + 0.02) / LIGHT_SCALE) + 10
STRUT = {"view": "front", "rows": (LIGHT_H // 2 - 17, LIGHT_H // 2 + 17), "grey": 40}     # hides the seed 30 frames


def _render_light(tmp_path, **lighting):
    F, B, truth = R.render(R.Samara(), LIGHT_MOTION, fps=LIGHT_FPS, frames=LIGHT_FRAMES, scale=LIGHT_SCALE,
                           z_top=0.01, front=(LIGHT_W, LIGHT_H), bottom=(LIGHT_W, LIGHT_W), **lighting)
    R.write_frames(F, tmp_path / "front")
    R.write_frames(B, tmp_path / "bottom")
    return F, B


@pytest.mark.parametrize("lighting", [
    {"gradient": 110.0}, {"flicker": (0.25, 100.0)}, {"strut": STRUT},
    {"gradient": 110.0, "flicker": (0.25, 100.0), "strut": STRUT}], ids=["gradient", "flicker", "strut", "all"])
def test_tracking_under_real_lighting(lighting, tmp_path):
    """A rendered drop at 1500 fps and 0.5 mm/px: a +-110 grey-level
    gradient, +-25 % flicker at 100 Hz, a strut the seed passes behind, and
    all three: descent and rotation within 1 % (issue 28)."""
    F, B = _render_light(tmp_path, **lighting)
    df = track(tmp_path / "front", tmp_path / "bottom", fps=LIGHT_FPS, scale=LIGHT_SCALE, progress=False)
    write_table(df, tmp_path / "traj.csv")
    k = analyse(read_trajectory(tmp_path / "traj.csv"), 0.2e-3).values
    assert k["descent_speed_m_s"] == pytest.approx(0.5, rel=0.01)
    assert k["rotation_rate_hz"] == pytest.approx(12.0, rel=0.01)
    assert k["rotation_source"] == "orientation"
    if "strut" in lighting:
        r0, r1 = STRUT["rows"]
        F0, _, _ = R.render(R.Samara(), LIGHT_MOTION, fps=LIGHT_FPS, frames=LIGHT_FRAMES, scale=LIGHT_SCALE,
                            z_top=0.01, front=(LIGHT_W, LIGHT_H), bottom=(8, 8))
        seed_rows = [np.flatnonzero((f < 130).any(axis=1)) for f in F0]           # the seed without the strut
        hidden = sum(1 for r in seed_rows if r.size and r.min() >= r0 and r.max() < r1)
        assert 25 <= hidden <= 40                          # the strut hides the whole seed for ~30 frames
        assert df["lost_front"].sum() >= hidden            # hidden and partly hidden: lost, not guessed
        assert df.loc[df["lost_front"] == 1, "z_m"].isna().all()
    else:
        assert df["lost"].sum() == 0


def test_tracking_raw_frames_under_a_gradient_finds_no_seed(tmp_path):
    """The same gradient without the background step: the seed is found in
    no frame (the failure issue 28 reported), so the test above needs it."""
    from samara_nlp.drops.tracking import TrackOptions

    _render_light(tmp_path, gradient=110.0)
    with pytest.raises(DropDataError, match="found in none"):
        track(tmp_path / "front", tmp_path / "bottom", fps=LIGHT_FPS, scale=LIGHT_SCALE, progress=False,
              opts=TrackOptions(background="none"))


def test_video_writer_never_drops_frames_silently(tmp_path):
    """OpenCV's AVI writer loses frames at 1500 fps (non-increasing timestamps): the renderer says so instead."""
    F = np.random.default_rng(0).integers(0, 255, (40, 30, 40), dtype=np.uint8)
    assert R.write_frames(F, tmp_path / "ok.avi", fps=300, kind="video").exists()
    with pytest.raises(RuntimeError, match="of 40 frames"):
        R.write_frames(F, tmp_path / "fast.avi", fps=1500, kind="video")
    assert not (tmp_path / "fast.avi").exists()


def test_fit_the_controls_model_to_synthetic_drops(tmp_path, capsys):
    """[samara-dyn]'s 'extract C_D' on its own controls model: drops of the A41 samara at four masses, made with
    C_D0 = 0.04 and 1 % noise, fitted from the case's 0.027: the truth lies in the 95 % interval."""
    import samara_nlp
    from conftest import CASES

    case = CASES / "samara_controls" / "A41.yaml"
    rng = np.random.default_rng(1)
    rows = []
    for m_g in (4.5, 5.26, 6.0, 7.0):
        sol = samara_nlp.solve(samara_nlp.build(samara_nlp.load_case(case, overrides={"mass": f"{m_g} g",
                                                                                      "profile_drag": 0.04})))
        assert sol.converged
        rows.append({"mass_g": m_g, "sink_rate_m_s": sol.outputs["sink_rate_m_s"] * (1 + 0.01 * rng.standard_normal()),
                     "spin_rate_rad_s": sol.outputs["spin_rate_rad_s"] * (1 + 0.01 * rng.standard_normal())})
    data = tmp_path / "a41.csv"
    pd.DataFrame(rows).to_csv(data, index=False)
    assert main(["fit", str(case), "--data", str(data), "--free", "profile_drag", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    lo, hi = res["ci95"]["profile_drag"]
    assert res["converged"] and lo < 0.04 < hi and hi - lo < 0.005


def test_fit_whose_optimum_is_no_possible_body_is_not_a_fit(monkeypatch):
    """The fitted parameters go through the model's consistency checks (IPOPT sees only the bounds). The
    controls model's check is here given a stand-in relation, profile_drag <= 0.035, that the drops made at
    0.04 break: the fit ends not converged, naming the relation, the key and the row."""
    import samara_nlp
    from samara_nlp.core.case import require
    from samara_nlp.studies.fit import fit

    case_path, df = _a41_drops(1, ("sink_rate_m_s", "sink_rate_m_s", "sink_rate_sd"),
                               ("spin_rate_rad_s", "spin_rate_rad_s", "spin_rate_sd"))
    case = samara_nlp.load_case(case_path)
    system = samara_nlp.build(case)
    good = fit(system, case, df, ["profile_drag"])
    assert good.converged and abs(good.parameters["profile_drag"] - 0.04) < 0.003
    monkeypatch.setattr(case.spec, "check",
                        lambda c: require(c, c["profile_drag"] <= 0.035, "profile_drag at most 0.035 (a stand-in)",
                                          "profile_drag"))
    bad = fit(system, case, df, ["profile_drag"])
    assert not bad.converged
    assert "not a possible body" in bad.message and "profile_drag at most 0.035" in bad.message
    assert "the fit's optimum, row 1" in bad.message


def _a41_drops(seed, *columns):
    """Four A41 drops (4.5 ... 7 g, profile_drag 0.04) as a fit's table: ``columns`` (output, column, sd
    column) with 1 % noise and 1 % sds."""
    import samara_nlp
    from conftest import CASES

    case = CASES / "samara_controls" / "A41.yaml"
    rng = np.random.default_rng(seed)
    rows = []
    for m_g in (4.5, 5.26, 6.0, 7.0):
        o = samara_nlp.solve(samara_nlp.build(samara_nlp.load_case(case, overrides={"mass": f"{m_g} g",
                                                                                    "profile_drag": 0.04}))).outputs
        row = {"mass_g": m_g}
        for out, col, sd in columns:
            row[col] = o[out] * (1 + 0.01 * rng.standard_normal())
            row[sd] = 0.01 * abs(o[out])
        rows.append(row)
    return case, pd.DataFrame(rows)


def test_fit_with_measured_sds_scales_its_interval_by_them_and_flags_overstated_ones(tmp_path, capsys):
    """Weighted least squares: with measured sds the covariance is (J^T W J)^-1, not rescaled by SSR / dof (sds
    twice as large gave the same interval), and an SSR far below chi-square (sds of 100 m/s on 1.5 m/s sink rates:
    3.5e-8 on 7) is flagged; relative weights keep s2 (J^T W J)^-1 and no misfit test."""
    case, df = _a41_drops(1, ("sink_rate_m_s", "sink_rate_m_s", "sink_rate_m_s_sd"),
                          ("spin_rate_rad_s", "spin_rate_rad_s", "spin_rate_rad_s_sd"))
    res = {}
    for name, scale in (("sd", 1.0), ("sd2", 2.0), ("huge", 1e4), ("none", None)):
        d = df.copy() if scale else df.drop(columns=["sink_rate_m_s_sd", "spin_rate_rad_s_sd"])
        if scale:
            d[["sink_rate_m_s_sd", "spin_rate_rad_s_sd"]] *= scale
        d.to_csv(tmp_path / f"{name}.csv", index=False)
        rc = main(["fit", str(case), "--data", str(tmp_path / f"{name}.csv"), "--free", "profile_drag", "--json"])
        res[name] = (rc, json.loads(capsys.readouterr().out))
    (rc1, a), (rc3, b), (rch, h), (rcn, n) = res["sd"], res["sd2"], res["huge"], res["none"]
    assert rc1 == rc3 == rcn == 0 and "measured sds (unscaled)" in a["covariance_kind"]
    assert b["sd"]["profile_drag"] == pytest.approx(2 * a["sd"]["profile_drag"], rel=1e-3)
    assert a["misfit_test"]["chi2_lower_limit"] < a["ssr"] < a["misfit_test"]["chi2_limit"]
    assert rch == 3 and h["ssr"] < h["misfit_test"]["chi2_lower_limit"] and h["misfit_test"]["p_value_below"] < 1e-20
    assert any(p.startswith("misfit far within the data's errors") and "overstated" in p for p in h["problems"])
    assert n["covariance_kind"].startswith("s2 (J^T W J)^-1, relative weights") and not n["misfit_test"]["done"]


@needs_data
def test_fit_on_the_shared_real_drop_exits_3_naming_the_misfit(tmp_path, capsys):
    """The Rabault example drop (a 2.16 g double-winged seed in water) fitted by
    the A41 maple's controls model through C_D0: the model misses the sink and
    the spin by hundreds of standard deviations. Exit 3 with the reason, never a fit
    (issue 28); its interval, from the measured sds, is said to hold only for a fit
    (scaled by SSR / dof, as before, it reached below 0)."""
    from conftest import CASES

    drop = tmp_path / "drop.csv"
    assert main(["kinematics", str(RABAULT), "--mass", "2.16 g", "--out", str(drop)]) == 0
    capsys.readouterr()
    rc = main(["fit", str(CASES / "samara_controls" / "A41.yaml"), "--data", str(drop), "--free", "profile_drag"])
    err = capsys.readouterr().err
    assert rc == 3
    assert "misfit far beyond the data's errors" in err and "spin_rate_hz" in err and "sink_rate_m_s" in err
    assert "the intervals, from the measured sds, hold only for a model that fits" in err
    assert "Traceback" not in err


def test_fit_rotation_from_video_is_a_rate_whatever_its_sense(tmp_path, capsys):
    """A clockwise seed filmed from below has rotation_rate_hz < 0 (counter-clockwise
    positive); the controls model's spin is positive clockwise. The fit compares
    rates: the same drops with either sign give the same C_D0, inside its interval."""
    case, df = _a41_drops(3, ("sink_rate_m_s", "descent_speed_m_s", "descent_speed_sd_m_s"),
                          ("spin_rate_hz", "rotation_rate_hz", "rotation_rate_sd_hz"))
    rows = df.to_dict("records")
    out = {}
    for sense in (1, -1):
        df = pd.DataFrame(rows)
        df["rotation_rate_hz"] *= sense
        p = tmp_path / f"drops{sense}.csv"
        df.to_csv(p, index=False)
        assert main(["fit", str(case), "--data", str(p), "--free", "profile_drag", "--json"]) == 0
        out[sense] = json.loads(capsys.readouterr().out)
        assert out[sense]["rate_outputs"] == ["spin_rate_hz"] and out[sense]["misfit_test"]["done"]
        lo, hi = out[sense]["ci95"]["profile_drag"]
        assert lo < 0.04 < hi and out[sense]["acceptable"]
    assert out[1]["parameters"]["profile_drag"] == pytest.approx(out[-1]["parameters"]["profile_drag"], rel=1e-6)


def test_track_that_loses_most_frames_exits_3(tmp_path, monkeypatch, capsys):
    """A record where more than half the frames lost the seed is written, said and exit 3 (issue: 185 of 200
    frames lost exited 0)."""
    import pandas as pd

    import samara_nlp.drops.tracking as tr
    from samara_nlp.interface.cli import main

    def fake_track(front, bottom, **kw):
        n = 200
        return pd.DataFrame({"frame": range(n), "t_s": np.arange(n) / 1500.0, "lost": [1] * 185 + [0] * 15})

    monkeypatch.setattr(tr, "track", fake_track)
    bottom = _frames(tmp_path / "bottom", [(40, 30)] * 3)
    front = _frames(tmp_path / "front", [(40, 30)] * 3)
    out = tmp_path / "t.csv"
    code = main(["track", "--front", str(front), "--bottom", str(bottom), "--fps", "1500", "--scale", "0.1 mm",
                 "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 3 and "185 of 200 frames lost" in err and out.exists()


# ---------------------------------------------------------------------------- an independent audit's drops (round 2)
def _helix_frames(frames=300, spin=4.0, **kw):
    motion = R.Helix(descent_speed=0.02, spin_rate=spin, cone=math.radians(20), coning_amplitude=math.radians(4),
                     coning_rate=3.0)
    F, B, truth = R.render(R.Samara(), motion, fps=300, frames=frames, scale=5e-4, z_top=0.024, **kw)
    return np.asarray(F), np.asarray(B)


def test_a_second_object_in_view_loses_the_frame_rather_than_jumping_to_it(tmp_path, caplog):
    F, B = _helix_frames(120)
    # a copy of the seed lower and to the side in the front view (another seed)
    sh = np.full_like(F, 255)
    sh[40:, 25:, 45:] = F[40:, :-25, :-45]            # from frame 40 on
    R.write_frames(np.minimum(F, sh), tmp_path / "front", kind="folder")
    R.write_frames(B, tmp_path / "bottom", kind="folder")
    df = track(tmp_path / "front", tmp_path / "bottom", fps=300, scale=5e-4, progress=False)
    z = df["z_m"].to_numpy() / 5e-4
    # the old tracker followed whichever blob was larger: the height jumped by 25 px between frames
    jumps = np.abs(np.diff(z[np.isfinite(z)]))
    assert jumps.size and jumps.max() < 5
    assert df["lost_front"].iloc[:40].sum() == 0 and df["lost_front"].sum() > 0
    assert "two blobs of the seed's size" in caplog.text
    # in view together from the first frame: refused, saying why
    sh[:40, 25:, 45:] = F[:40, :-25, :-45]
    R.write_frames(np.minimum(F, sh), tmp_path / "front2", kind="folder")
    with pytest.raises(DropDataError, match="two blobs of its size"):
        track(tmp_path / "front2", tmp_path / "bottom", fps=300, scale=5e-4, progress=False)


def test_a_seed_cut_in_two_by_the_threshold_is_one_seed():
    from samara_nlp.drops.tracking import _pieces
    import cv2

    img = np.zeros((60, 80), np.uint8)
    cv2.circle(img, (50, 30), 5, 255, -1)                  # the nut
    cv2.line(img, (20, 20), (42, 28), 255, 2)              # the wing, 2 px from the nut
    cs, _ = cv2.findContours(img, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cs = sorted(cs, key=cv2.contourArea, reverse=True)
    c, area, apart = _pieces(cs[0], cv2.contourArea(cs[0]), [(q, cv2.contourArea(q)) for q in cs[1:]])
    assert not apart and len(c) > len(cs[0])               # merged: the ellipse sees nut and wing
    far = img.copy()
    cv2.circle(far, (10, 50), 5, 255, -1)                  # another nut, far off
    cs, _ = cv2.findContours(far, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cs = sorted(cs, key=cv2.contourArea, reverse=True)
    assert _pieces(cs[0], cv2.contourArea(cs[0]), [(q, cv2.contourArea(q)) for q in cs[1:]])[2]


def test_track_interrupted_writes_the_frames_tracked_and_exits_130(tmp_path, capsys, monkeypatch):
    F, B = _helix_frames(60)
    R.write_frames(F, tmp_path / "front", kind="folder")
    R.write_frames(B, tmp_path / "bottom", kind="folder")
    from samara_nlp.drops import tracking as T
    from conftest import ctrl_c_at_call

    ctrl_c_at_call(monkeypatch, T, "find_blob", 40)      # while frame 20 is tracked (two views a frame)
    out = tmp_path / "t.csv"
    code = main(["track", "--front", str(tmp_path / "front"), "--bottom", str(tmp_path / "bottom"), "--fps", "300",
                 "--scale", "0.5 mm", "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 130 and "interrupted after 20 of 60 frames" in err
    df = pd.read_csv(out, comment="#")
    assert len(df) == 20 and df["lost"].sum() == 0
    assert any("interrupted after 20" in n for n in json.loads(Path(str(out) + ".json").read_text())["notes"])


def _spinning_record(spin=0.0, lost=None, fps=300.0, n=300):
    from samara_nlp.drops.io import Trajectory

    t = np.arange(n) / fps
    rng = np.random.default_rng(3)
    a = np.mod(2 * np.pi * spin * t + rng.normal(0, 0.02, n), np.pi)
    b = np.full(n, math.radians(20)) + math.radians(4) * np.sin(2 * np.pi * 3.0 * t)
    x = 0.0085 * np.cos(2 * np.pi * spin * t) + rng.normal(0, 1e-5, n)
    y = 0.0085 * np.sin(2 * np.pi * spin * t) + rng.normal(0, 1e-5, n)
    z = 0.1 - 0.02 * t + rng.normal(0, 1e-5, n)
    ok = np.ones(n, bool) if lost is None else ~lost
    nan = lambda v: np.where(ok, v, np.nan)
    return Trajectory(path="synthetic", t=t, height=nan(z), lost=~ok, alpha=nan(a), beta=nan(b),
                      horizontal={"x": (nan(x), "m"), "y": (nan(y), "m")}, time_column="t_s")


def test_no_precession_radius_without_a_rotation_to_fit_it_at():
    from samara_nlp.drops.kinematics import _precession

    rec = _spinning_record(spin=0.0)
    k = analyse(rec, None).values
    assert k["precession_radius_m"] is None and k["precession_reason"] == "no rotation rate"
    # a rate zero within its error: the circle's cosine is the constant (125 km had been reported)
    whole = np.ones(rec.n, bool)
    out = _precession(rec, whole, -0.00067, 0.00096)
    assert out["precession_radius_m"] is None and "not three times its error" in out["precession_reason"]
    out = _precession(rec, whole, 0.1, None)                # a tenth of a turn: its circle is the drift
    assert out["precession_radius_m"] is None and "too few to tell its circle" in out["precession_reason"]
    slow = _spinning_record(spin=0.5)                       # half a turn of a 0.5 Hz spin is enough (an audit)
    assert _precession(slow, whole, 0.5, 0.001)["precession_radius_m"] == pytest.approx(0.0085, rel=0.05)
    out = _precession(rec, whole, 149.9, 0.001)            # at half the frame rate: not sampled
    assert out["precession_radius_m"] is None and "half the frame rate" in out["precession_reason"]
    k = analyse(_spinning_record(spin=4.0), None).values
    assert k["precession_radius_m"] == pytest.approx(0.0085, rel=0.05) and k["precession_reason"] is None


def test_frames_found_at_one_phase_of_the_turn_give_no_rates():
    n, fps, spin = 300, 300.0, 4.0
    t = np.arange(n) / fps
    # seen only while the wing points one way (a strut hides it otherwise): a pattern at the spin's harmonic
    lost = np.cos(2 * np.pi * 2 * spin * t) < 0.7
    k = analyse(_spinning_record(spin=spin, lost=lost), None).values
    assert k["rotation_rate_hz"] is None and "repeat at" in k["rotation_evidence"]
    assert k["cone_angle_deg"] is None and "repeat at" in k["coning_reason"]
    assert k["rest_after_landing_s"] is None           # gaps are not the seed lying on the floor
    # lost at random, as many: the rate stands
    rng = np.random.default_rng(0)
    k = analyse(_spinning_record(spin=spin, lost=rng.random(n) < 0.5), None).values
    assert k["rotation_rate_hz"] == pytest.approx(spin, rel=0.01)


def test_track_says_one_line_where_the_c_libraries_would_add_theirs(tmp_path, capfd):
    # the AVI parser ("Unexpected element. Expected: LIST") wrote to fd 2 beside the refusal
    F, B = _helix_frames(20)
    R.write_frames(F, tmp_path / "front.avi", kind="video", fps=300)
    R.write_frames(B, tmp_path / "bottom", kind="folder")
    cut = tmp_path / "cut.avi"
    cut.write_bytes((tmp_path / "front.avi").read_bytes()[:4096])
    code = main(["track", "--front", str(cut), "--bottom", str(tmp_path / "bottom"), "--fps", "300",
                 "--scale", "0.5 mm", "--out", str(tmp_path / "t.csv"), "--no-progress"])
    err = capfd.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    # a header's frame rate unlike --fps is said
    code = main(["track", "--front", str(tmp_path / "front.avi"), "--bottom", str(tmp_path / "bottom"), "--fps",
                 "30", "--scale", "0.5 mm", "--out", str(tmp_path / "t.csv"), "--no-progress"])
    assert "its header gives 300 frames/s, --fps 30" in capfd.readouterr().err
    notes = json.loads((tmp_path / "t.csv.json").read_text())["notes"]
    assert any("its header gives 300 frames/s" in n for n in notes)          # and in the table's notes


def test_stats_std_is_refused_for_a_table_of_drops(tmp_path, capsys):
    """--std reads a summary's std columns; given with one row per drop it was ignored, exit 0."""
    pd.DataFrame({"descent_speed_m_s": [1.0, 1.1, 1.2, 1.3, 1.25, 1.05], "mass_g": [1, 1, 1, 2, 2, 2]}).to_csv(
        tmp_path / "d.csv", index=False)
    assert main(["stats", str(tmp_path / "d.csv"), "--response", "descent_speed_m_s", "--by", "mass_g",
                 "--std", "sample"]) == 2
    assert "--std" in capsys.readouterr().err
    assert main(["stats", str(tmp_path / "d.csv"), "--response", "descent_speed_m_s", "--by", "mass_g"]) == 0
