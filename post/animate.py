"""Heap-formation animations (GIF) from a heap run's snapshots.

    python -m post.animate RUN_DIR --out FILE.gif [--materials sand rubber] [--every K] [--size W H] [--fps F]

``RUN_DIR`` is a heap run directory (``results/repose/runs/<case>/n<N>/rf-.../seed<k>/``, or any
directory with ``snapshots/heap_<step>.vtk`` and ``snapshots/funnel_<step>.stl``), the
``snapshots/`` directory itself, or a heap JSON of the repose study (its ``"workdir"`` is the run
directory, relative to the current directory when relative).

LIGGGHTS writes ``heap_<step>.vtk`` (``dump custom/vtk``: points = particle centres in m, point
arrays ``id``, ``type``, ``radius`` in m, ``mass``, ...) and ``funnel_<step>.stl`` (``dump
mesh/stl``, metres) at the same steps; its ``heap_boundingBox_<step>.vtk`` files are ignored.
Particle types 1..n are the case's materials in the order of its composition (the wall type,
last, has no particles).

Every frame is drawn with one fixed camera (computed from all frames), so the heap does not jump:
a parallel projection seen from the side (-y) and slightly above. Particles are sphere glyphs
scaled by their radius, one fixed colour per type (``sand`` and ``rubber`` keep the colours of
:data:`post.render.PALETTES` ``"paper"`` whatever their type number), the funnel a translucent
grey surface, the base a light grey disc, the step (and the time when ``heap.json`` gives the
time step) in the top-left corner, a legend of the materials when their names are given.

The GIF is written with Pillow (a dependency of matplotlib; ``imageio``, which pyvista's
``open_gif`` needs, is not a dependency of this project) under a temporary name in the target's
directory, renamed when complete: a failed or killed run never leaves a partial GIF under the
final name (a killed one may leave its hidden ``.<name>.<pid>.tmp``).
"""

from __future__ import annotations

import os

# before pyvista is imported: headless OpenGL through EGL (no X server), as in post.render
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import re  # noqa: E402
import sys  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Sequence  # noqa: E402

import numpy as np  # noqa: E402
import pyvista as pv  # noqa: E402

from post import cli  # noqa: E402
from post.render import PALETTES  # noqa: E402

__all__ = [
    "Frame",
    "Camera",
    "TYPE_COLOURS",
    "NAMED_COLOURS",
    "snapshots_dir",
    "list_frames",
    "subsample",
    "read_particles",
    "read_funnel",
    "run_timestep",
    "type_colours",
    "scene_bounds",
    "fixed_camera",
    "make_plotter",
    "render_frame",
    "write_gif",
    "animate_run",
    "main",
]

_HEAP = re.compile(r"^heap_(\d+)\.vtk$")
_FUNNEL = re.compile(r"^funnel_(\d+)\.stl$")

#: Colour (R, G, B, 0-255) of particle type ``k`` (1-based) is ``TYPE_COLOURS[(k - 1) % 8]``
#: unless its material is named in :data:`NAMED_COLOURS`.
TYPE_COLOURS = [
    (45, 95, 215), (40, 165, 60), (220, 120, 30), (200, 50, 50),
    (140, 90, 190), (120, 80, 60), (220, 110, 180), (110, 110, 110),
]
#: Materials with a colour of their own (the paper's simulation colours, :mod:`post.render`).
NAMED_COLOURS = {"sand": PALETTES["paper"]["sand"], "rubber": PALETTES["paper"]["rubber"]}

_BACKGROUND = (255, 255, 255)
_FUNNEL_COLOUR = (150, 150, 150)
_FLOOR_COLOUR = (195, 195, 190)
_MARGIN = 0.08  # field of view beyond the scene, as a fraction of its extent


@dataclass(frozen=True)
class Frame:
    """One snapshot: its LIGGGHTS ``step`` (int), the particle dump ``heap`` (``heap_<step>.vtk``)
    and the funnel mesh ``funnel`` (``funnel_<step>.stl``, or None when that step has none)."""

    step: int
    heap: Path
    funnel: Path | None


