"""Off-screen renderings of a rubber-sand heap (pyvista / VTK, headless via EGL).

Figures of the kind of Wang, Deng & Taheri's Figure 8: the heap seen from the
side (``view="elevation"``, Figure 8(a, b)) and from above (``view="plan"``,
Figure 8(c, d)); the truncated heap from above (Figure 8(e, f)) is the plan
view of the truncated particles (:func:`post.segregation.truncate`).

Palettes
--------
* ``"paper"`` -- the paper's simulation colours: rubber green, sand blue, on
  a white background.
* ``"photo"`` -- a photograph of the experiment as :mod:`post.dip` expects
  it with its defaults: pure blue background (0, 0, 255), so the paper's rule
  "blue channel > 245" finds it; sand light beige (NTSC grey level ~0.73),
  rubber near black (~0.15), so the paper's threshold 0.35 separates them.
  The lighting is a single headlight with a high ambient term and a weak
  specular term: a sand pixel is never darker than ~0.40 (its rim, lit by
  the ambient term alone, the darkest sand particle of the per-particle shade
  spread) and a rubber highlight never brighter than ~0.27, so the DIP of a
  plan view classifies every pixel by the particle seen there.

Geometry
--------
Both views use a **parallel projection** (no perspective), so pixels map
linearly to metres: :class:`PixelGeometry` gives the pixel of the heap axis
and the size of a pixel in metres.  Pixel coordinates follow
:mod:`post.dip`: ``(x, y)`` = (column, row), origin at the centre of the
top-left pixel.  In the plan view the camera looks straight down the axis,
image right is +x and image up is +y (row numbers grow toward -y); in the
elevation view it looks along +y, image right is +x and image up is +z.

Particles are drawn as one mesh of sphere glyphs (``pv.Sphere(radius=1)``
scaled by each particle's radius), coloured per particle; anti-aliasing is
off, so every pixel shows one particle's colour or the background, which is
what makes the DIP of a rendering comparable with
:func:`post.segregation.plan_view_fractions`.
"""

from __future__ import annotations

import os

# before pyvista is imported: headless OpenGL through EGL (no X server)
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

from dataclasses import asdict, dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402
import pyvista as pv  # noqa: E402

__all__ = [
    "PALETTES",
    "VIEWS",
    "PixelGeometry",
    "make_plotter",
    "heap_glyphs",
    "render_heap",
    "render_funnel_and_heap",
    "save_png",
]

VIEWS = ("plan", "elevation")

#: Colours (R, G, B, 0-255) and surface lighting of each palette.  ``shade``
#: is the spread of a per-particle brightness factor (uniform in 1 +- shade),
#: as real grains differ in tone.
PALETTES = {
    "paper": {
        "background": (255, 255, 255),
        "sand": (45, 95, 215),
        "rubber": (40, 165, 60),
        "ambient": 0.3,
        "diffuse": 0.7,
        "specular": 0.3,
        "specular_power": 30.0,
        "shade": 0.0,
    },
    "photo": {
        "background": (0, 0, 255),
        "sand": (200, 186, 160),  # grey level 0.73
        "rubber": (38, 38, 38),  # grey level 0.15
        "ambient": 0.6,
        "diffuse": 0.4,
        "specular": 0.1,
        "specular_power": 20.0,
        "shade": 0.08,
    },
}

_MARGIN = 0.06  # field of view beyond the heap, as a fraction of its extent
_SHADE_SEED = 20240607  # per-particle tones are a fixed function of the particle order


