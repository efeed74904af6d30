"""The paper's APR experiment on one or more scenes: each scene x seed x training set through
apr.py, then one table per scene of the median errors per query camera, mean and spread over seeds
(docs/apr.md).

    python3 examples/apr/experiment.py data/hall data/concourse --out runs --seeds 0,1,2 --train refs,vc2 [apr.py options]
"""
import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import apr  # noqa: E402

CAMERAS = ("360", "pinhole", "fisheye1", "fisheye2", "fisheye3")


def fmt(values, digits):
    v = np.array([np.inf if x is None else x for x in values], float)
    if len(v) == 1:
        return f"{v[0]:.{digits}f}"
    return f"{v.mean():.{digits}f} ± {v.std(ddof=1):.{digits}f}"


def mean_centre_guess(scene_root):
    """Median distance (m) of the query centres from the references' mean centre: the error of a
    regressor that predicts that one place for every query, the table's yardstick."""
    sc = apr.vircam.open_loc360_scene(str(scene_root))
    refs = [p.center_in_world for s in sc.find("mapping") if s.camera_pose_json is not None
            for p in apr.vircam.read_poses(s.camera_pose_json, "360loc-json").values()]
    mean = np.mean(refs, 0)
    queries = [p.center_in_world for s in apr.query_sequences(scene_root)
               for p in apr.vircam.read_poses(s.camera_pose_json, "360loc-json").values()]
    return float(np.median([np.linalg.norm(q - mean) for q in queries]))


def table(runs, scene, modes, seeds, guess=None):
    """Markdown: per query camera (all queries, day + night), median t (m) / R (deg), mean ± sample
    standard deviation over the seeds, one column per training set."""
    lines = [f"### {scene} (seeds {', '.join(map(str, seeds))})", "",
             "| camera | " + " | ".join(f"{m}: median t (m) / R (°)" for m in modes) + " | per seed, " + " / ".join(modes) + " (t m) |",
             "|---|" + "---|" * (len(modes) + 1)]
    for cam in CAMERAS:
        cells, per_seed = [], []
        for m in modes:
            g = [runs[(scene, m, s)]["groups"][cam]["all"] for s in seeds]
            cells.append(fmt([x["median_translation_m"] for x in g], 2) + " / " + fmt([x["median_rotation_deg"] for x in g], 1))
            per_seed.append(" ".join(f"{x['median_translation_m']:.2f}" for x in g))
        lines.append(f"| {cam} | " + " | ".join(cells) + " | " + " / ".join(per_seed) + " |")
    # the training references themselves (apr.reference_errors): what the model fits
    cells, per_seed = [], []
    for m in modes:
        g = [runs[(scene, m, s)]["references_error"] for s in seeds]
        cells.append(fmt([x["median_translation_m"] for x in g], 2) + " / " + fmt([x["median_rotation_deg"] for x in g], 1))
        per_seed.append(" ".join(f"{x['median_translation_m']:.2f}" for x in g))
    lines.append("| references (training set) | " + " | ".join(cells) + " | " + " / ".join(per_seed) + " |")
    if guess is not None:
        lines += ["", f"(The references' mean centre for every query: a median of {guess:.2f} m.)"]
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scenes", nargs="+")
    p.add_argument("--out", required=True)
    p.add_argument("--seeds", default="0,1,2")
    p.add_argument("--train", default="refs,vc2", help="training sets, from refs, vc2, precomputed")
    args, rest = p.parse_known_args(argv)
    seeds = [int(s) for s in args.seeds.split(",")]
    modes = args.train.split(",")
    runs = {}
    for scene in args.scenes:
        name = Path(scene).name
        for seed in seeds:
            for m in modes:
                out = Path(args.out) / name / f"{m}_seed{seed}"
                if not (out / "run.json").exists():  # resume: a finished run is kept
                    apr.main([scene, "--out", str(out), "--train", m, "--seed", str(seed)] + rest)
                runs[(name, m, seed)] = json.loads((out / "run.json").read_text())
                r = runs[(name, m, seed)]
                print(f"{name} {m} seed {seed}: {r['train_seconds']} s, loss {r['loss_first']:.2f} -> {r['loss_last']:.2f}", flush=True)
    text = "\n\n".join(table(runs, Path(s).name, modes, seeds, mean_centre_guess(s)) for s in args.scenes)
    tmp = Path(args.out) / f".table.md.tmp.{os.getpid()}"
    tmp.write_text(text + "\n")
    os.replace(tmp, Path(args.out) / "table.md")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