@dataclass(frozen=True)
class Camera:
    """A fixed parallel-projection camera: ``position``, ``focal_point`` (m), ``view_up`` (unit
    vector) and ``parallel_scale`` (m, half the height of the field of view)."""

    position: tuple[float, float, float]
    focal_point: tuple[float, float, float]
    view_up: tuple[float, float, float]
    parallel_scale: float


# --------------------------------------------------------------------------- frames


def snapshots_dir(run_dir) -> Path:
    """The directory holding the snapshots of ``run_dir``: ``run_dir/snapshots`` when it exists,
    else ``run_dir`` itself. Raises ``ValueError`` (naming it) when ``run_dir`` is not a directory."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ValueError(f"{run_dir}: not a directory (expected a heap run directory with snapshots/)")
    sub = run_dir / "snapshots"
    return sub if sub.is_dir() else run_dir


def list_frames(run_dir, min_frames: int = 2) -> list[Frame]:
    """The snapshot frames of a heap run, in increasing step order (numeric: ``heap_20`` before
    ``heap_100``).

    Each ``heap_<step>.vtk`` is paired with ``funnel_<step>.stl`` of the same step; a step without
    a funnel mesh gets ``funnel=None`` (that frame is drawn without a funnel). Funnel meshes
    without a heap dump, ``heap_boundingBox_*.vtk`` and other files are ignored.

    Raises ``ValueError`` naming the directory when it has fewer than ``min_frames`` heap
    snapshots (none at all, or a single one: not an animation).
    """
    where = snapshots_dir(run_dir)
    heaps, funnels = {}, {}
    for p in where.iterdir():
        if (m := _HEAP.match(p.name)) and p.is_file():
            heaps[int(m.group(1))] = p
        elif (m := _FUNNEL.match(p.name)) and p.is_file():
            funnels[int(m.group(1))] = p
    if len(heaps) < min_frames:
        found = "no heap snapshots" if not heaps else f"{len(heaps)} heap snapshot (need at least {min_frames})"
        raise ValueError(f"{where}: {found} (heap_<step>.vtk); nothing to animate")
    return [Frame(step, heaps[step], funnels.get(step)) for step in sorted(heaps)]


def subsample(frames: Sequence[Frame], every: int) -> list[Frame]:
    """Every ``every``-th frame (the first, the ``every``+1-th, ...), plus the last frame so the
    settled heap is always shown. ``every`` >= 1; ``every=1`` keeps all frames."""
    every = int(every)
    if every < 1:
        raise ValueError(f"every: expected an integer >= 1, got {every}")
    kept = list(frames[::every])
    if frames and kept[-1] is not frames[-1]:
        kept.append(frames[-1])
    return kept


def _read(path: Path):
    """``pv.read`` without VTK's console warnings (an empty dump warns "No points read!")."""
    import vtk

    vtk.vtkObject.GlobalWarningDisplayOff()
    try:
        return pv.read(str(path))
    finally:
        vtk.vtkObject.GlobalWarningDisplayOn()


