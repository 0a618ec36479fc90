"""Tracking throughput on one core: frames per second of ``samara track``'s
per-frame pipeline on a rendered 1280x800 drop, against the camera's
1500 frames/s ([samara-dyn] "Camera specs": Phantom TMX 5010, 1280 x 800,
1500 fps used), with peak memory.

Rows: our tracker with its search window (the blob of the last frame, two
sizes around it) and the same pipeline on the whole frame (the slides'
procedure as written: blur, threshold, contour, ellipse on every full
frame), which is the honest peer here. Frames are rendered in memory first;
reading a video file is not timed.

    python benchmarks/track.py [--frames 300]
"""
from __future__ import annotations

import argparse
import os
import resource
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from samara_nlp.drops import render as R  # noqa: E402
from samara_nlp.drops.tracking import TrackOptions, _roi, estimate_background, find_blob  # noqa: E402
from samara_nlp.interface.tables import table  # noqa: E402

CAMERA_FPS = 1500.0


def run(frames_f, frames_b, opts, backgrounds=(None, None)):
    last_f = last_b = None
    found = 0
    t0 = time.perf_counter()
    bgf, bgb = backgrounds
    for imf, imb in zip(frames_f, frames_b):
        bf = find_blob(imf, opts, _roi(last_f, imf.shape, opts.roi_margin), bgf)
        bb = find_blob(imb, opts, _roi(last_b, imb.shape, opts.roi_margin), bgb)
        last_f, last_b = bf, bb
        found += (bf is not None) and (bb is not None)
    return time.perf_counter() - t0, found


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=300)
    args = ap.parse_args()
    cv2.setNumThreads(1)
    seed = R.Samara(span=0.030, root_chord=0.004, max_chord=0.010, nut_radius=0.004)
    motion = R.Helix(descent_speed=0.15, spin_rate=15.0, cone=np.radians(20), coning_amplitude=np.radians(3),
                     coning_rate=4.0, root_radius=0.003)
    t0 = time.perf_counter()
    F, B, _ = R.render(seed, motion, fps=CAMERA_FPS, frames=args.frames, scale=1e-4, front=(1280, 800),
                       bottom=(1280, 800), z_top=0.03)
    t_render = time.perf_counter() - t0
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    rows = []
    step = max(1, args.frames // TrackOptions().background_frames)
    t0 = time.perf_counter()
    bgs = (estimate_background(F[::step]), estimate_background(B[::step]))
    t_bg = time.perf_counter() - t0
    for name, opts, bg in (("samara track (search window, background removed)", TrackOptions(), bgs),
                           ("search window, raw frames (--background none)", TrackOptions(), (None, None)),
                           ("whole frame every time (slides' procedure)", TrackOptions(roi_margin=0), (None, None))):
        run(F[:5], B[:5], opts, bg)                              # warm-up
        dt, found = run(F, B, opts, bg)
        fps = args.frames / dt
        rows.append([name, args.frames, found, f"{dt:.3f}", f"{fps:.1f}", f"{fps / CAMERA_FPS:.3f}"])
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"rendered {args.frames} frame pairs of 1280x800 px in {t_render:.1f} s (not timed below); one core")
    print(table(["tracker", "frame pairs", "found in both", "time [s]", "pairs/s", "x camera 1500 fps"], rows))
    print(f"peak resident memory {rss:.0f} MiB (frames held in memory: {F.nbytes * 2 / 2**20:.0f} MiB; "
          f"{rss0:.0f} MiB before tracking)")
    r0, r1 = float(rows[0][4]), float(rows[1][4])
    r2 = float(rows[2][4])
    print(f"background of both views from {len(F[::step])} frames each: {t_bg:.2f} s (once per record)")
    print(f"search window with background / raw: {r0 / r1:.2f}x; raw search window / whole frame: {r1 / r2:.2f}x")


if __name__ == "__main__":
    main()
