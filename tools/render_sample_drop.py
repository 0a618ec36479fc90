"""Render the sample drop videos shipped in cases/seed002/rendered_drop/ (what `samara track` can be
tried on from the README), deterministically:

    python tools/render_sample_drop.py                 # rewrites cases/seed002/rendered_drop/{front,bottom}.avi
    python tools/render_sample_drop.py --out DIR       # elsewhere

A single-winged samara of known geometry (samara_nlp.drops.render.Samara's defaults: 16 mm span) on a
steady helix: descent 20 mm/s, spin 4 Hz counter-clockwise seen from above, cone angle 20 deg with a
4 deg coning oscillation at 3 Hz; 300 frame pairs at 300 frames/s (1 s), 0.5 mm per pixel, 160 x 100 px
views, sensor noise 2 grey levels (it sets the MJPG files' size: 0.43 MB for both).
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from samara_nlp.drops import render as R

ROOT = Path(__file__).resolve().parents[1]
FPS, FRAMES, SCALE = 300.0, 300, 5e-4
MOTION = dict(descent_speed=0.02, spin_rate=4.0, cone=math.radians(20.0), coning_amplitude=math.radians(4.0),
              coning_rate=3.0)


def render_sample(out: Path):
    out.mkdir(parents=True, exist_ok=True)
    F, B, _ = R.render(R.Samara(), R.Helix(**MOTION), fps=FPS, frames=FRAMES, scale=SCALE, z_top=0.024, noise=2.0)
    return (R.write_frames(F, out / "front.avi", kind="video", fps=FPS),
            R.write_frames(B, out / "bottom.avi", kind="video", fps=FPS))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "cases" / "seed002" / "rendered_drop")
    for p in render_sample(ap.parse_args().out):
        print(f"wrote {p} ({p.stat().st_size / 1e6:.2f} MB)")
