"""Digital image processing (DIP) of heap photographs: sand fraction and segregation.

Reproduces the image analysis of Wang, Deng & Taheri, "Digital image processing
on segregation of rubber sand mixture" (section "Digital Image Processing",
Eq. 3-5).  A photograph of a truncated heap seen from above on a blue-dyed
background is reduced to

* a background mask: an HSV hue/saturation/value window (``"hue"``, the
  default) or the paper's rule, blue channel I3 > 245 (``"paper"``, also
  called ``"blue"``).  The hue rule is the default because the paper's rule
  fails on two things real photographs have (measured on synthetic
  photographs with a per-pixel truth, tests/test_dip_photographs.py): uneven
  light drops the blue channel of the shaded sheet below 245, so the sheet
  joins the heap and the detected heap circle does not fit in the image; and
  white glints on quartz sand have a blue channel above 245, so they leave the
  heap, which lowers the sand fraction by about W (1 - W) g for a fraction g
  of saturated glint pixels among the sand pixels;
* the NTSC grey level, Eq. (4): Iw = (0.2989 R + 0.5870 G + 0.1140 B) / 255;
* a sand map: heap pixels with Iw >= threshold (0.35 in the paper, the
  default; Otsu's threshold on the heap pixels optionally); darker pixels are
  rubber;
* the sand fraction W (area fraction of sand pixels among non-background
  pixels) in the central circle r < R/2 (W_I) and the peripheral ring
  R/2 <= r < R (W_O), R the heap base radius, and the segregation coefficient
  Eq. (5), Cs = (W_I - W_O) / (W_I + W_O).  Holes in the heap are filled only
  for its outline (:func:`detect_heap`), not for W: a hole is the sheet seen
  between particles, and the fully lit sheet (Iw ~ 0.36) would pass for sand.

All fractions and Cs are dimensionless fractions in [0, 1] (resp. [-1, 1]), not
percent.  The paper measured W_O = 32.09 % and W_I = 69.86 % (:data:`PAPER`).

Conventions
-----------
* Images are ``(H, W, 3) uint8`` arrays in **R, G, B** channel order.  OpenCV
  reads B, G, R: :func:`read_image` converts, so every other function takes RGB.
* Pixel coordinates are ``(x, y)`` = (column, row) in pixels, origin at the
  centre of the top-left pixel; a pixel belongs to a region when its centre
  does (strict ``r < R/2`` for the circle, ``R/2 <= r < R`` for the ring).
* Library functions raise :class:`DipError` (a ``ValueError``) on bad input;
  the command line turns it into a one-line message and exit status 2.

Command line::

    python -m post.dip IMAGE [--center X Y] [--radius R]
                             [--threshold VALUE|otsu] [--background hue|paper]
                             [--json] [--overlay OUT.png]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from dataclasses import dataclass, field

import cv2
import numpy as np

from post import cli
from post.segregation import segregation_coefficient  # Eq. (5), defined once

__all__ = [
    "PAPER",
    "PAPER_THRESHOLD",
    "BACKGROUND_RULES",
    "DipError",
    "DipResult",
    "read_image",
    "grey_level_ntsc",
    "background_mask",
    "otsu_threshold",
    "classify",
    "detect_heap",
    "region_map",
    "ring_fractions",
    "segregation_coefficient",
    "analyse_image",
    "overlay",
    "main",
]

#: Grey-level threshold of the paper: Iw < 0.35 is rubber, otherwise sand.
PAPER_THRESHOLD = 0.35

#: Values measured in the paper (fractions): sand in the circle and in the ring.
PAPER = {"sand_fraction_inner": 0.6986, "sand_fraction_outer": 0.3209}

_NTSC_WEIGHTS = (0.2989, 0.5870, 0.1140)  # R, G, B
_NTSC_F32 = (np.array([_NTSC_WEIGHTS], np.float32) / np.float32(255.0))  # (1, 3)
_CHUNK_PIXELS = 1 << 20  # rows per block when converting to float (cache friendly)
_DETECT_MAX_SIZE = 1024  # heap detection runs on a mask downsampled to this size
_MIN_HEAP_FRACTION = 1e-3  # a heap must cover at least 0.1 % of the image
_DARK_MAX = 40  # an image whose channels never exceed this is "all dark"

#: Background rules of :func:`background_mask`; ``"blue"`` is the paper's rule
#: under its older name (decks written before the hue rule became the default).
BACKGROUND_RULES = ("hue", "paper", "blue")
_RULE_NAME = {"hue": "hue", "paper": "paper", "blue": "paper"}


class DipError(ValueError):
    """Bad input to the image analysis (unreadable file, no background, no heap, ...)."""


# --------------------------------------------------------------------------- I/O


def read_image(path: str | os.PathLike) -> np.ndarray:
    """Read a photograph as an ``(H, W, 3) uint8`` **RGB** array.

    Any format OpenCV decodes (PNG, JPEG, TIFF, ...); grey images are expanded
    to three channels, alpha is dropped, 16-bit images are scaled to 8 bit and
    the EXIF orientation is applied (``cv2.IMREAD_COLOR``).

    Raises
    ------
    DipError
        The file is missing, unreadable or not a decodable image.
    """
    p = os.fspath(path)
    if not os.path.exists(p):
        raise DipError("file not found")
    if os.path.isdir(p):
        raise DipError("is a directory, not an image")
    try:
        with open(p, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise DipError(f"cannot read file ({exc.strerror or exc})") from None
    if not data:
        raise DipError("empty file, not an image")
    bgr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise DipError("not a readable image (OpenCV cannot decode it)")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def _check_rgb(rgb) -> np.ndarray:
    a = np.asarray(rgb)
    if a.dtype != np.uint8 or a.ndim != 3 or a.shape[2] != 3 or a.size == 0:
        raise DipError(
            f"expected an RGB uint8 image of shape (H, W, 3), got {a.dtype} array "
            f"of shape {a.shape}")
    return a


# ------------------------------------------------------------------- grey level


def grey_level_ntsc(rgb) -> np.ndarray:
    """NTSC grey level of Eq. (4): ``Iw = (0.2989 R + 0.5870 G + 0.1140 B) / 255``.

    Parameters
    ----------
    rgb : ``(..., 3) uint8`` array, channel order **R, G, B** (0-255).

    Returns
    -------
    ``(...) float32`` array of Iw in [0, 1] (the weights sum to 0.9999, so white
    gives 0.9999).  Computed with ``cv2.transform`` in row blocks, so no
    float64 or full-size float RGB copy of the image is made.
    """
    a = np.asarray(rgb)
    if a.dtype != np.uint8 or a.ndim < 1 or a.shape[-1] != 3:
        raise DipError(f"expected a uint8 array with last axis R, G, B; got {a.dtype} "
                       f"array of shape {a.shape}")
    lead = a.shape[:-1]
    if a.ndim == 3:
        img = a
    else:
        img = np.ascontiguousarray(a).reshape(1, -1, 3)
    h, w = img.shape[:2]
    out = np.empty((h, w), np.float32)
    step = max(1, _CHUNK_PIXELS // max(w, 1))
    for i in range(0, h, step):
        block = img[i:i + step].astype(np.float32)
        cv2.transform(block, _NTSC_F32, dst=out[i:i + step])
    return out.reshape(lead)


# ------------------------------------------------------------------- background


def background_mask(
    rgb,
    method: str = "hue",
    *,
    blue_min: int = 245,
    hue_range: tuple[float, float] = (180.0, 270.0),
    sat_min: float = 0.4,
    val_min: float = 0.2,
) -> np.ndarray:
    """Background (blue sheet) pixels of a photograph.

    Parameters
    ----------
    rgb : ``(H, W, 3) uint8`` RGB image.
    method : ``"hue"`` (default) -- HSV window: hue in ``hue_range``
        **degrees** (0-360, blue is 240; the default 180-270 spans cyan-blue
        to violet-blue), saturation >= ``sat_min`` and value >= ``val_min``
        (fractions of 1).  The hue rule does not depend on brightness, so it
        survives uneven lighting that drops the blue channel of a shaded
        background below 245; the saturation minimum rejects grey/black
        rubber and white glints (a glint is sand, not background), the value
        minimum rejects dark pixels whose hue is mere noise.
        ``"paper"`` (or ``"blue"``) -- the paper's rule, blue channel
        ``B > blue_min``; it also takes white glints and highlights for
        background.
    blue_min : blue-channel level (0-255) of the ``"paper"`` rule (strict ``>``).

    Returns
    -------
    ``(H, W) bool`` array, True on background.
    """
    a = _check_rgb(rgb)
    rule = _rule_name(method)
    if rule == "paper":
        m = cv2.compare(cv2.extractChannel(a, 2), float(blue_min), cv2.CMP_GT)
    else:
        lo, hi = hue_range
        if not (0.0 <= lo < hi <= 360.0):
            raise DipError(f"hue_range must satisfy 0 <= low < high <= 360 degrees, "
                           f"got {hue_range}")
        hsv = cv2.cvtColor(a, cv2.COLOR_RGB2HSV)  # uint8: H in [0, 180), S, V in [0, 255]
        h_lo, h_hi = int(math.ceil(lo / 2.0)), min(int(math.floor(hi / 2.0)), 179)
        s_lo = int(math.ceil(sat_min * 255.0))
        v_lo = int(math.ceil(val_min * 255.0))
        m = cv2.inRange(hsv, (h_lo, s_lo, v_lo), (h_hi, 255, 255))
    np.bitwise_and(m, 1, out=m)  # 0/255 -> 0/1, so the bytes are valid booleans
    return m.view(bool)


def _rule_name(method) -> str:
    """Canonical name (``"hue"`` or ``"paper"``) of a background rule."""
    try:
        return _RULE_NAME[method]
    except (KeyError, TypeError):
        raise DipError(f"unknown background method {method!r} (use 'hue' or 'paper')") from None


# -------------------------------------------------------------------- threshold


def otsu_threshold(grey, mask=None) -> float:
    """Otsu's threshold of the grey levels of the masked pixels, in Iw units [0, 1].

    Iw is quantised to 256 levels ``k = round(255 Iw)``; Otsu's between-class
    variance is maximised over the split "k <= k*" (dark, rubber) vs "k > k*"
    (light, sand) from the histogram of the masked pixels only (the blue
    background would otherwise dominate).  The returned threshold
    ``t = (k* + 0.5) / 255`` is the Iw value separating the two classes, so
    ``classify(grey, mask, t)`` reproduces the split (pixels with Iw >= t are
    sand).

    Parameters
    ----------
    grey : ``(H, W) float32`` Iw in [0, 1] (see :func:`grey_level_ntsc`).
    mask : ``(H, W) bool`` pixels to use (e.g. heap pixels); None for all.
    """
    g = np.asarray(grey, dtype=np.float32)
    if g.ndim == 1:
        g = g[None, :]
    g8 = cv2.convertScaleAbs(g, alpha=255.0)  # round(255 Iw), saturated to uint8
    m = None if mask is None else np.ascontiguousarray(mask, dtype=bool).reshape(g8.shape).view(np.uint8)
    hist = cv2.calcHist([g8], [0], m, [256], [0, 256]).ravel().astype(np.float64)
    n = hist.sum()
    if n == 0:
        raise DipError("Otsu threshold undefined: no pixels to threshold")
    k = np.arange(256, dtype=np.float64)
    w0 = np.cumsum(hist)  # pixels with level <= k
    s0 = np.cumsum(hist * k)
    w1 = n - w0
    with np.errstate(divide="ignore", invalid="ignore"):
        mu0 = s0 / w0
        mu1 = (s0[-1] - s0) / w1
        between = w0 * w1 * (mu0 - mu1) ** 2
    between[(w0 == 0) | (w1 == 0)] = -1.0
    if between.max() <= 0:
        raise DipError("Otsu threshold undefined: all heap pixels have the same grey level")
    # the maximum may be a plateau (empty bins between the modes): take its middle
    best = np.flatnonzero(between >= between.max() * (1 - 1e-12))
    kstar = 0.5 * (best[0] + best[-1])
    return float((kstar + 0.5) / 255.0)


def classify(grey, mask, threshold: float) -> np.ndarray:
    """Sand map: masked pixels with ``Iw >= threshold`` (darker ones are rubber).

    Parameters
    ----------
    grey : ``(H, W) float32`` Iw in [0, 1].
    mask : ``(H, W) bool`` heap (non-background) pixels.
    threshold : Iw threshold in [0, 1] (paper: 0.35).

    Returns
    -------
    ``(H, W) bool``, True on sand; rubber is ``mask & ~sand``.
    """
    t = float(threshold)
    if not (0.0 <= t <= 1.0):
        raise DipError(f"threshold must be in [0, 1] (grey-level units), got {t}")
    return np.greater_equal(grey, np.float32(t)) & np.asarray(mask, dtype=bool)


# --------------------------------------------------------------------- geometry


def detect_heap(heap) -> tuple[float, float, float]:
    """Centre and base radius of the heap from its (non-background) pixels.

    The mask is block-averaged to at most ~1024 pixels on its longer side
    (a pixel is heap if at least half of its block is), its largest
    8-connected component is taken (stray particles on the background form
    separate, smaller components) and its outer contour is filled (gaps
    between particles and excluded highlights inside the heap do not count as
    holes).  The centre is the centroid of the filled region and the radius
    the **area-equivalent radius** ``R = sqrt(A / pi)``.  The area-equivalent
    radius is preferred to the minimum enclosing circle because it averages
    over the whole rim: a particle sticking out of the heap, or a stray one
    touching it, moves the enclosing circle by its full size but changes
    ``sqrt(A / pi)`` only by about ``r_p**2 / (2 R)``.

    Parameters
    ----------
    heap : ``(H, W) bool`` non-background pixels.

    Returns
    -------
    ``(cx, cy, R)`` in full-resolution pixels (float).

    Raises
    ------
    DipError
        No heap pixels, or the largest region covers less than 0.1 % of the image.
    """
    m = np.asarray(heap, dtype=bool)
    if m.ndim != 2:
        raise DipError(f"heap mask must be 2-D, got shape {m.shape}")
    h, w = m.shape
    if not m.any():
        raise DipError("no heap found: every pixel is background")
    m8 = np.ascontiguousarray(m).view(np.uint8)
    f = max(1, math.ceil(max(h, w) / _DETECT_MAX_SIZE))
    if f > 1:
        ws, hs = max(1, w // f), max(1, h // f)
        small = cv2.resize(m8 * np.uint8(255), (ws, hs), interpolation=cv2.INTER_AREA)
        small = cv2.compare(small, 127, cv2.CMP_GE)
        sx, sy = w / ws, h / hs
    else:
        small, sx, sy = m8, 1.0, 1.0
    n, lab, stats, _ = cv2.connectedComponentsWithStats(small, connectivity=8)
    if n < 2:
        raise DipError("no heap found: no non-background region left after downsampling")
    big = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    comp = cv2.compare(lab, big, cv2.CMP_EQ)
    contours, _ = cv2.findContours(comp, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    filled = np.zeros_like(comp)
    cv2.drawContours(filled, contours, -1, 255, thickness=cv2.FILLED)
    mom = cv2.moments(filled, binaryImage=True)
    area = mom["m00"] * sx * sy
    if area < _MIN_HEAP_FRACTION * h * w:
        raise DipError(f"no heap found: the largest non-background region covers only "
                       f"{100 * area / (h * w):.3g} % of the image")
    # centroid of small pixel centres -> full-resolution pixel centres
    cx = (mom["m10"] / mom["m00"] + 0.5) * sx - 0.5
    cy = (mom["m01"] / mom["m00"] + 0.5) * sy - 0.5
    return float(cx), float(cy), float(math.sqrt(area / math.pi))


def _check_circle(shape, center, radius) -> tuple[float, float, float]:
    h, w = shape[:2]
    cx, cy = (float(v) for v in center)
    r = float(radius)
    if not (math.isfinite(cx) and math.isfinite(cy)):
        raise DipError(f"centre ({cx:g}, {cy:g}) is not finite")
    if not (-0.5 <= cx <= w - 0.5 and -0.5 <= cy <= h - 0.5):
        raise DipError(f"centre ({cx:g}, {cy:g}) px is outside the image ({w} x {h} px)")
    if not (math.isfinite(r) and r > 0):
        raise DipError(f"radius must be a positive number of pixels, got {r:g}")
    if r < 2:
        raise DipError(f"radius {r:g} px is too small (need at least 2 px)")
    if cx - r < -0.5 or cy - r < -0.5 or cx + r > w - 0.5 or cy + r > h - 0.5:
        raise DipError(
            f"heap circle (centre ({cx:.1f}, {cy:.1f}) px, radius {r:.1f} px) does not fit "
            f"in the image ({w} x {h} px)")
    return cx, cy, r


def region_map(shape, center, radius) -> np.ndarray:
    """Label the central circle and the peripheral ring.

    Parameters
    ----------
    shape : ``(H, W)`` (or ``(H, W, 3)``) image shape.
    center : ``(cx, cy)`` in pixels.  radius : R in pixels.

    Returns
    -------
    ``(H, W) uint8``: 1 where the pixel centre has ``r < R/2`` (circle),
    2 where ``R/2 <= r < R`` (ring), 0 elsewhere.  Built row by row from the
    exact chord end points (squared distances, no full-size distance array).
    """
    h, w = int(shape[0]), int(shape[1])
    cx, cy = float(center[0]), float(center[1])
    r = float(radius)
    zone = np.zeros((h, w), np.uint8)
    dy2 = (np.arange(h, dtype=np.float64) - cy) ** 2
    for rad, val in ((r, 2), (0.5 * r, 1)):
        h2 = rad * rad - dy2
        rows = np.flatnonzero(h2 > 0)
        half = np.sqrt(h2[rows])
        # strict (x - cx)^2 < rad^2 - dy^2  <=>  cx - half < x < cx + half
        x0 = np.clip(np.floor(cx - half).astype(np.int64) + 1, 0, w)
        x1 = np.clip(np.ceil(cx + half).astype(np.int64), 0, w)
        for y, a, b in zip(rows.tolist(), x0.tolist(), x1.tolist()):
            if a < b:
                zone[y, a:b] = val
    return zone


def ring_fractions(sand, heap, center, radius) -> dict:
    """Sand fractions of the central circle and the peripheral ring, and Cs.

    Parameters
    ----------
    sand : ``(H, W) bool`` sand pixels (a subset of ``heap``).
    heap : ``(H, W) bool`` non-background pixels.
    center : ``(cx, cy)`` pixels.  radius : heap base radius R in pixels.

    Returns
    -------
    dict with ``sand_fraction_inner``, ``sand_fraction_outer`` (fractions of
    sand pixels among heap pixels, [0, 1]), ``Cs`` ([-1, 1], Eq. 5) and pixel
    counts ``inner_pixels``, ``inner_sand_pixels``, ``outer_pixels``,
    ``outer_sand_pixels`` (heap pixels, resp. sand pixels, in each region).

    Raises
    ------
    DipError
        A region contains no heap pixel, or the circle does not fit the image.
    """
    heap = np.asarray(heap, dtype=bool)
    sand = np.asarray(sand, dtype=bool)
    if heap.shape != sand.shape or heap.ndim != 2:
        raise DipError(f"sand and heap masks must be equal 2-D shapes, got "
                       f"{sand.shape} and {heap.shape}")
    cx, cy, r = _check_circle(heap.shape, center, radius)
    return _fractions(region_map(heap.shape, (cx, cy), r), sand, heap)


def _fractions(zone, sand, heap) -> dict:
    def counts(mask):
        m = np.ascontiguousarray(mask).view(np.uint8)
        hist = cv2.calcHist([zone], [0], m, [3], [0, 3]).ravel()
        return int(hist[1]), int(hist[2])

    n_in, n_out = counts(heap)
    s_in, s_out = counts(sand & heap)
    for name, n in (("central circle (r < R/2)", n_in), ("peripheral ring (R/2 <= r < R)", n_out)):
        if n == 0:
            raise DipError(f"no heap pixels in the {name}: check the centre and radius")
    w_in, w_out = s_in / n_in, s_out / n_out
    return {
        "sand_fraction_inner": w_in,
        "sand_fraction_outer": w_out,
        "Cs": segregation_coefficient(w_in, w_out),
        "inner_pixels": n_in,
        "inner_sand_pixels": s_in,
        "outer_pixels": n_out,
        "outer_sand_pixels": s_out,
    }


# --------------------------------------------------------------------- pipeline


@dataclass(frozen=True)
class DipResult:
    """Result of :func:`analyse_image`.

    Fractions are dimensionless in [0, 1] (not percent), ``Cs`` in [-1, 1],
    ``threshold`` in Iw units [0, 1], ``center`` ``(x, y)`` and ``radius`` in
    pixels.  ``sand_map`` / ``heap_map`` are the ``(H, W) bool`` maps (for
    :func:`overlay`); they are left out of :meth:`to_dict` and ``repr``.
    """

    sand_fraction_inner: float
    sand_fraction_outer: float
    Cs: float
    threshold: float
    threshold_method: str  # "fixed" or "otsu"
    background_method: str  # "hue" or "paper" ("blue" is reported as "paper")
    center: tuple[float, float]
    radius: float
    geometry: str  # "detected", "given" or "mixed" (centre/radius source)
    image_size: tuple[int, int]  # (width, height) pixels
    inner_pixels: int
    inner_sand_pixels: int
    outer_pixels: int
    outer_sand_pixels: int
    background_pixels: int
    sand_map: np.ndarray = field(repr=False, compare=False)
    heap_map: np.ndarray = field(repr=False, compare=False)

    def to_dict(self) -> dict:
        """JSON-ready dict (no maps; NaN Cs becomes None)."""
        d = {k: getattr(self, k) for k in self.__dataclass_fields__
             if k not in ("sand_map", "heap_map")}
        d["center"] = [float(self.center[0]), float(self.center[1])]
        d["image_size"] = [int(self.image_size[0]), int(self.image_size[1])]
        if isinstance(d["Cs"], float) and math.isnan(d["Cs"]):
            d["Cs"] = None
        return d


def analyse_image(
    rgb,
    center: tuple[float, float] | None = None,
    radius: float | None = None,
    threshold: float | str = PAPER_THRESHOLD,
    background: str = "hue",
    **background_options,
) -> DipResult:
    """Sand fractions of the circle and the ring of a heap photograph, and Cs.

    Parameters
    ----------
    rgb : ``(H, W, 3) uint8`` **RGB** image.
    center : ``(x, y)`` heap centre in pixels; detected if None.
    radius : heap base radius R in pixels; detected if None.
    threshold : Iw threshold in [0, 1] (default 0.35, the paper's) or
        ``"otsu"`` (Otsu's threshold on the non-background pixels inside the
        circle of radius R, see :func:`otsu_threshold`).
    background : ``"hue"`` (default, HSV window) or ``"paper"`` (B > 245,
        also ``"blue"``), see :func:`background_mask`;
        ``background_options`` are passed to it.  The defaults (hue rule,
        threshold 0.35) are within 2 percentage points of the per-pixel truth
        on synthetic photographs with uneven light, with glints and with
        both; the paper's background rule is not (module docstring).

    Returns
    -------
    :class:`DipResult`.

    Raises
    ------
    DipError
        No background found (or an all-dark image), no heap found, a centre
        outside the image, a circle that does not fit, an empty region, or an
        undefined Otsu threshold.
    """
    a = _check_rgb(rgb)
    h, w = a.shape[:2]
    background = _rule_name(background)
    if isinstance(threshold, str):
        if threshold.lower() != "otsu":
            raise DipError(f"threshold must be a number in [0, 1] or 'otsu', got {threshold!r}")
        t_method = "otsu"
    else:
        t_method = "fixed"
        if not (0.0 <= float(threshold) <= 1.0):
            raise DipError(f"threshold must be in [0, 1] (grey-level units), got {threshold}")

    bg = background_mask(a, background, **background_options)
    n_bg = int(cv2.countNonZero(bg.view(np.uint8)))
    if n_bg == 0:
        peak = int(a.max())
        if peak <= _DARK_MAX:
            raise DipError(f"image is all dark (no channel value above {peak}): "
                           f"underexposed or blank")
        if background == "paper":
            blue_min = background_options.get("blue_min", 245)
            raise DipError(f"no blue background found (0 pixels with blue > {blue_min})")
        raise DipError("no blue background found (0 pixels in the hue/saturation window)")
    heap = ~bg

    if center is not None:
        cx, cy = (float(v) for v in center)
        if not (-0.5 <= cx <= w - 0.5 and -0.5 <= cy <= h - 0.5):
            raise DipError(f"centre ({cx:g}, {cy:g}) px is outside the image ({w} x {h} px)")
    if center is None or radius is None:
        dcx, dcy, dr = detect_heap(heap)
        geometry = "detected" if (center is None and radius is None) else "mixed"
        if center is None:
            cx, cy = dcx, dcy
        r = dr if radius is None else float(radius)
    else:
        geometry, r = "given", float(radius)
    try:
        cx, cy, r = _check_circle(a.shape, (cx, cy), r)
    except DipError as exc:
        if geometry != "given" and background == "paper":
            raise DipError(f"{exc} (detected heap; if the background is unevenly lit, "
                           f"try the 'hue' background rule)") from None
        raise

    zone = region_map(a.shape, (cx, cy), r)
    grey = grey_level_ntsc(a)
    if t_method == "otsu":
        roi = heap & (zone != 0)
        t = otsu_threshold(grey, roi)
    else:
        t = float(threshold)
    sand = classify(grey, heap, t)
    fr = _fractions(zone, sand, heap)
    return DipResult(
        sand_fraction_inner=fr["sand_fraction_inner"],
        sand_fraction_outer=fr["sand_fraction_outer"],
        Cs=fr["Cs"],
        threshold=t,
        threshold_method=t_method,
        background_method=background,
        center=(cx, cy),
        radius=r,
        geometry=geometry,
        image_size=(w, h),
        inner_pixels=fr["inner_pixels"],
        inner_sand_pixels=fr["inner_sand_pixels"],
        outer_pixels=fr["outer_pixels"],
        outer_sand_pixels=fr["outer_sand_pixels"],
        background_pixels=n_bg,
        sand_map=sand,
        heap_map=heap,
    )


def overlay(
    rgb,
    result: DipResult,
    *,
    sand_colour=(255, 215, 0),
    rubber_colour=(20, 20, 20),
    circle_colour=(255, 0, 255),
    thickness: int | None = None,
) -> np.ndarray:
    """Classified picture with the circle r = R/2 and the heap outline r = R drawn.

    Sand pixels are painted ``sand_colour``, rubber pixels ``rubber_colour``
    (RGB 0-255), background pixels keep their photograph colour, dimmed by
    half; circles in ``circle_colour`` (magenta), line width ~0.3 % of the
    image size (>= 1 px) unless ``thickness`` is given.

    Returns
    -------
    ``(H, W, 3) uint8`` **RGB** image (convert to BGR before ``cv2.imwrite``).
    """
    a = _check_rgb(rgb)
    if result.sand_map.shape != a.shape[:2]:
        raise DipError(f"result maps {result.sand_map.shape} do not match the image "
                       f"{a.shape[:2]}")
    out = (a >> 1).astype(np.uint8)
    out[result.heap_map] = rubber_colour
    out[result.sand_map] = sand_colour
    th = thickness or max(1, round(0.003 * max(a.shape[:2])))
    shift = 4  # sub-pixel precision of the drawn circles
    c = (int(round(result.center[0] * 16)), int(round(result.center[1] * 16)))
    for rad in (result.radius, 0.5 * result.radius):
        cv2.circle(out, c, int(round(rad * 16)), tuple(int(v) for v in circle_colour),
                   th, cv2.LINE_8, shift)
    return out


# -------------------------------------------------------------------------- CLI


def _threshold_arg(text: str):
    if text.strip().lower() == "otsu":
        return "otsu"
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1] or 'otsu', got {text!r}")
    if not (0.0 <= v <= 1.0):
        raise argparse.ArgumentTypeError(f"threshold must be in [0, 1], got {v:g}")
    return v


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="post.dip",
        description="Sand fraction of the central circle (r < R/2) and the peripheral "
                    "ring (R/2 <= r < R) of a heap photograph on a blue background, and "
                    "the segregation coefficient Cs = (W_I - W_O)/(W_I + W_O) "
                    "(Wang, Deng & Taheri, Eq. 3-5). JSON fractions are fractions, "
                    "not percent.")
    p.add_argument("image", help="photograph (PNG, JPEG, TIFF, ...)")
    p.add_argument("--center", nargs=2, type=float, metavar=("X", "Y"),
                   help="heap centre in pixels (x = column, y = row); detected if omitted")
    p.add_argument("--radius", type=float, metavar="R",
                   help="heap base radius in pixels; detected if omitted")
    p.add_argument("--threshold", type=_threshold_arg, default=PAPER_THRESHOLD,
                   metavar="VALUE|otsu",
                   help="grey-level threshold in [0, 1] (default 0.35) or 'otsu'")
    p.add_argument("--background", choices=BACKGROUND_RULES, default="hue",
                   help="background rule: 'hue' (default, HSV window; robust to "
                        "uneven light and to white glints on sand) or 'paper' "
                        "(blue channel > 245, the paper's rule; 'blue' is the same)")
    p.add_argument("--json", action="store_true", help="print a JSON object")
    p.add_argument("--overlay", metavar="OUT.png",
                   help="write the classified image with the two circles")
    return p


def _summary(path: str, r: DipResult) -> str:
    w, h = r.image_size
    tm = "Otsu" if r.threshold_method == "otsu" else "fixed"
    cs = "undefined" if math.isnan(r.Cs) else f"{r.Cs:+.4f}"
    return "\n".join([
        f"{path}: {w} x {h} px, background rule '{r.background_method}', "
        f"grey threshold {r.threshold:.4f} ({tm})",
        f"heap centre (x, y) = ({r.center[0]:.1f}, {r.center[1]:.1f}) px, "
        f"radius R = {r.radius:.1f} px ({r.geometry})",
        f"central circle    r < R/2      : sand {100 * r.sand_fraction_inner:6.2f} % "
        f"of {r.inner_pixels} heap px",
        f"peripheral ring   R/2 <= r < R : sand {100 * r.sand_fraction_outer:6.2f} % "
        f"of {r.outer_pixels} heap px",
        f"segregation coefficient Cs = {cs}",
    ])


def main(argv=None) -> int:
    """Command-line entry point; returns the exit status (0 ok, 2 bad input)."""
    args = _parser().parse_args(argv)
    path = args.image
    try:
        rgb = read_image(path)
        res = analyse_image(rgb, center=args.center, radius=args.radius,
                            threshold=args.threshold, background=args.background)
        if args.overlay:
            img = cv2.cvtColor(overlay(rgb, res), cv2.COLOR_RGB2BGR)
            try:
                ok = cv2.imwrite(args.overlay, img)
            except cv2.error:
                ok = False
            if not ok:
                raise DipError(f"cannot write overlay {args.overlay!r} "
                               f"(unknown extension or unwritable path)")
    except DipError as exc:
        return cli.fail(f"{path}: {exc}", "post.dip")
    except MemoryError:
        return cli.fail(f"{path}: out of memory", "post.dip")
    if args.json:
        d = {"image": path, **res.to_dict()}
        if args.overlay:
            d["overlay"] = args.overlay
        print(json.dumps(d, indent=2, allow_nan=False))
    else:
        print(_summary(path, res))
        if args.overlay:
            print(f"overlay written to {args.overlay}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