@dataclass(frozen=True)
class PixelGeometry:
    """Map between a rendering's pixels and metres.

    ``axis_px`` ``(x, y)`` is, in the plan view, the pixel of the heap axis
    ``center`` (m); in the elevation view, ``x`` is the axis column and ``y``
    the row of the base plane ``z = base_z``.  ``metres_per_pixel`` is the
    same along both image axes (parallel projection); ``width``/``height`` the
    image size in pixels.
    """

    view: str
    width: int
    height: int
    metres_per_pixel: float
    axis_px: tuple[float, float]
    center: tuple[float, float]
    base_z: float

    def to_pixels(self, points) -> np.ndarray:
        """Pixel ``(x, y)`` ``(N, 2)`` of world points ``(N, 3)`` (m)."""
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        col = self.axis_px[0] + (pts[:, 0] - self.center[0]) / self.metres_per_pixel
        if self.view == "plan":
            row = self.axis_px[1] - (pts[:, 1] - self.center[1]) / self.metres_per_pixel
        else:
            row = self.axis_px[1] - (pts[:, 2] - self.base_z) / self.metres_per_pixel
        return np.column_stack([col, row])

    def length_to_pixels(self, length) -> float:
        """A length (m) in pixels, e.g. the heap base radius R for :func:`post.dip.analyse_image`."""
        return float(length) / self.metres_per_pixel

    def to_dict(self) -> dict:
        d = asdict(self)
        d["axis_px"], d["center"] = list(self.axis_px), list(self.center)
        return d


def _check(positions, radii, is_sand):
    p = np.asarray(positions, dtype=np.float64)
    r = np.asarray(radii, dtype=np.float64)
    s = np.asarray(is_sand)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0:
        raise ValueError(f"positions: expected a non-empty (N, 3) array, got shape {p.shape}")
    if r.shape != (len(p),) or np.any(~np.isfinite(r)) or np.any(r <= 0):
        raise ValueError(f"radii: expected ({len(p)},) positive values, got shape {r.shape}")
    if s.dtype != bool or s.shape != (len(p),):
        raise ValueError(f"is_sand: expected a ({len(p)},) bool array, got {s.dtype} {s.shape} "
                         f"(from particle types use `types == sand_type`)")
    return p, r, s


def _palette(palette: str) -> dict:
    if palette not in PALETTES:
        raise ValueError(f"palette: expected one of {tuple(PALETTES)}, got {palette!r}")
    return PALETTES[palette]


def heap_glyphs(
    positions, radii, is_sand, palette: str = "paper", *, theta_resolution: int = 20,
    phi_resolution: int = 11,
) -> pv.PolyData:
    """One mesh of sphere glyphs, point array ``"rgb"`` ``(M, 3) uint8`` per vertex.

    ``positions`` ``(N, 3)`` m, ``radii`` ``(N,)`` m, ``is_sand`` ``(N,)``
    bool.  An odd ``phi_resolution`` puts a ring of vertices on the equator,
    so the outline seen from above is a ``theta_resolution``-gon inscribed in
    the sphere's circle (a 20-gon covers 98.4 % of the disc).
    """
    p, r, s = _check(positions, radii, is_sand)
    pal = _palette(palette)
    colours = np.where(s[:, None], np.array(pal["sand"], float), np.array(pal["rubber"], float))
    if pal["shade"] > 0:
        tone = np.random.default_rng(_SHADE_SEED).uniform(1 - pal["shade"], 1 + pal["shade"], len(p))
        colours = colours * tone[:, None]
    cloud = pv.PolyData(p)
    cloud.point_data["radius"] = r
    cloud.point_data["rgb"] = np.clip(np.rint(colours), 0, 255).astype(np.uint8)
    sphere = pv.Sphere(radius=1.0, theta_resolution=int(theta_resolution),
                       phi_resolution=int(phi_resolution))
    return cloud.glyph(geom=sphere, scale="radius", orient=False)


def make_plotter(window_size=(800, 800)) -> pv.Plotter:
    """An off-screen plotter set up for :func:`render_heap`; reuse it for several views.

    The first frame of a new plotter compiles its shaders (seconds); later
    frames of the same plotter take milliseconds.  Close it when done.
    """
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size), lighting="none")
    # one colour per pixel: edge pixels must be either a particle's or the background's
    plotter.disable_anti_aliasing()
    # a single light from the camera: every particle is lit alike, whatever the view
    plotter.add_light(pv.Light(light_type="headlight"))
    return plotter


