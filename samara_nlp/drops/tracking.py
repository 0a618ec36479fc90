"""Tracking a falling seed in two orthographic views, [samara-dyn] "Feature
extraction", "Background removal", "Contour and ellipse fit", "Computing
alpha and beta".

Background (``TrackOptions.background = "median"``, the default; the
slides' first step is to remove it): per view, up to ``background_frames``
frames spread over the record, each divided by its own brightness (its
median over the estimate: lamp flicker), give the light behind the seed
as their 97th percentile per pixel (3rd for a bright seed): a pixel shows
the light whenever the seed is not in front of it, and a slow fall (front
view) or a spinning seed's axis (bottom view) covers pixels in many or
most frames, which a median would keep. Each frame is then divided by its
brightness times the light, a silhouette's transmission (1 where nothing
is in front of the light, whatever the gradient or flicker), and the
image segmented is 1 - that ratio for a dark seed (ratio - 1 for a bright
one); saturated pixels show no contrast, and where the light itself
saturates the camera only a darker pixel can be seed. Static objects in
front of the light (a strut, a holder) are in that light too; where they
differ from its smooth field by more than ``occluder_contrast`` over at
least ``occluder_min_area`` they are occluders, unless the seed touches
them in at least 80 % of the sampled frames (then they are the seed
itself, its pivot seen from below, and take the smooth light). A blob
touching an occluder is partly hidden: its view is lost in that frame
rather than measured with a biased centre. ``"none"`` segments the raw
frames (a uniformly lit record, or one too short for a background).

Per frame and view: Gaussian blur, binary image by Otsu's threshold (the
seed is the minority class, dark or bright), the largest external contour,
an ellipse fitted to it (``cv2.fitEllipse``): its centre and the
orientation of its major axis in [0, 180) deg.

Views (the convention of :mod:`.render`): world x, y horizontal, z up. The
bottom view shows (x, y) as (column, row); the front view shows (y, z) as
(column, up the rows). Then, with the slides' notation,

    alpha = theta_bottom                        azimuth of the body axis x1
    beta  = atan(tan(theta_front) sin(alpha))   its elevation
    x1 = (cos b cos a, cos b sin a, sin b)      spherical transformation
    x2 = (-sin b cos a, -sin b sin a, cos b)    normal to x1, in its vertical plane

theta_front is measured in the (y, z) plane; beta is computed as
atan2(sin theta_f sin alpha, cos theta_f) folded into (-90, 90] deg, the same
value without dividing by cos theta_f. Where |sin alpha| < ``min_sin_alpha``
the front view sees the axis nearly end-on and beta is ill-conditioned: it
is left empty (NaN), not guessed.

Position: x and y from the bottom view's ellipse centre, z from the front
view's (y from the front view is written too, as ``y_front_m``, a check of
the mirror alignment). A view is lost in a frame when it shows no blob of
at least ``min_area`` px, when the contrast is too low, or when the blob
touches the image border (partly out of view); a frame lost in either view
is flagged ``lost`` and its positions from that view are left empty.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..numerics.interrupt import check as check_stop
from .io import DropDataError, FrameSource

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Blob:
    col: float
    row: float
    major: float
    minor: float
    angle: float       # major-axis direction in image coordinates (col right, row down), rad in [0, pi)
    area: float


@dataclass(frozen=True)
class TrackOptions:
    blur_px: int = 5               # Gaussian kernel (odd)
    min_area: float = 12.0         # px^2
    min_contrast: float = 15.0     # grey levels between the two Otsu classes
    min_sin_alpha: float = 0.3
    roi_margin: float = 1.0        # search window: the last blob, this many blob lengths around it (0: whole frame)
    background: str = "median"     # "median": divide out a per-pixel median background; "none": raw frames
    background_frames: int = 51    # frames sampled for the median
    occluder_contrast: float = 0.25  # static objects differing from the smooth light by this fraction: occluders
    occluder_min_area: float = 100.0  # px^2; smaller such spots are pixels the seed always covers (its spin axis)


@dataclass
class Background:
    """One view's background: the light field (float), where it saturates,
    and the static occluders in front of it."""

    light: np.ndarray
    saturated: np.ndarray
    occluder: np.ndarray
    dark: bool = True              # the seed is darker than the light (a silhouette)
    sample: np.ndarray | None = None   # flat indices of lit, unsaturated, unoccluded pixels for the gain

    def __post_init__(self):
        if self.sample is None:
            ok = np.flatnonzero((~self.saturated & ~self.occluder & (self.light > 8)).ravel())
            self.sample = ok[:: max(1, ok.size // GAIN_PIXELS)]
        self._inv = (255.0 / np.maximum(self.light, 1.0)).astype(np.float32)      # grey levels per unit ratio
        self._any_occluder = bool(self.occluder.any())

    def gain(self, img) -> float:
        """The frame's brightness relative to the background (flicker): the
        median ratio over a grid of lit pixels (the seed is a minority)."""
        if self.sample.size == 0:
            return 1.0
        return float(np.median(img.ravel()[self.sample] / self.light.ravel()[self.sample]))

    def foreground(self, img, gain: float | None = None, roi=None) -> np.ndarray:
        """How much darker (a bright seed: brighter) the frame is than its
        brightness times the light, 1 - frame / (gain x light), as 8-bit grey
        levels (0: background), in the window ``roi`` (c0, r0, c1, r1) or
        the whole frame. Where the light saturates the camera its true level
        is unknown but at least 255: only a darker pixel is seed."""
        import cv2

        g = self.gain(img) if gain is None else gain
        c0, r0, c1, r1 = roi if roi is not None else (0, 0, img.shape[1], img.shape[0])
        im = img[r0:r1, c0:c1]
        r255 = cv2.multiply(im, self._inv[r0:r1, c0:c1], scale=1.0 / max(g, 1e-6), dtype=cv2.CV_32F)
        d = cv2.subtract(255.0, r255) if self.dark else cv2.subtract(r255, 255.0)
        d = cv2.convertScaleAbs(cv2.threshold(d, 0, 0, cv2.THRESH_TOZERO)[1])     # negatives to 0, 8-bit
        d[im >= 254] = 0                                             # no contrast survives saturation
        if self._any_occluder:
            d[self.occluder[r0:r1, c0:c1]] = 0                       # nothing is seen through a strut
        return d


GAIN_PIXELS = 4000             # pixels of the grid a frame's brightness is measured on (0.04 % at 2 % noise)


def estimate_background(frames, opts: TrackOptions = TrackOptions()) -> Background:
    """The light behind the seed from brightness-normalised frames (a list
    or array of greyscale frames, already sampled over the record)."""
    import cv2

    stack = np.asarray(frames)
    nf, h, w = stack.shape
    flat = stack.reshape(nf, -1)
    grid = np.arange(0, h * w, max(1, (h * w) // GAIN_PIXELS))
    sg = flat[:, grid].astype(np.float32)
    g = np.ones(nf, np.float32)
    for _ in range(2):                      # brightness of each frame over the estimate (on the grid)
        med = np.median(sg / g[:, None], axis=0)
        ok = (med > 8) & (med < 250)
        if not ok.any():
            break
        g = np.median(sg[:, ok] / med[ok], axis=1).astype(np.float32)
        g = np.where(g > 0, g, 1.0)
    dev = sg / g[:, None] - np.median(sg / g[:, None], axis=0)
    dark = bool(np.sum(dev < -30) >= np.sum(dev > 30))
    # the light is what a pixel shows when the seed is not in front of it: a dark
    # silhouette's pixels are at their brightest then; the 97th percentile reads it
    # wherever the seed leaves a pixel 3 % of the time (row blocks: bounded memory)
    light = np.empty((h, w), np.float32)
    rows = max(1, (1 << 22) // max(nf * w, 1))
    for r in range(0, h, rows):
        block = stack[:, r:r + rows].astype(np.float32) / g[:, None, None]
        light[r:r + rows] = np.percentile(block, 97 if dark else 3, axis=0)
    saturated = light >= 250
    # the light's smooth field: a median over a window of half the view's length, on a
    # quarter-size image (a strut or holder narrower than a quarter of it stands out)
    small = cv2.resize(np.clip(light, 0, 255).astype(np.uint8), (max(w // 4, 1), max(h // 4, 1)),
                       interpolation=cv2.INTER_AREA)
    k = min(255, max(3, (max(small.shape) // 2) | 1))
    smooth = cv2.resize(cv2.medianBlur(small, k), (w, h), interpolation=cv2.INTER_LINEAR).astype(np.float32)
    odd = (np.abs(light / np.maximum(smooth, 1.0) - 1.0) > opts.occluder_contrast).astype(np.uint8)
    occluder = np.zeros((h, w), bool)
    if odd.any():
        n, labels, stats, _ = cv2.connectedComponentsWithStats(odd, connectivity=8)
        for j in range(1, n):
            part = labels == j
            if stats[j, cv2.CC_STAT_AREA] >= opts.occluder_min_area and not _seed_owned(part, stack, g, light):
                occluder |= part
            else:
                # pixels the seed covers in every frame (round its own spin axis in the
                # bottom view): not an object in front of the light; the light there is
                # the smooth field's
                light[part] = smooth[part]
        if occluder.any():
            occluder = cv2.dilate(occluder.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    return Background(light, saturated, occluder, dark)


def _seed_owned(part, frames, gains, light, contrast=0.25, fraction=0.8):
    """A static dark spot is the seed itself when the seed touches it in
    (nearly) every frame: the pivot of a seed spinning about its root, seen
    from below. A strut or holder is touched only while the seed passes."""
    import cv2

    ring = (cv2.dilate(part.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0) & ~part
    if not ring.any():
        return False
    lit = np.maximum(light[ring], 1.0)
    touched = [np.mean(np.abs(f[ring] / gi / lit - 1.0) > contrast) > 0.05 for f, gi in zip(frames, gains)]
    return float(np.mean(touched)) >= fraction


def find_blob(img, opts: TrackOptions = TrackOptions(), roi=None, background: Background | None = None,
              counts: dict | None = None, length: float | None = None) -> Blob | None:
    """The seed's ellipse in one greyscale frame, or None (lost). With a
    ``background``, the frame is segmented after dividing it out, and a blob
    touching a static occluder is lost (partly hidden). Two blobs of the seed's
    size apart from each other: lost too (``counts["ambiguous"]`` counts them); ``length``: the seed's length
    in px where known (the last frame's), which decides what is near enough to be a piece of it."""
    import cv2

    gain = background.gain(img) if background is not None else None
    b = _find(img, opts, roi, background, gain, length)
    if b is AMBIGUOUS:
        if counts is not None:
            counts["ambiguous"] = counts.get("ambiguous", 0) + 1
        return None
    if b is None or background is None or not background.occluder.any():
        return b
    H, W = img.shape
    half = int(b.major / 2 + 6)
    c0, r0 = max(int(b.col) - half, 0), max(int(b.row) - half, 0)
    c1, r1 = min(int(b.col) + half + 1, W), min(int(b.row) + half + 1, H)
    mask = np.zeros((r1 - r0, c1 - c0), np.uint8)
    cv2.ellipse(mask, ((b.col - c0, b.row - r0), (b.major + 4, b.minor + 4), math.degrees(b.angle)), 1, -1)
    if np.any(background.occluder[r0:r1, c0:c1][mask > 0]):
        return None                     # partly behind a static object: its centre would be biased
    return b


def _find(img, opts, roi, background, gain, length=None):
    import cv2

    H, W = img.shape
    c0, r0, c1, r1 = roi if roi is not None else (0, 0, W, H)
    sub = img[r0:r1, c0:c1] if background is None else background.foreground(img, gain, (c0, r0, c1, r1))
    k = opts.blur_px | 1
    blurred = cv2.GaussianBlur(sub, (k, k), 0) if k > 1 else sub
    thr, binary = cv2.threshold(blurred, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    fg = binary > 0
    n_fg = int(fg.sum())
    if n_fg == 0 or n_fg == fg.size:
        return None
    if n_fg > fg.size / 2:                      # the seed is the minority class
        binary = cv2.bitwise_not(binary)
        fg = ~fg
    contrast = abs(float(blurred[fg].mean()) - float(blurred[~fg].mean()))
    if contrast < opts.min_contrast:
        return None
    contours, _ = cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    areas = [cv2.contourArea(q) for q in contours]
    order = np.argsort(areas)[::-1]
    c = contours[order[0]]
    area = areas[order[0]]
    if area < opts.min_area or len(c) < 5:
        return None
    c, area, other = _pieces(c, area, [(contours[j], areas[j]) for j in order[1:] if areas[j] >= opts.min_area],
                             length)
    if other:
        return AMBIGUOUS
    x, y, w, h = cv2.boundingRect(c)
    gx, gy = x + c0, y + r0
    if gx <= 0 or gy <= 0 or gx + w >= W or gy + h >= H:
        return None                             # touches the border: partly out of view
    if roi is not None and (x <= 0 or y <= 0 or x + w >= sub.shape[1] or y + h >= sub.shape[0]):
        return _find(img, opts, None, background, gain, length)     # the window cut the blob: the whole frame
    (cx, cy), (d1, d2), ang = cv2.fitEllipse(c)
    # fitEllipse: ``ang`` is the direction of the first axis (d1); the major axis is the longer one
    theta = math.radians(ang + (90.0 if d2 > d1 else 0.0)) % math.pi
    return Blob(cx + c0, cy + r0, max(d1, d2), min(d1, d2), theta, float(area))


def _outline(c, most=400):
    """An outline's points, at most ``most`` of them (the gap between two outlines to a few pixels)."""
    p = c.reshape(-1, 2).astype(float)
    return p[:: max(1, p.shape[0] // most)]


AMBIGUOUS = "ambiguous"        # _find's answer when two blobs of the seed's size are in view
SECOND_BLOB_AREA = 0.5         # another blob at least this share of the largest's area, apart from it: another object
PIECE_GAP = 0.25               # blobs closer than this share of the seed's length (+ 2 px) are pieces of it


def _pieces(c, area, others, seed_length=None):
    """The seed's outline from the largest blob and the blobs near it (a thin wing cut from its nut by the
    threshold: the ellipse of the nut alone had the wrong axis), and whether another blob of the seed's size
    lies apart from them (another object, a second seed, a reflection: which is the seed is not known, so the
    view is lost in that frame; the track had jumped between two seeds)."""
    import cv2

    if not others:
        return c, area, False
    pts = _outline(c)
    # the seed's length where the track knows it (a thin wing cut from its nut: the pieces' own lengths, 16 px,
    # allowed 6 px where the seed is 33 px long, an audit)
    length = max(max(cv2.minAreaRect(c)[1]), seed_length or 0.0)
    merged, total, apart = [c], area, False
    for q, a in others:
        qp = _outline(q)
        gap = float(np.sqrt(np.min(((pts[:, None, :] - qp[None, :, :]) ** 2).sum(-1))))
        if gap <= PIECE_GAP * max(length, max(cv2.minAreaRect(q)[1])) + 2.0:
            merged.append(q)
            total += a
        elif a >= SECOND_BLOB_AREA * area:
            apart = True
    if len(merged) > 1:
        c = np.concatenate(merged)
    return c, total, apart


def _roi(blob: Blob | None, shape, margin):
    if blob is None or margin <= 0:
        return None
    H, W = shape
    half = margin * blob.major + 4
    c0, c1 = int(max(blob.col - half, 0)), int(min(blob.col + half + 1, W))
    r0, r1 = int(max(blob.row - half, 0)), int(min(blob.row + half + 1, H))
    return c0, r0, c1, r1


def _backgrounds(fs, bs, total, opts):
    """Both views' backgrounds from frames spread evenly over the record (a
    first reading pass; a video of unknown length is read to its end)."""
    n = total
    if n is None:
        n = sum(1 for _ in zip(fs, bs))
    # frames spread by the golden ratio, not every step-th: a 60 Hz spin at 300 frames/s sampled every 5th
    # frame showed the seed at one azimuth in all of them, and the seed became part of the light
    k = min(n, max(opts.background_frames, 1))
    golden = (math.sqrt(5.0) - 1.0) / 2.0
    picked = sorted({int(n * (((i + 0.5) * golden) % 1.0)) for i in range(k)}) if k < n else list(range(n))
    wanted = set(picked)
    keep_f, keep_b = [], []
    if fs.files is not None and bs.files is not None:      # folders: read only the sampled images
        for i in picked:
            check_stop()
            keep_f.append(fs.frame(i))
            keep_b.append(bs.frame(i))
    else:
        for i, (imf, imb) in enumerate(zip(fs, bs)):
            check_stop()
            if i in wanted:
                keep_f.append(imf)
                keep_b.append(imb)
    if len(keep_f) < 5:
        log.info("only %d frames: no background estimated (raw frames segmented)", len(keep_f))
        return None, None
    return estimate_background(keep_f, opts), estimate_background(keep_b, opts)


def orientation(theta_bottom, theta_front, min_sin_alpha=0.3):
    """alpha, beta and the body axes x1, x2 from the two view angles (rad, world-frame angles)."""
    alpha = np.mod(theta_bottom, np.pi)
    sa = np.sin(alpha)
    beta = np.arctan2(np.sin(theta_front) * sa, np.cos(theta_front))
    beta = np.where(beta > np.pi / 2, beta - np.pi, np.where(beta <= -np.pi / 2, beta + np.pi, beta))
    beta = np.where(np.abs(sa) >= min_sin_alpha, beta, np.nan)
    ca_, sa_, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    x1 = np.stack([cb * ca_, cb * sa_, sb], axis=-1)
    x2 = np.stack([-sb * ca_, -sb * sa_, cb], axis=-1)
    return alpha, beta, x1, x2


def track(front, bottom, *, fps: float, scale: float, opts: TrackOptions = TrackOptions(),
          progress=None) -> pd.DataFrame:
    """Track both views (paths of videos or image folders, or FrameSources);
    one row per frame pair, SI units. ``progress``: a callback ``(stage, done,
    total, note)`` told every frame (:mod:`samara_nlp.core.progress`)."""
    report = progress if callable(progress) else None
    fs = front if isinstance(front, FrameSource) else FrameSource(front, what="front")
    bs = bottom if isinstance(bottom, FrameSource) else FrameSource(bottom, what="bottom")
    uneven = fs.count is not None and bs.count is not None and fs.count != bs.count
    total = min(c for c in (fs.count, bs.count) if c is not None) if (fs.count or bs.count) else None
    bg_f = bg_b = None
    if opts.background == "median":
        bg_f, bg_b = _backgrounds(fs, bs, total, opts)
    elif opts.background != "none":
        raise ValueError(f"background: 'median' or 'none', not {opts.background!r}")
    rows = []
    last_f = last_b = None
    Hf = fs.shape[0]
    counts_f, counts_b = {}, {}
    len_f = len_b = None        # the seed's length in each view, from the last frame it was found in
    interrupted = False
    try:
        for i, (imf, imb) in enumerate(zip(fs, bs)):
            check_stop()        # a deferred Ctrl-C / SIGTERM stops between frames: the frames tracked are kept
            bf = find_blob(imf, opts, _roi(last_f, imf.shape, opts.roi_margin), bg_f, counts_f, len_f)
            bb = find_blob(imb, opts, _roi(last_b, imb.shape, opts.roi_margin), bg_b, counts_b, len_b)
            last_f, last_b = bf, bb
            len_f = bf.major if bf is not None else len_f
            len_b = bb.major if bb is not None else len_b
            rows.append((i, bf, bb))
            if report is not None:
                report("tracking", i + 1, total, "frames")
    except KeyboardInterrupt:
        if not rows:
            raise
        interrupted = True
    for view, counts in (("front", counts_f), ("bottom", counts_b)):
        if counts.get("ambiguous"):
            log.warning("%s: %d frames lost because two blobs of the seed's size were in view (another object, a "
                        "reflection, or the seed cut in two by an occluder): which is the seed is not known", view,
                        counts["ambiguous"])
    if not rows:
        raise DropDataError("front", str(fs.path), "frames to track; none could be read")
    n = len(rows)
    nan = np.full(n, np.nan)
    cols = {k: nan.copy() for k in ("f_col", "f_row", "f_major", "f_minor", "f_angle",
                                     "b_col", "b_row", "b_major", "b_minor", "b_angle")}
    for i, bf, bb in rows:
        if bf is not None:
            cols["f_col"][i], cols["f_row"][i], cols["f_major"][i], cols["f_minor"][i], cols["f_angle"][i] = \
                bf.col, bf.row, bf.major, bf.minor, bf.angle
        if bb is not None:
            cols["b_col"][i], cols["b_row"][i], cols["b_major"][i], cols["b_minor"][i], cols["b_angle"][i] = \
                bb.col, bb.row, bb.major, bb.minor, bb.angle
    lost_f = ~np.isfinite(cols["f_col"])
    lost_b = ~np.isfinite(cols["b_col"])
    # world-frame angles: bottom (col, row) = (x, y) keeps the image angle;
    # front (col, row) = (y, -z) mirrors it
    theta_b = cols["b_angle"]
    theta_f = np.mod(-cols["f_angle"], np.pi)
    alpha, beta, x1, x2 = orientation(theta_b, theta_f, opts.min_sin_alpha)
    df = pd.DataFrame({
        "frame": np.arange(n), "t_s": np.arange(n) / fps,
        "x_m": cols["b_col"] * scale, "y_m": cols["b_row"] * scale,
        "z_m": (Hf - 1 - cols["f_row"]) * scale, "y_front_m": cols["f_col"] * scale,
        "alpha_rad": alpha, "beta_rad": beta,
        "x1_x": x1[:, 0], "x1_y": x1[:, 1], "x1_z": x1[:, 2], "x2_x": x2[:, 0], "x2_y": x2[:, 1], "x2_z": x2[:, 2],
        "lost": (lost_f | lost_b).astype(int), "lost_front": lost_f.astype(int), "lost_bottom": lost_b.astype(int),
        "front_major_px": cols["f_major"], "front_minor_px": cols["f_minor"], "theta_front_rad": theta_f,
        "bottom_major_px": cols["b_major"], "bottom_minor_px": cols["b_minor"], "theta_bottom_rad": theta_b,
    })
    if interrupted:
        df.attrs["interrupted"] = (n, total)
        return df
    if df["lost"].all():
        view = "front" if lost_f.all() else "bottom"
        two = (counts_f if view == "front" else counts_b).get("ambiguous", 0)
        raise DropDataError(view, str(fs.path if lost_f.all() else bs.path),
                            "frames showing the seed; it was found in none" + (
                                f" (in {two} of them two blobs of its size were in view: another object?)" if two
                                else "; a seed that does not move is part of the background: try --background "
                                     "none" if opts.background == "median" else ""))
    if uneven:      # said once the record is tracked (before, it was a second line beside a refusal)
        log.warning("front has %d frames, bottom %d: the shorter length is used", fs.count, bs.count)
    return df
