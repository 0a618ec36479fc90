"""Tracking under real lighting: a rendered drop (1500 frames/s, 0.5 mm per
px, 300 frame pairs: 0.5 m/s, 12 Hz counter-clockwise, cone 20 deg) under a
+-110 grey-level gradient, +-25 % flicker at 100 Hz, a strut that hides the
seed for 30 frames, and all three; each tracked with the background step
(``median``, the default) and on the raw frames (``none``). Prints descent
and rotation errors and the lost frames; ``--figure`` draws a frame of each
case, what the tracker segments after dividing out the light, and the
fitted ellipse. The same drops as tests/test_drops.py's lighting tests.

    python benchmarks/track_lighting.py [--figure F.png]
"""
from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path

import numpy as np

from samara_nlp.drops import analyse, read_trajectory
from samara_nlp.drops import render as R
from samara_nlp.drops.io import DropDataError
from samara_nlp.drops.tracking import TrackOptions, estimate_background, find_blob, track
from samara_nlp.interface.outputs import write_table
from samara_nlp.interface.tables import table

FPS, SCALE, FRAMES = 1500.0, 5e-4, 300
MOTION = R.Helix(descent_speed=0.5, spin_rate=12.0, cone=math.radians(20), coning_amplitude=math.radians(3),
                 coning_rate=2.0)
W = int(2 * (R.Samara().span + R.Samara().nut_radius) / SCALE) + 16
H = int((0.5 * FRAMES / FPS + 0.02) / SCALE) + 10
STRUT = {"view": "front", "rows": (H // 2 - 17, H // 2 + 17), "grey": 40}
CASES = {"uniform": {}, "gradient +-110": {"gradient": 110.0}, "flicker 25 % 100 Hz": {"flicker": (0.25, 100.0)},
         "strut (30 frames hidden)": {"strut": STRUT},
         "all three": {"gradient": 110.0, "flicker": (0.25, 100.0), "strut": STRUT}}


def render(**lighting):
    return R.render(R.Samara(), MOTION, fps=FPS, frames=FRAMES, scale=SCALE, z_top=0.01, front=(W, H),
                    bottom=(W, W), **lighting)


def measure():
    rows = []
    for name, lighting in CASES.items():
        F, B, _ = render(**lighting)
        with tempfile.TemporaryDirectory() as tmp:
            d = Path(tmp)
            R.write_frames(F, d / "front")
            R.write_frames(B, d / "bottom")
            for mode in ("median", "none"):
                try:
                    df = track(d / "front", d / "bottom", fps=FPS, scale=SCALE, progress=False,
                               opts=TrackOptions(background=mode))
                    write_table(df, d / "traj.csv")
                    k = analyse(read_trajectory(d / "traj.csv"), 0.2e-3).values
                    f = k["rotation_rate_hz"]
                    rows.append([name, mode, int(df["lost"].sum()), f"{100 * (k['descent_speed_m_s'] / 0.5 - 1):+.3f}",
                                 "n/a" if f is None else f"{100 * (f / 12.0 - 1):+.4f}"])
                except DropDataError as exc:
                    rows.append([name, mode, FRAMES, "tracking failed", str(exc).split(": ")[-1]])
    return rows


def figure(path):
    import cv2
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # frame 157: the flicker's dim phase; 198: the seed leaving the strut, partly hidden (lost)
    show = [("gradient +-110", 150), ("flicker 25 % 100 Hz", 157), ("strut (30 frames hidden)", 198),
            ("all three", 198)]
    fig, axes = plt.subplots(3, len(show), figsize=(2.3 * len(show), 9.5))
    for j, (name, i) in enumerate(show):
        F, _, _ = render(**CASES[name])
        bg = estimate_background(F[:: max(1, FRAMES // 51)])
        fg = bg.foreground(F[i])
        blob = find_blob(F[i], background=bg)
        over = cv2.cvtColor(F[i], cv2.COLOR_GRAY2RGB)
        if blob is not None:
            cv2.ellipse(over, ((blob.col, blob.row), (blob.major, blob.minor), math.degrees(blob.angle)),
                        (255, 0, 0), 1)
        if bg.occluder.any():
            over[bg.occluder] = (0.6 * over[bg.occluder] + 0.4 * np.array([0, 120, 255])).astype(np.uint8)
        for ax, img, title in ((axes[0, j], F[i], f"{name}\nframe {i} (front view)"),
                               (axes[1, j], fg, "1 - frame / (gain x light)"),
                               (axes[2, j], over, "ellipse" + (" (blue: occluder)" if bg.occluder.any() else "")
                                + ("" if blob is not None else "\nlost: partly hidden"))):
            ax.imshow(img, cmap="gray", vmin=0, vmax=255, interpolation="nearest")
            ax.set_title(title, fontsize=8)
            ax.set_xticks([])
            ax.set_yticks([])
    fig.suptitle(f"Tracking under lighting: {W} x {H} px front view, 0.5 mm/px, 1500 frames/s", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figure")
    args = ap.parse_args(argv)
    print(table(["lighting", "background", "frames lost", "descent error [%]", "rotation error [%]"], measure()))
    if args.figure:
        figure(args.figure)


if __name__ == "__main__":
    main()