def _frame(bounds, view, center, base_z, window_size, extent):
    """Camera (position, focal point, up), parallel scale and the PixelGeometry."""
    (xmin, xmax, ymin, ymax, zmin, zmax) = bounds
    cx, cy = float(center[0]), float(center[1])
    width, height = int(window_size[0]), int(window_size[1])
    aspect = width / height
    depth = max(xmax - xmin, ymax - ymin, zmax - zmin)
    if view == "plan":
        half = max(abs(xmin - cx), abs(xmax - cx), abs(ymin - cy), abs(ymax - cy))
        half = (1 + _MARGIN) * half if extent is None else float(extent)
        scale = half * max(1.0, 1.0 / aspect)
        focal = (cx, cy, 0.5 * (zmin + zmax))
        position = (cx, cy, zmax + 2.0 * depth)
        up = (0.0, 1.0, 0.0)
        mpp = 2.0 * scale / height
        axis_px = (0.5 * (width - 1), 0.5 * (height - 1))
    else:
        half_x = max(abs(xmin - cx), abs(xmax - cx))
        lo, hi = min(zmin, base_z), zmax
        if extent is None:
            half_z = (0.5 + _MARGIN) * (hi - lo) + _MARGIN * half_x
            half_x *= 1 + _MARGIN
        else:
            half_x = half_z = float(extent)
        scale = max(half_z, half_x / aspect)
        zc = 0.5 * (lo + hi)
        focal = (cx, cy, zc)
        position = (cx, ymin - 2.0 * depth, zc)
        up = (0.0, 0.0, 1.0)
        mpp = 2.0 * scale / height
        axis_px = (0.5 * (width - 1), 0.5 * (height - 1) + (zc - base_z) / mpp)
    geometry = PixelGeometry(view, width, height, float(mpp),
                             (float(axis_px[0]), float(axis_px[1])), (cx, cy), float(base_z))
    return (position, focal, up), scale, geometry


def _render(meshes, view, palette, window_size, center, base_z, extent, plotter):
    if view not in VIEWS:
        raise ValueError(f"view: expected one of {VIEWS}, got {view!r}")
    pal = _palette(palette)
    own = plotter is None
    pl = make_plotter(window_size) if own else plotter
    try:
        if not own:
            # actors only: VTK does not re-light a scene whose lights were replaced
            pl.clear_actors()
            pl.window_size = list(window_size)
        pl.set_background(tuple(c / 255.0 for c in pal["background"]))
        bounds = np.array([m.bounds for m, _ in meshes], dtype=np.float64)
        box = (bounds[:, 0].min(), bounds[:, 1].max(), bounds[:, 2].min(),
               bounds[:, 3].max(), bounds[:, 4].min(), bounds[:, 5].max())
        for mesh, style in meshes:
            if style is None:
                pl.add_mesh(mesh, scalars="rgb", rgb=True, ambient=pal["ambient"],
                            diffuse=pal["diffuse"], specular=pal["specular"],
                            specular_power=pal["specular_power"], smooth_shading=True)
            else:
                pl.add_mesh(mesh, **style)
        camera, scale, geometry = _frame(box, view, center, base_z, window_size, extent)
        pl.enable_parallel_projection()
        pl.camera_position = camera
        pl.camera.parallel_scale = scale
        pl.renderer.ResetCameraClippingRange()
        # screenshot() renders only a plotter's first frame; later ones must be asked for
        pl.render()
        rgb = np.ascontiguousarray(pl.screenshot(return_img=True)[..., :3], dtype=np.uint8)
    finally:
        if own:
            pl.close()
    return rgb, geometry


