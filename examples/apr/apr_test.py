# The APR training and evaluation (examples/apr/apr.py, docs/apr.md): a few training steps lower
# the loss, and the results files it writes are what `vircam eval` reads.
import json
import os
import subprocess
import sys

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="python3-torch is not installed (tools/setup.sh installs it)")
pytest.importorskip("torchvision", reason="python3-torchvision is not installed (tools/setup.sh installs it)")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vircam  # noqa: E402
import apr  # noqa: E402
from vc2 import Frames  # noqa: E402
from vc2_test import world_from_cam  # noqa: E402

torch.set_num_threads(1)


# The transformer heads learn more slowly from scratch (measured: 3.22 -> 2.50 in 20 steps).
@pytest.mark.parametrize("model,steps", [("posenet", 20), ("mstransformer", 40)])
def test_a_few_training_steps_lower_the_loss(tmp_path, model, steps):
    rng = np.random.default_rng(0)
    seq = tmp_path / "mapping" / "daytime_360_0"
    (seq / "image").mkdir(parents=True)
    poses = {}
    for i in range(4):  # smooth random panoramas: something to tell the frames apart
        small = rng.integers(0, 256, (4, 8, 3)).astype(np.uint8)
        vircam.write_image(seq / "image" / f"{i}.png", np.ascontiguousarray(small.repeat(16, 0).repeat(16, 1)))
        poses[f"{i}.png"] = world_from_cam(i).tolist()
    (seq / "camera_pose.json").write_text(json.dumps(poses))
    frames = Frames(tmp_path, pano_width=128)
    args = apr.main_parser().parse_args([str(tmp_path), "--out", str(tmp_path / "run"), "--train", "refs", "--steps", str(steps),
                                         "--batch", "8", "--size", "32", "--backbone", "resnet18", "--lr", "1e-3",
                                         "--model", model])
    net, norm, history = apr.train(frames, args, log=lambda s: None)
    # fixed batches, before and after: the loss of the same images and labels, in eval mode
    fixed = apr.TrainingSet(frames, "refs", 32, 8, seed=1)
    torch.manual_seed(args.seed)  # the initial weights train() started from
    before = apr.batch_loss(apr.make_model(model, "resnet18", 32), norm, fixed, args.seed)
    after = apr.batch_loss(net, norm, fixed, args.seed)
    print(f"{model}: fixed-batch loss before {before:.3f}, after {steps} steps {after:.3f}")
    assert after < 0.75 * before, (before, after, history)  # measured: posenet 4.31 -> 2.29


def test_mstransformer_refuses_what_it_was_not_built_for():
    with pytest.raises(ValueError, match="takes a ResNet backbone, not squeezenet1_1"):
        apr.make_model("mstransformer", "squeezenet1_1", 32)
    net = apr.make_model("mstransformer", "resnet18", 32)
    center, q = net.eval()(torch.zeros(2, 3, 32, 32))
    assert center.shape == (2, 3) and q.shape == (2, 4)
    with pytest.raises(ValueError, match="built for 32 x 32 inputs, not 48 x 48"):
        net(torch.zeros(1, 3, 48, 48))


def test_results_files_are_what_vircam_eval_reads(tmp_path):
    binary = os.environ.get("VIRCAM_BINARY")
    if not binary:
        pytest.skip("VIRCAM_BINARY is not set (ctest sets it)")
    scene = tmp_path / "hall"
    subprocess.run([binary, "synth", "--scene", "hall", "--out", str(scene), "--frames", "4", "--width", "128",
                    "--queries", "2", "--crops", "1"], check=True, capture_output=True)
    run = tmp_path / "run"
    assert apr.main([str(scene), "--out", str(run), "--train", "vc2", "--steps", "2", "--batch", "8", "--size", "32",
                     "--pano-width", "128", "--backbone", "squeezenet1_1", "--threads", "1"]) == 0
    report = tmp_path / "report"
    subprocess.run([binary, "eval", str(scene), "--results", str(run / "results"), "--out", str(report)],
                   check=True, capture_output=True)
    metrics = json.loads((report / "metrics.json").read_text())
    assert metrics["missing_results_files"] == [] and metrics["unknown_results"] == 0
    groups = {(g["camera"], g["time"]): g for g in metrics["groups"]}
    assert {c for c, _ in groups} == {"360", "pinhole", "fisheye1", "fisheye2", "fisheye3"}
    # every query has a pose, and the CLI's median errors are the ones computed here from the files
    sc = vircam.open_loc360_scene(str(scene))
    for seq in sc.find("query_360") + sc.find("query_camera"):
        gt = vircam.read_poses(seq.camera_pose_json, "360loc-json")
        est = vircam.read_poses(run / "results" / seq.group / f"{seq.name}.txt", "hloc")
        assert set(est) == set(gt)
        dt = [np.linalg.norm(est[n].center_in_world - gt[n].center_in_world) for n in gt]
        cam = seq.group.removeprefix("query_")
        g = groups[(cam, seq.time)]
        assert g["queries"] == g["localized"] == len(gt)
        assert g["median_translation_m"] == pytest.approx(float(np.median(dt)), abs=1e-6)
    assert json.loads((run / "run.json").read_text())["groups"]["pinhole"]["all"]["queries"] == 4
