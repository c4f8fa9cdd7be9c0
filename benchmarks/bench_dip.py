"""Benchmark of post.dip on a full-size synthetic photograph (prints figures, no pass/fail).

Usage (from the project root)::

    .venv/bin/python benchmarks/bench_dip.py [--width 5184] [--height 3456]
                                             [--repeat 5] [--threshold 0.35|otsu]
                                             [--background hue|paper]

Generates a synthetic heap photograph (tests/synthetic_photo.py), writes it as
PNG and JPEG to a temporary directory, times reading each file
(``post.dip.read_image``) and the end-to-end analysis
(``post.dip.analyse_image``, background mask to Cs, heap detection included)
over several repetitions, and prints megapixels, median / min seconds,
megapixels per second, the peak traced Python memory of one analysis
(tracemalloc: numpy/OpenCV-Python buffers; OpenCV-internal temporaries are
not traced) and the process peak RSS.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import tempfile
import time
import tracemalloc

import cv2

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from post import dip  # noqa: E402
from tests.synthetic_photo import synthetic_heap_photo  # noqa: E402


def _times(fn, repeat):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = fn()
        out.append(time.perf_counter() - t0)
    return out, res


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--width", type=int, default=5184)
    p.add_argument("--height", type=int, default=3456)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--threshold", default="0.35")
    p.add_argument("--background", default="hue", choices=("hue", "paper", "blue"))
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args(argv)
    thr = "otsu" if a.threshold == "otsu" else float(a.threshold)

    print(f"OpenCV {cv2.__version__}, cv2 threads {cv2.getNumThreads()}, "
          f"CPUs {os.cpu_count()}")
    t0 = time.perf_counter()
    photo = synthetic_heap_photo(a.width, a.height, seed=a.seed,
                                 particle_radius=min(a.width, a.height) / 160)
    print(f"synthetic photo {a.width} x {a.height} generated in "
          f"{time.perf_counter() - t0:.1f} s")
    mpix = a.width * a.height / 1e6

    with tempfile.TemporaryDirectory() as tmp:
        bgr = cv2.cvtColor(photo.rgb, cv2.COLOR_RGB2BGR)
        files = {"png": os.path.join(tmp, "heap.png"), "jpeg q90": os.path.join(tmp, "heap.jpg")}
        cv2.imwrite(files["png"], bgr)
        cv2.imwrite(files["jpeg q90"], bgr, [cv2.IMWRITE_JPEG_QUALITY, 90])
        for name, path in files.items():
            ts, _ = _times(lambda: dip.read_image(path), a.repeat)
            print(f"read {name:8s} ({os.path.getsize(path) / 1e6:5.1f} MB): "
                  f"median {statistics.median(ts):.3f} s")
        rgb = dip.read_image(files["png"])

    dip.analyse_image(rgb, threshold=thr, background=a.background)  # warm-up
    ts, res = _times(lambda: dip.analyse_image(rgb, threshold=thr, background=a.background),
                     a.repeat)
    med = statistics.median(ts)
    tracemalloc.start()
    dip.analyse_image(rgb, threshold=thr, background=a.background)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB -> MB (Linux)

    ti, to = photo.truth_fractions()
    print(f"analyse_image {mpix:.1f} MP (threshold={thr}, background={a.background}), "
          f"{a.repeat} runs: median {med:.3f} s, min {min(ts):.3f} s, "
          f"{mpix / med:.1f} MP/s")
    print(f"peak traced memory of one analysis {peak / 1e6:.0f} MB "
          f"(image itself {rgb.nbytes / 1e6:.0f} MB); process peak RSS {rss:.0f} MB")
    print(f"result: W_I {res.sand_fraction_inner:.4f} (truth {ti:.4f}), "
          f"W_O {res.sand_fraction_outer:.4f} (truth {to:.4f}), Cs {res.Cs:.4f}; "
          f"centre error ({res.center[0] - photo.center[0]:+.2f}, "
          f"{res.center[1] - photo.center[1]:+.2f}) px, radius error "
          f"{100 * (res.radius / photo.radius - 1):+.2f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
