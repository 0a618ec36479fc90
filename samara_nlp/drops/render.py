"""Synthetic drops: front and bottom orthographic views of a single-winged
samara of known geometry on a prescribed helical autorotation (``Helix``) or
on a simulated drop (``SimulatedMotion``, from the trajectory table of
``samara_nlp.simulate.simulate``), with blur and noise, for closed-loop
tests of ``track`` and ``kinematics``.

Frames and views (the convention ``samara track`` inverts):
world x, y horizontal, z up. The bottom view looks up the z axis: image
column = x / scale + col0, image row = y / scale + row0. The front view
looks along x: column = y / scale + col0, row = (H - 1) - (z / scale + row0).

Motion: the wing root (the nut) circles a vertical axis at radius
``root_radius`` with the wing pointing radially outward at azimuth
alpha = 2 pi f t + phase; the body axis x1 has elevation (coning angle)
beta(t) = cone + coning_amplitude sin(2 pi coning_rate t); the axis falls
as z(t) = z0 - V tau ln cosh(t / tau) (speed V tanh(t / tau): a transition
of time scale tau from rest, steady when t >> tau; tau = 0 is steady from
the start). The leading edge is on the side the wing travels to
(``motion.leading_edge`` = +1: toward increasing azimuth, the Helix's
default; -1 for a seed turning clockwise seen from above).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Samara:
    span: float = 0.016            # m, root to tip along x1
    root_chord: float = 0.002      # m
    max_chord: float = 0.005       # m, at 70 % span
    nut_radius: float = 0.002      # m
    pitch: float = math.radians(10.0)


@dataclass(frozen=True)
class Helix:
    descent_speed: float = 0.02    # m/s, terminal
    tau: float = 0.0               # s, time scale of the speed build-up
    spin_rate: float = 4.0         # Hz, positive counter-clockwise seen from above
    cone: float = math.radians(20.0)
    coning_amplitude: float = math.radians(4.0)
    coning_rate: float = 1.5       # Hz
    root_radius: float = 0.002     # m
    phase: float = 0.3             # rad
    z0: float = 0.0                # m, height of the root at t = 0

    def height(self, t):
        t = np.asarray(t, float)
        if self.tau <= 0:
            return self.z0 - self.descent_speed * t
        return self.z0 - self.descent_speed * self.tau * np.log(np.cosh(t / self.tau))

    def descent_speed_at(self, t):
        t = np.asarray(t, float)
        return self.descent_speed * (np.tanh(t / self.tau) if self.tau > 0 else np.ones_like(t))

    def azimuth(self, t):
        return 2 * np.pi * self.spin_rate * np.asarray(t, float) + self.phase

    def elevation(self, t):
        return self.cone + self.coning_amplitude * np.sin(2 * np.pi * self.coning_rate * np.asarray(t, float))


class SimulatedMotion:
    """The motion of a simulated drop ([samara-dyn] unsteady BEM, model
    samara_drop) in the render's convention, from its trajectory table:
    times ``t_s``, sink rate (m/s, down > 0), spin rate (rad/s) and coning
    angle (rad). Render time 0 is simulation time ``t_start``.

    Each rate is a cubic spline of the table; height and azimuth are the
    splines' exact antiderivatives, so d(height)/dt and d(azimuth)/dt are
    the interpolated rates themselves.

    Conventions matched (models/samara_controls/blade.py against this
    module's docstring):

    * spin: the model yaws phi about its inertial Z, which points *down*;
      a right-handed phi_dot > 0 turns the wing clockwise seen from above,
      so the render azimuth (counter-clockwise from above) is
      alpha = phase - integral phi_dot dt;
    * leading edge: the model's chord axis y3 points to the leading edge,
      the direction of travel at phi_dot > 0, so the leading edge is drawn
      on the side of decreasing azimuth (``leading_edge`` = -sign phi_dot);
    * coning: the model's theta > 0 lifts the tip; the render's elevation
      of x1 > 0 lifts it too: elevation = theta;
    * roll: the model's psi > 0 puts the leading edge down, the render's
      ``Samara.pitch`` > 0 puts it up: draw with pitch = -psi;
    * pivot: the model's spin axis passes through the blade root (blade
      elements from r = 0): root_radius = 0 unless given.
    """

    def __init__(self, t_s, sink_rate, spin_rate, cone_angle, *, t_start: float | None = None,
                 phase: float = 0.3, root_radius: float = 0.0, z0: float = 0.0):
        from scipy.interpolate import CubicSpline

        t = np.asarray(t_s, float)
        if t.ndim != 1 or t.size < 4 or np.any(np.diff(t) <= 0):
            raise ValueError("t_s: at least 4 strictly increasing times")
        self.t_start = float(t[0] if t_start is None else t_start)
        if not t[0] <= self.t_start < t[-1]:
            raise ValueError(f"t_start = {self.t_start} s: inside the table's times [{t[0]}, {t[-1]}] s")
        self.t_end = float(t[-1])
        self._sink = CubicSpline(t, np.asarray(sink_rate, float))
        self._spin = CubicSpline(t, np.asarray(spin_rate, float))
        self._cone = CubicSpline(t, np.asarray(cone_angle, float))
        self._fall = self._sink.antiderivative()
        self._turn = self._spin.antiderivative()
        self.phase, self.root_radius, self.z0 = float(phase), float(root_radius), float(z0)
        tail = t >= self.t_start
        spin_mean = float(np.mean(np.asarray(spin_rate, float)[tail]))
        self.leading_edge = -1.0 if spin_mean > 0 else 1.0
        self.cone = float(np.mean(np.asarray(cone_angle, float)[tail]))   # for tracked_radius

    @classmethod
    def from_table(cls, table, **kw):
        """From a ``simulate`` trajectory table (t_s, sink_rate_m_s, spin_rate_rad_s, cone_angle_rad)."""
        return cls(table["t_s"], table["sink_rate_m_s"], table["spin_rate_rad_s"], table["cone_angle_rad"], **kw)

    def _sim_t(self, t):
        ts = self.t_start + np.asarray(t, float)
        if np.any(ts > self.t_end + 1e-12):
            raise ValueError(f"render time {float(np.max(t)):.6g} s is past the simulated "
                             f"{self.t_end - self.t_start:.6g} s after t_start")
        return ts

    def height(self, t):
        return self.z0 - (self._fall(self._sim_t(t)) - self._fall(self.t_start))

    def descent_speed_at(self, t):
        return self._sink(self._sim_t(t))

    def spin_rate_at(self, t):
        """Model spin rate phi_dot (rad/s, > 0 clockwise seen from above)."""
        return self._spin(self._sim_t(t))

    def azimuth(self, t):
        return self.phase - (self._turn(self._sim_t(t)) - self._turn(self.t_start))

    def elevation(self, t):
        return self._cone(self._sim_t(t))


@dataclass(frozen=True)
class View:
    width: int
    height: int
    col0: float
    row0: float


def _outline(seed: Samara, n=12):
    """Wing outline in (span, chord) coordinates, a closed polygon."""
    s = np.linspace(0.0, 1.0, n)
    half = np.where(s < 0.7, seed.root_chord + (seed.max_chord - seed.root_chord) * s / 0.7,
                    seed.max_chord * np.sqrt(np.clip(1 - ((s - 0.7) / 0.3) ** 2, 0, 1))) / 2
    half = np.maximum(half, 1e-5)
    lead = np.column_stack([s * seed.span, half])
    trail = np.column_stack([s[::-1] * seed.span, -half[::-1] * 0.6])    # the thin trailing side
    return np.vstack([lead, trail])


def body_points(seed: Samara, motion: Helix | SimulatedMotion, t: float):
    """World coordinates of the wing outline and the nut centre at time t."""
    a, b = float(motion.azimuth(t)), float(motion.elevation(t))
    root = np.array([motion.root_radius * math.cos(a), motion.root_radius * math.sin(a), float(motion.height(t))])
    e1 = np.array([math.cos(b) * math.cos(a), math.cos(b) * math.sin(a), math.sin(b)])
    e3 = np.array([-math.sin(a), math.cos(a), 0.0])               # horizontal, normal to x1
    e2 = np.cross(e1, e3)                                          # up, normal to the span
    lead = getattr(motion, "leading_edge", 1.0)                    # the side the wing travels to
    ec = lead * math.cos(seed.pitch) * e3 + math.sin(seed.pitch) * e2
    o = _outline(seed)
    pts = root + o[:, :1] * e1 + o[:, 1:] * ec
    return pts, root


def tracked_radius(seed: Samara, motion: Helix | SimulatedMotion) -> float:
    """Radius of the circle described by the middle of the silhouette seen
    from below (nut edge to wing tip): what the ellipse centre follows, to
    first order."""
    return motion.root_radius + 0.5 * (seed.span * math.cos(motion.cone) - seed.nut_radius)


def render(seed: Samara, motion: Helix | SimulatedMotion, *, fps: float, frames: int, scale: float,
           front=(160, 100), bottom=(160, 100), z_top: float | None = None, blur_px: float = 1.0,
           noise: float = 4.0, background: int = 200, ink: int = 60, rng=None,
           gradient: float = 0.0, flicker: tuple = (0.0, 100.0), strut: dict | None = None):
    """Front and bottom frame stacks (uint8, frames x H x W) and the truth.

    ``z_top``: height shown at the top row of the front view (default: a
    little above the start). ``scale``: metres per pixel in both views.

    Lighting (a back-lit silhouette: the seed passes the fraction
    ink/background of the light wherever the light is):
    ``gradient``: the light rises linearly by 2 x ``gradient`` grey levels
    across each view, from -gradient at the top-left corner to +gradient at
    the bottom-right (clipped to 0..255 like a camera);
    ``flicker``: (relative amplitude, frequency Hz), the light times
    1 + amplitude sin(2 pi f t) (mains-driven lamps: 100 Hz);
    ``strut``: a static opaque bar in front of the seed in one view,
    ``{"view": "front", "rows": (r0, r1), "grey": 40}`` (or ``"cols"``), lit
    like the rest."""
    import cv2

    rng = np.random.default_rng(0) if rng is None else rng
    fw, fh = front
    bw, bh = bottom
    if z_top is None:
        z_top = motion.z0 + 0.15 * fh * scale
    vf = View(fw, fh, fw / 2, (fh - 1) - z_top / scale)
    vb = View(bw, bh, bw / 2, bh / 2)
    t = np.arange(frames) / fps
    F = np.empty((frames, fh, fw), np.uint8)
    B = np.empty((frames, bh, bw), np.uint8)
    light = {}
    for which, (w, h) in (("front", (fw, fh)), ("bottom", (bw, bh))):
        ramp = (np.arange(h)[:, None] / max(h - 1, 1) + np.arange(w)[None, :] / max(w - 1, 1)) - 1.0
        light[which] = (background + gradient * ramp).astype(np.float32)
    shift = 4                                   # sub-pixel polygon vertices (1/16 px)
    k = int(2 * math.ceil(3 * blur_px) + 1) if blur_px > 0 else 0
    for i, ti in enumerate(t):
        pts, root = body_points(seed, motion, ti)
        for img, which in ((F, "front"), (B, "bottom")):
            canvas = np.full(img.shape[1:], background, np.float32)
            if which == "front":
                cols = pts[:, 1] / scale + vf.col0
                rows = (fh - 1) - (pts[:, 2] / scale + vf.row0)
                nut = (root[1] / scale + vf.col0, (fh - 1) - (root[2] / scale + vf.row0))
            else:
                cols = pts[:, 0] / scale + vb.col0
                rows = pts[:, 1] / scale + vb.row0
                nut = (root[0] / scale + vb.col0, root[1] / scale + vb.row0)
            poly = np.round(np.column_stack([cols, rows]) * (1 << shift)).astype(np.int32)
            cv2.fillPoly(canvas, [poly], float(ink), lineType=cv2.LINE_AA, shift=shift)
            c = tuple(int(round(v * (1 << shift))) for v in nut)
            cv2.circle(canvas, c, int(round(seed.nut_radius / scale * (1 << shift))), float(ink), -1,
                       lineType=cv2.LINE_AA, shift=shift)
            if strut is not None and strut.get("view", "front") == which:
                r0, r1 = strut.get("rows", (0, canvas.shape[0]))
                c0, c1 = strut.get("cols", (0, canvas.shape[1]))
                canvas[r0:r1, c0:c1] = float(strut.get("grey", 40))
            if k:
                canvas = cv2.GaussianBlur(canvas, (k, k), blur_px)
            if gradient or flicker[0]:
                canvas *= light[which] * (1.0 + flicker[0] * math.sin(2 * math.pi * flicker[1] * ti)) / background
            canvas += rng.normal(0.0, noise, canvas.shape).astype(np.float32)
            img[i] = np.clip(np.round(canvas), 0, 255).astype(np.uint8)
    truth = {"t_s": t, "height_m": motion.height(t), "descent_speed_m_s": motion.descent_speed_at(t),
             "alpha_rad": motion.azimuth(t), "beta_rad": motion.elevation(t), "z_top_m": z_top,
             "front_view": vf, "bottom_view": vb}
    return F, B, truth


def write_frames(frames, path, *, fps: float = 30.0, kind: str = "folder"):
    """Write a stack as a folder of PNG images or an MJPG .avi video."""
    import cv2
    from pathlib import Path

    path = Path(path)
    if kind == "folder":
        path.mkdir(parents=True, exist_ok=True)
        for i, f in enumerate(frames):
            cv2.imwrite(str(path / f"{i:06d}.png"), f)
        return path
    h, w = frames.shape[1:]
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (w, h), isColor=False)
    if not vw.isOpened():
        raise RuntimeError(f"{path}: OpenCV cannot write MJPG video here")
    for f in frames:
        vw.write(f)
    vw.release()
    cap = cv2.VideoCapture(str(path))      # the AVI writer drops frames silently at some rates (seen at 1500 fps)
    n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    cap.release()
    if n != len(frames):
        path.unlink(missing_ok=True)
        raise RuntimeError(f"{path}: OpenCV wrote {n} of {len(frames)} frames at {fps:g} fps; write a folder of "
                           "images instead (kind='folder')")
    return path


def double_wing_side_tracks(seed: Samara, motion: Helix, *, fps: float, frames: int, scale: float,
                            fold: float = 0.0, pod_offset: float = 0.0, noise_px: float = 0.0, rng=None):
    """Position-labelled wing-tip tracks of a double-winged seed seen from
    one side, as the Rabault records hold them (tip 1 the leftmost point of
    the silhouette, tip 2 the rightmost, columns in whole pixels, heights in
    mm): a table in the trajectory convention.

    The seed: two wings of ``seed``'s planform at azimuths alpha and
    alpha + pi (``motion.azimuth``), both raised by the fold angle ``fold``
    (psi: 0 unfolded, the Rabault seeds' 35 deg folded), the axis falling as
    ``motion.height``. The camera looks along y: column = x / scale. The
    tracked seed point lies ``pod_offset`` (m) from the axis along wing 1, as
    a pod centroid off the wings' midpoint does; it makes the tips'
    once-per-revolution line, the extent of the tips (with the chord's
    projection) their twice-per-revolution one."""
    import pandas as pd

    rng = np.random.default_rng(0) if rng is None else rng
    t = np.arange(frames) / fps
    o = _outline(seed)
    left, right, pod = np.empty(frames), np.empty(frames), np.empty(frames)
    for i, ti in enumerate(t):
        a = float(motion.azimuth(ti))
        xs = []
        for k in (0, 1):
            ak = a + k * math.pi
            e1 = np.array([math.cos(fold) * math.cos(ak), math.cos(fold) * math.sin(ak), math.sin(fold)])
            e3 = np.array([-math.sin(ak), math.cos(ak), 0.0])
            xs.append(o[:, 0] * e1[0] + o[:, 1] * e3[0])
        x = np.concatenate(xs)
        left[i], right[i] = x.min(), x.max()
        pod[i] = pod_offset * math.cos(a)
    z = np.asarray(motion.height(t), float)

    def px(v):
        return np.round(v / scale + rng.normal(0.0, noise_px, v.size))

    zmm = np.round(z * 1e3 + rng.normal(0.0, noise_px * scale * 1e3, z.size), 3)
    return pd.DataFrame({"t_s": t, "x_seed_px": px(pod), "y_seed_mm": zmm, "x_tip1_px": px(left),
                         "y_tip1_mm": zmm, "x_tip2_px": px(right), "y_tip2_mm": zmm})