def render_heap(
    positions,
    radii,
    is_sand,
    view: str = "plan",
    palette: str = "paper",
    window_size=(800, 800),
    *,
    center=(0.0, 0.0),
    base_z: float = 0.0,
    extent=None,
    theta_resolution: int = 20,
    phi_resolution: int = 11,
    plotter: pv.Plotter | None = None,
) -> tuple[np.ndarray, PixelGeometry]:
    """Render the particles off screen; return ``(rgb, pixel_geometry)``.

    Parameters
    ----------
    positions : ``(N, 3)`` particle centres (m).  radii : ``(N,)`` (m).
    is_sand : ``(N,)`` bool (from a dump: ``types == sand_type``).
    view : ``"plan"`` (from straight above, down the axis) or ``"elevation"``
        (from the side, looking along +y).
    palette : ``"paper"`` or ``"photo"`` (see the module docstring).
    window_size : ``(width, height)`` in pixels.
    center : heap axis ``(cx, cy)`` (m), at the image centre (plan view) or
        the centre column (elevation).  base_z : the base plane (m).
    extent : half the field of view (m) around the axis (plan view: the
        half-width of the shorter image side; elevation: half-width and
        half-height at least); default the heap's extent plus 6 %.  Fix it to
        render several heaps at one scale.
    theta_resolution, phi_resolution : sphere glyph resolution
        (:func:`heap_glyphs`).
    plotter : a plotter from :func:`make_plotter` to reuse (it is cleared
        first; saves the shader compilation of a new one); default a new
        plotter, closed afterwards.

    Returns
    -------
    rgb : ``(H, W, 3) uint8`` image, channel order **R, G, B** (as
        :func:`post.dip.analyse_image` takes it).
    pixel_geometry : :class:`PixelGeometry`.
    """
    glyphs = heap_glyphs(positions, radii, is_sand, palette, theta_resolution=theta_resolution,
                         phi_resolution=phi_resolution)
    return _render([(glyphs, None)], view, palette, window_size, center, base_z, extent, plotter)


def render_funnel_and_heap(
    positions,
    radii,
    is_sand,
    funnel: pv.PolyData,
    view: str = "elevation",
    palette: str = "paper",
    window_size=(800, 800),
    *,
    funnel_color=(150, 150, 150),
    funnel_opacity: float = 0.3,
    center=(0.0, 0.0),
    base_z: float = 0.0,
    extent=None,
    theta_resolution: int = 20,
    phi_resolution: int = 11,
    plotter: pv.Plotter | None = None,
) -> tuple[np.ndarray, PixelGeometry]:
    """As :func:`render_heap`, with the funnel drawn as a translucent surface.

    ``funnel``: the funnel surface in metres (e.g.
    :func:`post.funnel.funnel_mesh`); ``funnel_color`` RGB 0-255,
    ``funnel_opacity`` in (0, 1].  The field of view fits the heap and the
    funnel.  Translucency uses depth peeling (left enabled on a reused ``plotter``).
    """
    if not (0.0 < float(funnel_opacity) <= 1.0):
        raise ValueError(f"funnel_opacity must be in (0, 1], got {funnel_opacity}")
    glyphs = heap_glyphs(positions, radii, is_sand, palette, theta_resolution=theta_resolution,
                         phi_resolution=phi_resolution)
    style = {"color": tuple(c / 255.0 for c in funnel_color), "opacity": float(funnel_opacity),
             "ambient": 0.3, "diffuse": 0.6, "specular": 0.2, "smooth_shading": True}
    own = plotter is None
    pl = make_plotter(window_size) if own else plotter
    try:
        pl.enable_depth_peeling()
        return _render([(glyphs, None), (funnel, style)], view, palette, window_size, center,
                       base_z, extent, pl)
    finally:
        if own:
            pl.close()


def save_png(rgb, path) -> Path:
    """Write an ``(H, W, 3) uint8`` **RGB** image to ``path`` (PNG); return the path.

    Parent directories are created.  OpenCV writes B, G, R: the channels are
    swapped here, so the file shows the colours of ``rgb``.
    """
    a = np.asarray(rgb)
    if a.dtype != np.uint8 or a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"expected an (H, W, 3) uint8 RGB image, got {a.dtype} {a.shape}")
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"{path}: expected a .png path")
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), cv2.cvtColor(a, cv2.COLOR_RGB2BGR)):
        raise OSError(f"{path}: cv2.imwrite failed")
    return path
