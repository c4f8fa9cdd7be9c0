"""Synthetic top-view photographs of a truncated rubber-sand heap, with per-pixel truth.

The generator imitates the photographs of Wang, Deng & Taheri ("Digital image
processing on segregation of rubber sand mixture"): a disc-shaped heap of
particles seen from above on a blue-dyed background.

* Particles are discs painted one after another (later ones cover earlier
  ones): first a deep layer on a jittered hexagonal lattice, so no background
  shows through the heap (a real pile is opaque), then a surface layer with
  centres uniform in the heap disk, covering it ``coverage`` times on average;
  the rim stays ragged, with some background between the outermost
  particles.  A particle whose centre lies in the central
  circle (r < R/2) is sand with probability ``sand_inner``, otherwise with
  probability ``sand_outer``.
* Sand is light beige / light grey, rubber dark grey / black.  Every particle is
  shaded like a lit sphere (Lambert term, darker toward its rim) and carries a
  small specular highlight (white spot), on rubber too: highlight pixels of
  rubber are bright, which is what makes the classification imperfect.
* ``lighting="uneven"`` multiplies the whole picture by a smooth illumination
  field (linear gradient plus vignette, 0.66-1.0), which pushes the blue
  channel of most of the background below the paper's 245 rule.
* ``glints=g`` adds specular glints of quartz sand: small saturated white spots
  (radius 0.1-0.25 particle radius) on visible sand pixels only, until a
  fraction ``g`` of the sand pixels is saturated glint.  They are added after the
  lighting field, because a mirror reflection of the lamp saturates the sensor
  in the dim corner too, so their blue channel exceeds 245 everywhere.  ``g``
  counts saturated pixels; the one-pixel soft edges come on top.  Glint
  pixels keep the label sand (they are sand grains).
* Gaussian noise, optional JPEG round trip, and a few scattered particles on
  the background outside the heap.

The truth is the *pixel* label map (0 background, 1 sand, 2 rubber), not the
requested probabilities: :meth:`SyntheticPhoto.truth_fractions` returns the
fraction of sand pixels among particle pixels in the circle and the ring,
measured with the true centre and radius.  It is computed here independently of
``post.dip``.

Coordinates: pixel (x, y) = (column, row), origin at the centre of the top-left
pixel; all lengths in pixels.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

BACKGROUND, SAND, RUBBER = 0, 1, 2

#: Background colour (R, G, B) of the blue-dyed sheet under full light.
BLUE_RGB = (25.0, 95.0, 255.0)

# Unit light direction (x right, y down, z toward the camera).
_LIGHT = np.array([-0.35, -0.45, 0.82])
_LIGHT = _LIGHT / np.linalg.norm(_LIGHT)


@dataclass(frozen=True)
class SyntheticPhoto:
    """A synthetic photograph and its truth.

    Attributes
    ----------
    rgb : (H, W, 3) uint8, channel order R, G, B.
    labels : (H, W) uint8, 0 background, 1 sand, 2 rubber (before noise/JPEG).
    center : (x, y) true heap centre in pixels.
    radius : true heap base radius R in pixels.
    glints : (H, W) bool, pixels painted by a glint (all of them sand), or
        None when the photograph has none.
    """

    rgb: np.ndarray
    labels: np.ndarray
    center: tuple[float, float]
    radius: float
    glints: np.ndarray | None = None

    def truth_fractions(self) -> tuple[float, float]:
        """Pixel-level sand fractions (inner circle r < R/2, ring R/2 <= r < R).

        Fraction of sand pixels among particle (sand or rubber) pixels, pixel
        centres tested against the true centre and radius.  Dimensionless, [0, 1].
        """
        h, w = self.labels.shape
        cx, cy = self.center
        d2 = (np.arange(w) - cx)[None, :] ** 2 + (np.arange(h) - cy)[:, None] ** 2
        inner = d2 < (self.radius / 2.0) ** 2
        outer = (d2 < self.radius**2) & ~inner
        particle = self.labels != BACKGROUND
        sand = self.labels == SAND
        return (
            float(np.count_nonzero(sand & inner) / np.count_nonzero(particle & inner)),
            float(np.count_nonzero(sand & outer) / np.count_nonzero(particle & outer)),
        )


@lru_cache(maxsize=4096)
def _sprite(r: float, hl_sigma: float, hl_offset: float):
    """Shading and highlight maps of a disc of radius r (pixels) centred in its box.

    Returns (inside bool (n, n), shade float32 (n, n), highlight float32 (n, n)).
    """
    n = int(np.ceil(r)) * 2 + 1
    c = n // 2
    y, x = np.mgrid[0:n, 0:n].astype(np.float64)
    dx, dy = (x - c) / r, (y - c) / r
    rho2 = dx * dx + dy * dy
    inside = rho2 < 1.0
    nz = np.sqrt(np.clip(1.0 - rho2, 0.0, 1.0))
    lam = np.clip(dx * _LIGHT[0] + dy * _LIGHT[1] + nz * _LIGHT[2], 0.0, None)
    shade = 0.66 + 0.36 * lam  # 0.66 at the dark rim, ~0.96 at the centre
    # highlight centred where the sphere normal bisects light and view (0, 0, 1)
    half = _LIGHT + np.array([0.0, 0.0, 1.0])
    half /= np.linalg.norm(half)
    hx, hy = c + half[0] * r * hl_offset, c + half[1] * r * hl_offset
    hl = np.exp(-((x - hx) ** 2 + (y - hy) ** 2) / (2.0 * hl_sigma**2))
    return inside, shade.astype(np.float32), hl.astype(np.float32)


def _particle_colour(rng: np.random.Generator, is_sand: bool) -> np.ndarray:
    if is_sand:
        beige, grey = np.array([215.0, 195.0, 158.0]), np.array([196.0, 192.0, 184.0])
        t = rng.random()
        return (beige * (1 - t) + grey * t) * rng.uniform(0.9, 1.04)
    level = rng.uniform(22.0, 52.0)
    return np.array([level, level, level * rng.uniform(0.97, 1.1)])


def _paint(canvas, labels, x, y, r, colour, label, spec, rng):
    """Paint one particle (painter's algorithm) into canvas (float32 RGB) and labels."""
    h, w = labels.shape
    r = round(r * 8) / 8  # quantised so that sprites can be cached
    hl_sigma = max(0.06 * r, 0.45)
    inside, shade, hl = _sprite(r, hl_sigma, round(rng.uniform(0.35, 0.6), 1))
    n = inside.shape[0]
    x0, y0 = int(round(x)) - n // 2, int(round(y)) - n // 2
    xa, ya, xb, yb = max(x0, 0), max(y0, 0), min(x0 + n, w), min(y0 + n, h)
    if xa >= xb or ya >= yb:
        return
    sl = (slice(ya - y0, yb - y0), slice(xa - x0, xb - x0))
    m = inside[sl]
    body = colour[None, None, :] * shade[sl][..., None]
    s = (spec * hl[sl])[..., None]
    pix = body + (255.0 - body) * s
    region = canvas[ya:yb, xa:xb]
    region[m] = pix[m]
    labels[ya:yb, xa:xb][m] = label


def _lighting_field(h: int, w: int, rng: np.random.Generator) -> np.ndarray:
    """Smooth multiplicative illumination, (h, w) float32 in about [0.66, 1.0]."""
    ang = rng.uniform(0, 2 * np.pi)
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    t = (x - w / 2) * np.cos(ang) + (y - h / 2) * np.sin(ang)
    t = (t - t.min()) / (t.max() - t.min())
    r2 = ((x - w / 2) ** 2 + (y - h / 2) ** 2) / ((w / 2) ** 2 + (h / 2) ** 2)
    return (1.0 - 0.28 * t - 0.06 * r2).astype(np.float32)


def _add_glints(canvas, labels, fraction, rp, rng):
    """Paint saturated white glints on visible sand pixels of canvas (float32 RGB).

    Glint radii are uniform in 0.1-0.25 ``rp`` (at least 1 px); the spot is
    saturated (255) out to its radius, with a one-pixel anti-aliased edge, and
    is clipped to sand pixels (a glint is a facet of the grain it lies on).  Centres are random sand pixels; glints are added
    until ``fraction`` of the sand pixels are saturated by one.

    Returns the ``(H, W) bool`` glint mask (pixels with a non-zero glint
    weight, the soft edges included: a little more than ``fraction``).
    """
    h, w = labels.shape
    sand = labels == SAND
    ys, xs = np.nonzero(sand)
    mask = np.zeros((h, w), bool)
    saturated = np.zeros((h, w), bool)
    if ys.size == 0 or fraction <= 0:
        return mask
    target = fraction * ys.size
    done = 0
    while done < target:
        i = int(rng.integers(ys.size))
        x, y = int(xs[i]), int(ys[i])
        rho = max(rp * rng.uniform(0.1, 0.25), 1.0)
        k = int(np.ceil(rho))
        ya, yb, xa, xb = max(y - k, 0), min(y + k + 1, h), max(x - k, 0), min(x + k + 1, w)
        yy, xx = np.mgrid[ya:yb, xa:xb]
        d = np.hypot(xx - x, yy - y)
        wgt = np.clip(rho + 0.5 - d, 0.0, 1.0) * sand[ya:yb, xa:xb]  # anti-aliased edge
        # count saturated pixels only: the soft edge is a blend, not a glint
        new = (wgt >= 1.0) & ~saturated[ya:yb, xa:xb]
        region = canvas[ya:yb, xa:xb]
        region += (255.0 - region) * wgt[..., None].astype(np.float32)
        mask[ya:yb, xa:xb] |= wgt > 0
        saturated[ya:yb, xa:xb] |= wgt >= 1.0
        done += int(np.count_nonzero(new))
    return mask


def synthetic_heap_photo(
    width: int = 640,
    height: int = 480,
    seed: int = 0,
    sand_inner: float = 0.7,
    sand_outer: float = 0.3,
    lighting: str = "even",
    jpeg_quality: int | None = None,
    *,
    radius: float | None = None,
    center: tuple[float, float] | None = None,
    particle_radius: float | None = None,
    coverage: float = 3.0,
    noise_sigma: float = 3.0,
    n_scattered: int = 12,
    glints: float = 0.0,
) -> SyntheticPhoto:
    """Generate a synthetic heap photograph with per-pixel truth.

    Parameters
    ----------
    width, height : image size in pixels.
    seed : seed of the random generator (same seed, same image).
    sand_inner, sand_outer : probability that a particle centred in the
        central circle (r < R/2), respectively the ring, is sand.
    lighting : "even" or "uneven" (illumination gradient, see module doc).
    jpeg_quality : if given (1-100), round-trip the image through JPEG.
    radius : heap radius R in pixels (default 0.42 * min(width, height)).
    center : heap centre (x, y) in pixels (default: near the image centre,
        jittered by a few pixels so it is not on the pixel grid).
    particle_radius : mean particle radius in pixels (default R / 30);
        individual radii vary by a factor 0.7-1.3.
    coverage : mean number of times each heap pixel is painted by the random
        surface layer, on top of the gap-free deep layer (default 3).
    noise_sigma : std of the additive Gaussian noise, in 0-255 units.
    n_scattered : number of stray particles on the background outside the heap.
    glints : fraction (0-1) of the sand pixels covered by saturated white
        glints (see module doc); 0, the default, adds none.  Glints draw from
        their own random stream, so the rest of the image is the same as
        without them.

    Returns
    -------
    SyntheticPhoto with ``rgb`` (H, W, 3) uint8 RGB, ``labels`` (H, W) uint8,
    ``center``, ``radius`` and ``glints`` (mask, None without glints).
    """
    if lighting not in ("even", "uneven"):
        raise ValueError(f"lighting must be 'even' or 'uneven', got {lighting!r}")
    rng = np.random.default_rng(seed)
    h, w = int(height), int(width)
    R = float(radius) if radius is not None else 0.42 * min(w, h)
    if center is None:
        cx, cy = w / 2 + rng.uniform(-5, 5), h / 2 + rng.uniform(-5, 5)
    else:
        cx, cy = map(float, center)
    rp = float(particle_radius) if particle_radius is not None else R / 30.0

    canvas = np.empty((h, w, 3), np.float32)
    canvas[:] = np.array(BLUE_RGB, np.float32)
    labels = np.zeros((h, w), np.uint8)

    # Deep layer: a jittered hexagonal lattice of particles (spacing 1.6 r_p <
    # sqrt(3) r_p) so that, as in a real pile, no background shows through the
    # heap away from its rim.  Then the surface layer: random particles, centres
    # uniform in the disk of radius R - r/2 (they protrude at most r/2).
    a = 1.6 * rp
    gy, gx = np.mgrid[-R:R + a:a * np.sqrt(3) / 2, -R:R + a:a]
    gx = gx + (np.arange(gx.shape[0]) % 2)[:, None] * (a / 2)
    gx, gy = gx.ravel(), gy.ravel()
    keep = np.hypot(gx, gy) < R - rp
    gx, gy = gx[keep], gy[keep]
    order = rng.permutation(gx.size)
    gx, gy = gx[order] + rng.uniform(-0.1, 0.1, gx.size) * rp, gy[order] + rng.uniform(-0.1, 0.1, gx.size) * rp
    n = int(np.ceil(coverage * R * R / (rp * rp)))
    radii = rp * rng.uniform(0.7, 1.3, n)
    rr = (R - 0.5 * radii) * np.sqrt(rng.random(n))
    th = rng.uniform(0, 2 * np.pi, n)
    xs = np.concatenate([cx + gx, cx + rr * np.cos(th)])
    ys = np.concatenate([cy + gy, cy + rr * np.sin(th)])
    radii = np.concatenate([np.full(gx.size, rp), radii])
    n = xs.size
    p_sand = np.where(np.hypot(xs - cx, ys - cy) < R / 2, sand_inner, sand_outer)
    is_sand = rng.random(n) < p_sand
    spec = rng.uniform(0.5, 0.9, n)
    for i in range(n):
        _paint(canvas, labels, xs[i], ys[i], radii[i],
               _particle_colour(rng, bool(is_sand[i])),
               SAND if is_sand[i] else RUBBER, spec[i], rng)

    # stray particles on the background, clear of the heap and the image border
    placed = 0
    for _ in range(200 * max(n_scattered, 1)):
        if placed >= n_scattered:
            break
        r = rp * rng.uniform(0.7, 1.3)
        x, y = rng.uniform(r + 2, w - r - 2), rng.uniform(r + 2, h - r - 2)
        if np.hypot(x - cx, y - cy) < R + 3 * rp:
            continue
        s = bool(rng.random() < 0.5)
        _paint(canvas, labels, x, y, r, _particle_colour(rng, s),
               SAND if s else RUBBER, rng.uniform(0.5, 0.9), rng)
        placed += 1

    if lighting == "uneven":
        canvas *= _lighting_field(h, w, rng)[..., None]
    glint_mask = None
    if glints > 0:
        glint_mask = _add_glints(canvas, labels, float(glints), rp,
                                 np.random.default_rng([seed, 7]))
    if noise_sigma > 0:
        canvas += rng.normal(0.0, noise_sigma, canvas.shape).astype(np.float32)
    rgb = np.clip(np.rint(canvas), 0, 255).astype(np.uint8)
    if jpeg_quality is not None:
        ok, buf = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                               [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)])
        if not ok:
            raise RuntimeError("JPEG encoding failed")
        rgb = cv2.cvtColor(cv2.imdecode(buf, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    return SyntheticPhoto(rgb=rgb, labels=labels, center=(cx, cy), radius=R, glints=glint_mask)
