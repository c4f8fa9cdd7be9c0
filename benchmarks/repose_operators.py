"""Every angle-of-repose operator on heap dumps already simulated, and their paired differences.

    python benchmarks/repose_operators.py RUNS_DIR [RUNS_DIR ...]

Each ``final.vtk`` under the directories is one heap; a heap's case is the directory name above
``n<particles>`` (the layout of ``post.repose_study.run_dir``). Prints one row per heap and the
table of ``post.repose_study.method_differences`` (threshold: the repose table's).
"""

import sys
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from post import config, repose  # noqa: E402
from post.dumps import read_dump  # noqa: E402
from post.repose_study import method_differences  # noqa: E402


def main(dirs):
    threshold = config.load_tables(Path(__file__).resolve().parents[1], "default")["repose"]["analysis"]["disagreement_deg"]
    rows = []
    for root in dirs:
        for dump in sorted(Path(root).rglob("final.vtk")):
            case = next(p.parent.name for p in dump.parents if p.name.startswith("n") and p.name[1:].isdigit())
            positions, radii, _ = read_dump(dump)
            result = repose.measure_repose(positions, radii, disagreement_threshold_deg=threshold)
            rows.append({"dump": str(dump.parent), "case": f"{case} ({Path(root).name})", "n": len(radii),
                         **{k: v for k, v in result.to_dict().items() if not isinstance(v, list)}})
    runs = pd.DataFrame(rows)
    for key in ("angle_slicing_deg", "angle_conefit_deg", "angle_lab_deg", "angle_slicing_c2max_deg"):
        runs[key] = pd.to_numeric(runs[key], errors="coerce")
    pd.set_option("display.width", 200)
    print(runs[["case", "n", "no_slope", "angle_slicing_deg", "angle_slicing_c2max_deg", "angle_conefit_deg",
                "angle_lab_deg", "apex_height", "lab_diameter"]].round(4).to_string(index=False))
    print()
    print(method_differences(runs, threshold).round(3).to_string(index=False))


if __name__ == "__main__":
    main(sys.argv[1:])