def read_particles(path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Particles of one ``heap_<step>.vtk``: ``positions`` ``(N, 3)`` float64 (m), ``radii``
    ``(N,)`` float64 (m), ``types`` ``(N,)`` int (1-based LIGGGHTS types).

    A dump with no particles (LIGGGHTS's step-0 snapshot, before insertion) gives N = 0.
    Raises ``ValueError`` naming the file when it has particles but no ``radius`` or ``type``.
    """
    path = Path(path)
    mesh = _read(path)
    n = int(mesh.n_points)
    if n == 0:
        return np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=int)
    missing = [k for k in ("radius", "type") if k not in mesh.point_data]
    if missing:
        raise ValueError(f"{path}: no point array {missing} (arrays: {list(mesh.point_data.keys())})")
    positions = np.asarray(mesh.points, dtype=np.float64).reshape(-1, 3)
    radii = np.asarray(mesh.point_data["radius"], dtype=np.float64).reshape(-1)
    types = np.rint(np.asarray(mesh.point_data["type"], dtype=np.float64).reshape(-1)).astype(int)
    return positions, radii, types


def read_funnel(path) -> pv.PolyData | None:
    """The funnel surface of one ``funnel_<step>.stl`` (m), or None for ``path=None`` or an
    empty mesh."""
    if path is None:
        return None
    mesh = _read(Path(path))
    return mesh if mesh.n_points else None


def run_timestep(run_dir) -> float | None:
    """The time step (s) of a heap run, from its ``heap.json`` (``timestep_s``), or None."""
    try:
        return float(json.loads((Path(run_dir) / "heap.json").read_text())["timestep_s"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


# --------------------------------------------------------------------------- colours and camera


def type_colours(n_types: int, materials: Sequence[str] | None = None) -> dict[int, tuple[int, int, int]]:
    """Type (1-based) -> colour (R, G, B, 0-255) for types ``1..n_types``.

    ``materials[k - 1]`` names type ``k``; a material of :data:`NAMED_COLOURS` keeps its colour,
    any other type gets :data:`TYPE_COLOURS` by its number.
    """
    names = list(materials or [])
    out = {}
    for k in range(1, int(n_types) + 1):
        name = names[k - 1] if k <= len(names) else None
        out[k] = tuple(NAMED_COLOURS.get(name, TYPE_COLOURS[(k - 1) % len(TYPE_COLOURS)]))
    return out


def scene_bounds(frames: Sequence[Frame], trim: float = 0.002) -> tuple[np.ndarray, float | None]:
    """The box every frame is framed in, and the base level.

    Returns ``(bounds, base_z)``: ``bounds`` ``(6,)`` = xmin, xmax, ymin, ymax, zmin, zmax (m), the
    union over all frames of the funnel meshes and of the particles (sphere surfaces); in x and y
    the particles' ``trim`` and ``1 - trim`` quantiles of each frame, so a few particles rolling
    away over the base do not shrink the heap in the picture. ``base_z`` is the lowest particle
    bottom (``z - r``) of all frames (m; the base plate the heap lies on), None without particles.
    """
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    base = np.inf
    for frame in frames:
        funnel = read_funnel(frame.funnel)
        if funnel is not None:
            b = np.asarray(funnel.bounds, dtype=np.float64)
            lo, hi = np.minimum(lo, b[0::2]), np.maximum(hi, b[1::2])
        positions, radii, _ = read_particles(frame.heap)
        if len(radii) == 0:
            continue
        q = np.quantile(positions[:, :2], [trim, 1.0 - trim], axis=0)
        r = float(radii.max())
        lo[:2], hi[:2] = np.minimum(lo[:2], q[0] - r), np.maximum(hi[:2], q[1] + r)
        lo[2] = min(lo[2], float((positions[:, 2] - radii).min()))
        hi[2] = max(hi[2], float((positions[:, 2] + radii).max()))
        base = min(base, float((positions[:, 2] - radii).min()))
    if not np.all(np.isfinite(lo)):
        raise ValueError("no particles and no funnel in any frame: nothing to frame")
    return np.column_stack([lo, hi]).reshape(-1), (base if math.isfinite(base) else None)


def fixed_camera(bounds, window_size=(640, 480), elevation_deg: float = 20.0,
                 margin: float = _MARGIN) -> Camera:
    """A parallel-projection camera that shows the whole box ``bounds`` (m, as
    :func:`scene_bounds`) in a ``window_size`` ``(width, height)`` pixel image.

    It looks at the box centre from the -y side, ``elevation_deg`` above the horizontal, image
    right = +x; ``margin`` is the free border as a fraction of the box's projected extent.
    """
    b = np.asarray(bounds, dtype=np.float64).reshape(3, 2)
    centre = b.mean(axis=1)
    el = math.radians(float(elevation_deg))
    view = np.array([0.0, -math.cos(el), math.sin(el)])  # from the focal point to the camera
    up = np.array([0.0, math.sin(el), math.cos(el)])
    right = np.array([1.0, 0.0, 0.0])
    corners = np.array([[x, y, z] for x in b[0] for y in b[1] for z in b[2]]) - centre
    half_w = float(np.abs(corners @ right).max())
    half_h = float(np.abs(corners @ up).max())
    aspect = float(window_size[0]) / float(window_size[1])
    scale = (1.0 + margin) * max(half_h, half_w / aspect, 1e-9)
    distance = 4.0 * float(np.linalg.norm(b[:, 1] - b[:, 0])) + 1e-3
    position = centre + distance * view
    return Camera(tuple(map(float, position)), tuple(map(float, centre)), tuple(map(float, up)), float(scale))


# --------------------------------------------------------------------------- rendering


def make_plotter(window_size=(640, 480)) -> pv.Plotter:
    """An off-screen plotter for :func:`render_frame` (white background). Reuse it for every frame
    of an animation; close it when done.

    No anti-aliasing, no depth peeling (with pyvista's default multisampling, depth peeling drew
    no translucent surface at all in headless EGL/Mesa rendering; one translucent funnel needs no
    sorting).
    """
    pl = pv.Plotter(off_screen=True, window_size=[int(window_size[0]), int(window_size[1])])
    pl.set_background(tuple(c / 255.0 for c in _BACKGROUND))
    # multisampling doubles the cost of a frame in software (Mesa) rendering; a GIF's 256 colours
    # hide the difference
    pl.disable_anti_aliasing()
    pl.enable_parallel_projection()
    return pl


def _glyphs(positions, radii, types, colours) -> pv.PolyData:
    cloud = pv.PolyData(np.asarray(positions, dtype=np.float64))
    cloud.point_data["radius"] = np.asarray(radii, dtype=np.float64)
    grey = TYPE_COLOURS[-1]  # a type outside 1..n (none in a heap dump)
    rgb = np.array([colours.get(int(k), grey) for k in types], dtype=np.uint8).reshape(-1, 3)
    cloud.point_data["rgb"] = rgb
    # 42 vertices a sphere: a 2 mm grain is a few pixels wide in a 640 x 480 frame
    sphere = pv.Sphere(radius=1.0, theta_resolution=10, phi_resolution=6)
    return cloud.glyph(geom=sphere, scale="radius", orient=False)


def render_frame(
    positions,
    radii,
    types,
    funnel: pv.PolyData | None,
    camera: Camera,
    *,
    materials: Sequence[str] | None = None,
    window_size=(640, 480),
    label: str | None = None,
    base_z: float | None = None,
    base_radius: float = 0.05,
    funnel_opacity: float = 0.25,
    plotter: pv.Plotter | None = None,
) -> np.ndarray:
    """Render one frame off screen; return the image ``(H, W, 3)`` uint8, channels R, G, B.

    ``positions`` ``(N, 3)`` m, ``radii`` ``(N,)`` m, ``types`` ``(N,)`` 1-based particle types
    (N may be 0: only the funnel is drawn). ``funnel``: the funnel surface (m) drawn translucent
    (``funnel_opacity`` in (0, 1]), or None for none. ``camera``: :func:`fixed_camera`, the same
    for every frame. ``materials``: names of types 1..n (colours by :func:`type_colours`, and a
    legend naming them); None: colours by type number, no legend. ``label``: text in the top-left
    corner (e.g. the step). ``base_z``: the base plane's height (m), drawn as a light grey disc
    of ``base_radius`` (m) under the camera's focal point; None: no base. ``plotter``: from
    :func:`make_plotter` to reuse (saves the shader compilation of a new one per frame; its
    window size is set to ``window_size``, its previous frame's actors replaced); default a new
    plotter, closed afterwards.
    """
    if not (0.0 < float(funnel_opacity) <= 1.0):
        raise ValueError(f"funnel_opacity must be in (0, 1], got {funnel_opacity}")
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    radii = np.asarray(radii, dtype=np.float64).reshape(-1)
    types = np.asarray(types).reshape(-1)
    if not (len(radii) == len(types) == len(positions)):
        raise ValueError(f"positions {positions.shape}, radii {radii.shape} and types {types.shape} differ in length")
    n_types = max([len(materials or [])] + [int(types.max()) if len(types) else 0])
    colours = type_colours(n_types, materials)
    own = plotter is None
    pl = make_plotter(window_size) if own else plotter
    try:
        if list(pl.window_size) != [int(window_size[0]), int(window_size[1])]:
            pl.window_size = [int(window_size[0]), int(window_size[1])]  # (this renders)
        for name in ("particles", "funnel", "base", "label"):
            pl.remove_actor(name, render=False)
        entries = [] if pl.legend is None else [pl.legend.GetEntryString(i) for i in range(pl.legend.GetNumberOfEntries())]
        if pl.legend is not None and entries != list(materials or []):
            pl.remove_legend(render=False)
        if len(radii):
            pl.add_mesh(_glyphs(positions, radii, types, colours), scalars="rgb", rgb=True, name="particles",
                        smooth_shading=True, specular=0.2, reset_camera=False, render=False)
        if funnel is not None:
            pl.add_mesh(funnel, color=tuple(c / 255.0 for c in _FUNNEL_COLOUR), opacity=float(funnel_opacity),
                        name="funnel", smooth_shading=True, reset_camera=False, render=False)
        if base_z is not None:
            fx, fy, _ = camera.focal_point
            disc = pv.Disc(center=(fx, fy, float(base_z)), inner=0.0, outer=float(base_radius), normal=(0, 0, 1),
                           c_res=96)
            pl.add_mesh(disc, color=tuple(c / 255.0 for c in _FLOOR_COLOUR), name="base",
                        reset_camera=False, render=False)
        if label:
            font_size = max(7, int(round(pl.window_size[1] / 40)))  # 12 points in a 480-pixel-high frame
            pl.add_text(label, position="upper_left", font_size=font_size, color="black", name="label", render=False)
        if materials and pl.legend is None:  # (adding a legend renders: once per plotter)
            pl.add_legend(labels=[[m, tuple(c / 255.0 for c in colours[k])] for k, m in enumerate(materials, 1)],
                          bcolor="white", face="circle", size=(0.2, 0.08 * (len(materials) + 1)),
                          loc="upper right")
        pl.camera.position = camera.position
        pl.camera.focal_point = camera.focal_point
        pl.camera.up = camera.view_up
        pl.camera.parallel_projection = True
        pl.camera.parallel_scale = camera.parallel_scale
        pl.renderer.ResetCameraClippingRange()
        pl.render()
        return np.ascontiguousarray(pl.screenshot(return_img=True)[..., :3], dtype=np.uint8)
    finally:
        if own:
            pl.close()


def write_gif(images: Sequence[np.ndarray], out, fps: float = 10.0, loop: int = 0) -> Path:
    """Write ``images`` (each ``(H, W, 3)`` uint8 RGB, all one size) as an animated GIF ``out``.

    ``fps`` frames per second (GIF delays are whole centiseconds), ``loop`` 0 = forever. Written to
    a temporary file in ``out``'s directory (created) and renamed to ``out`` when complete; on any
    error the temporary file is removed and ``out`` is left as it was. Pillow stores two
    consecutive pixel-identical images as one longer frame (the step label of
    :func:`animate_run` keeps every frame distinct). Returns ``out``.
    """
    from PIL import Image

    out = Path(out)
    if len(images) < 2:
        raise ValueError(f"{out}: {len(images)} image(s); an animation needs at least 2")
    shapes = {np.asarray(a).shape for a in images}
    if len(shapes) != 1 or len(next(iter(shapes))) != 3 or next(iter(shapes))[2] != 3:
        raise ValueError(f"{out}: expected (H, W, 3) images of one size, got shapes {sorted(shapes)}")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    try:
        frames = [Image.fromarray(np.asarray(a, dtype=np.uint8), "RGB") for a in images]
        frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:],
                       duration=max(20, int(round(1000.0 / float(fps)))), loop=int(loop), disposal=1)
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    return out


def animate_run(
    run_dir,
    out,
    *,
    materials: Sequence[str] | None = None,
    every: int = 1,
    window_size=(640, 480),
    fps: float = 10.0,
    elevation_deg: float = 20.0,
) -> dict:
    """Animate a heap run: every ``every``-th snapshot (and the last), one fixed camera, a GIF.

    ``run_dir``: see :func:`snapshots_dir`; ``out``: the ``.gif`` path; ``materials``: names of
    particle types 1..n (the case's composition order); ``window_size`` ``(W, H)`` pixels.
    Refuses (``ValueError`` naming the directory) with fewer than 2 snapshots. Returns a summary:
    ``out``, ``frames`` (count), ``steps`` (the LIGGGHTS steps drawn), ``missing_funnel`` (steps
    drawn without a funnel mesh), ``window_size``.
    """
    out = Path(out)
    if out.suffix.lower() != ".gif":
        raise ValueError(f"{out}: expected a .gif path")
    frames = subsample(list_frames(run_dir), every)
    bounds, base_z = scene_bounds(frames)
    # the base disc drawn under the heap: the scene's footprint and a margin; the camera shows it whole
    cx, cy = 0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3])
    base_radius = 0.5 * (1.0 + _MARGIN) * max(bounds[1] - bounds[0], bounds[3] - bounds[2])
    framed = np.array([cx - base_radius, cx + base_radius, cy - base_radius, cy + base_radius,
                       bounds[4], bounds[5]])
    camera = fixed_camera(framed, window_size, elevation_deg=elevation_deg)
    where = snapshots_dir(run_dir)
    dt = run_timestep(where.parent) or run_timestep(where)
    images = []
    pl = make_plotter(window_size)
    try:
        for frame in frames:
            positions, radii, types = read_particles(frame.heap)
            label = f"step {frame.step}" + (f"   t = {frame.step * dt:.3f} s" if dt else "")
            label += f"   {len(radii)} particles"
            images.append(render_frame(positions, radii, types, read_funnel(frame.funnel), camera,
                                       materials=materials, window_size=window_size, label=label,
                                       base_z=base_z, base_radius=base_radius, plotter=pl))
    finally:
        pl.close()
    write_gif(images, out, fps=fps)
    return {"out": str(out), "frames": len(images), "steps": [f.step for f in frames],
            "missing_funnel": [f.step for f in frames if f.funnel is None],
            "window_size": [int(window_size[0]), int(window_size[1])]}


# --------------------------------------------------------------------------- command line


def _run_dir_of(arg: str) -> Path:
    """A run directory, or the ``"workdir"`` of a repose heap JSON."""
    path = Path(arg)
    if path.is_file() and path.suffix == ".json":
        try:
            workdir = json.loads(path.read_text())["workdir"]
        except (ValueError, KeyError, TypeError) as error:
            raise ValueError(f"{path}: not a heap JSON with a 'workdir' ({error})") from None
        return Path(workdir)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m post.animate", description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", help="heap run directory (with snapshots/), its snapshots/, or a repose heap JSON")
    parser.add_argument("--out", required=True, help="the GIF to write")
    parser.add_argument("--materials", nargs="+", default=None,
                        help="names of particle types 1..n (the case's composition order), for colours and legend")
    parser.add_argument("--every", type=int, default=1, help="keep every K-th snapshot (and the last); default 1")
    parser.add_argument("--size", type=int, nargs=2, default=(640, 480), metavar=("W", "H"),
                        help="image size in pixels; default 640 480")
    parser.add_argument("--fps", type=float, default=10.0, help="frames per second; default 10")
    args = parser.parse_args(argv)
    if args.every < 1 or min(args.size) < 16 or args.fps <= 0:
        parser.error("--every must be >= 1, --size at least 16 16, --fps > 0")
    try:
        summary = animate_run(_run_dir_of(args.run_dir), args.out, materials=args.materials, every=args.every,
                              window_size=tuple(args.size), fps=args.fps)
    except ValueError as error:
        return cli.refuse(f"post.animate: {error}")
    missing = f"; no funnel mesh at steps {summary['missing_funnel']}" if summary["missing_funnel"] else ""
    print(f"{summary['out']}: {summary['frames']} frames (steps {summary['steps'][0]}-{summary['steps'][-1]}){missing}",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
