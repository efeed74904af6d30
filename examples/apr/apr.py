"""Absolute pose regression on a 360Loc scene, with or without VC2 views (docs/apr.md).

    python3 examples/apr/apr.py SCENE --out RUN --train refs|vc2|precomputed [--steps 600] [--seed 0]

trains a PoseNet-style regressor (a torchvision backbone, from scratch unless --weights FILE; or,
with --model mstransformer, an MS-Transformer-style one) on
the scene's 360-degree references: (a) `refs` alone, (b) `vc2` with virtual pinhole / fisheye views
cut from them on the fly by vircam, (c) `precomputed` the same views written to JPEG first. Then it
predicts a pose for every query image of every query sequence, writes hloc results
(RUN/results/<query_folder>/<sequence>.txt: name qw qx qy qz tx ty tz, cam_from_world) and scores
them with vircam's evaluation (the code of `vircam eval`): RUN/report/ (metrics.json, table.md).
"""
import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn as nn
import torchvision

sys.path.insert(0, str(Path(__file__).resolve().parent))
import vircam  # noqa: E402
from vc2 import VC2_CAMERAS, Frames, PrecomputedViews, VC2Views, precompute, resize, to_tensor  # noqa: E402

BACKBONES = ("resnet18", "resnet34", "mobilenet_v3_small", "squeezenet1_1")


# ---- poses <-> network targets -------------------------------------------------------------------

def targets(cam_from_world, center_mean, center_scale):
    """(N, 4, 4) cam_from_world -> (N, 3) normalised camera centres, (N, 4) quaternions (w >= 0)."""
    m = cam_from_world.double()
    r, t = m[:, :3, :3], m[:, :3, 3]
    center = -(r.transpose(1, 2) @ t[..., None])[..., 0]
    q = torch.tensor(np.stack([vircam.Pose.from_cam_from_world(p).rotation for p in m.numpy()]))
    q = torch.where(q[:, :1] < 0, -q, q)  # q and -q are the same rotation: one hemisphere
    return ((center - center_mean) / center_scale).float(), q.float()


def poses_from_outputs(center, q, center_mean, center_scale):
    """Network outputs -> vircam.Pose (cam_from_world) per row."""
    center = center.double() * center_scale + center_mean
    out = []
    for c, qq in zip(center.numpy(), q.double().numpy()):
        qq = qq / max(np.linalg.norm(qq), 1e-12)
        r = vircam.Pose(qq, (0, 0, 0)).rotation_matrix
        out.append(vircam.Pose(qq, -r @ c))
    return out


# ---- model and loss -------------------------------------------------------------------------------

class PoseNet(nn.Module):
    """A torchvision backbone, its classifier replaced by PoseNet's head: a fully connected layer,
    dropout, and two regressors (camera centre, quaternion)."""

    def __init__(self, backbone="resnet18", hidden=512, weights=None):
        super().__init__()
        net = getattr(torchvision.models, backbone)(weights=None)
        if weights:  # a local file (nothing can be downloaded here): the backbone's state dict
            state = torch.load(weights, map_location="cpu")
            missing, unexpected = net.load_state_dict(state, strict=False)
            print(f"{weights}: loaded, {len(missing)} missing and {len(unexpected)} unexpected keys", file=sys.stderr)
        if backbone.startswith("resnet"):
            features = net.fc.in_features
            net.fc = nn.Identity()
        elif backbone.startswith("mobilenet"):
            features = net.classifier[0].in_features
            net.classifier = nn.Identity()
        else:  # squeezenet: its classifier is a convolution
            features = net.classifier[1].in_channels
            net.classifier = nn.Sequential(nn.AdaptiveAvgPool2d(1), nn.Flatten())
        self.backbone = net
        self.head = nn.Sequential(nn.Linear(features, hidden), nn.ReLU(inplace=True), nn.Dropout(0.3))
        self.center = nn.Linear(hidden, 3)
        self.rotation = nn.Linear(hidden, 4)

    def forward(self, x):
        h = self.head(self.backbone(x))
        return self.center(h), self.rotation(h)


class MSTransformer(nn.Module):
    """MS-Transformer-style (Shavit, Ferens & Keller, ICCV 2021), for one scene: two feature maps of
    a ResNet, each read as a sequence of tokens (a 1x1 projection plus a learned position embedding)
    by its own transformer encoder with a learned output token prepended; the finer map's token
    regresses the orientation and the coarser map's the position, each through its own MLP, as
    there. Their multi-scene part (one token per scene and a scene classifier) is left out: a run
    here trains on one scene."""

    def __init__(self, backbone="resnet18", size=32, d=64, layers=2, heads=4, weights=None):
        super().__init__()
        if not backbone.startswith("resnet"):
            raise ValueError(f"--model mstransformer takes a ResNet backbone, not {backbone}")
        net = getattr(torchvision.models, backbone)(weights=None)
        if weights:
            state = torch.load(weights, map_location="cpu")
            missing, unexpected = net.load_state_dict(state, strict=False)
            print(f"{weights}: loaded, {len(missing)} missing and {len(unexpected)} unexpected keys", file=sys.stderr)
        self.fine = nn.Sequential(net.conv1, net.bn1, net.relu, net.maxpool, net.layer1, net.layer2)  # 1/8
        self.coarse = net.layer3  # 1/16
        with torch.no_grad():  # the maps' shapes at this input size
            f = self.fine(torch.zeros(1, 3, size, size))
            c = self.coarse(f)
        self.size = size

        def branch(features, out):
            return nn.ModuleDict({
                "proj": nn.Conv2d(features.shape[1], d, 1),
                "encoder": nn.TransformerEncoder(nn.TransformerEncoderLayer(d, heads, 2 * d, dropout=0.1, batch_first=True), layers),
                "head": nn.Sequential(nn.Linear(d, 2 * d), nn.GELU(), nn.Linear(2 * d, out)),
            })
        self.position = branch(c, 3)
        self.orientation = branch(f, 4)
        self.position_embed = nn.Parameter(0.02 * torch.randn(1, c.shape[2] * c.shape[3], d))
        self.orientation_embed = nn.Parameter(0.02 * torch.randn(1, f.shape[2] * f.shape[3], d))
        self.position_token = nn.Parameter(torch.zeros(1, 1, d))
        self.orientation_token = nn.Parameter(torch.zeros(1, 1, d))

    @staticmethod
    def _read(b, features, embed, token):
        z = b["proj"](features).flatten(2).transpose(1, 2) + embed  # (N, tokens, d)
        z = torch.cat([token.expand(len(z), -1, -1), z], 1)
        return b["head"](b["encoder"](z)[:, 0])

    def forward(self, x):
        if x.shape[-1] != self.size or x.shape[-2] != self.size:
            raise ValueError(f"the model was built for {self.size} x {self.size} inputs, not {x.shape[-2]} x {x.shape[-1]}")
        f = self.fine(x)
        c = self.coarse(f)
        return (self._read(self.position, c, self.position_embed, self.position_token),
                self._read(self.orientation, f, self.orientation_embed, self.orientation_token))


MODELS = ("posenet", "mstransformer")


def make_model(name, backbone, size, weights=None):
    if name == "posenet":
        return PoseNet(backbone, weights=weights)
    if name == "mstransformer":
        return MSTransformer(backbone, size=size, weights=weights)
    raise ValueError(f"unknown model {name!r} (one of {', '.join(MODELS)})")


class LearnedWeightingLoss(nn.Module):
    """Kendall & Cipolla (CVPR 2017): L = Lt e^-st + st + Lq e^-sq + sq, st and sq learned; L1
    distances, the quaternion normalised. Both start at 0, not their paper's st = 0, sq = -3: the
    centres here are normalised by the scene's spread, so both terms start near 1 (with -3 the
    rotation term outweighed the centre 20:1 and the centres barely moved: docs/apr.md)."""

    def __init__(self, st=0.0, sq=0.0):
        super().__init__()
        self.st = nn.Parameter(torch.tensor(st))
        self.sq = nn.Parameter(torch.tensor(sq))

    def forward(self, center, q, center_gt, q_gt):
        lt = (center - center_gt).abs().sum(1).mean()
        lq = (nn.functional.normalize(q, dim=1) - q_gt).abs().sum(1).mean()
        return lt * torch.exp(-self.st) + self.st + lq * torch.exp(-self.sq) + self.sq, lt.detach(), lq.detach()


def augment(images, gen, crop=0.9, jitter=0.3):
    """Per image: colour jitter (brightness, contrast, saturation by up to +-jitter) and a random
    crop of `crop` of each side, resized back (PoseNet's crop; the label is kept, as there)."""
    n, _, h, w = images.shape
    u = lambda: 1 + jitter * (2 * torch.rand(n, 1, 1, 1, generator=gen) - 1)  # noqa: E731
    grey = images.mean(1, keepdim=True)
    x = (images - grey) * u() + grey                           # saturation
    x = (x - x.mean((1, 2, 3), keepdim=True)) * u() + x.mean((1, 2, 3), keepdim=True)  # contrast
    x = (x * u()).clamp_(0, 1)                                  # brightness
    ch, cw = max(1, round(h * crop)), max(1, round(w * crop))
    out = torch.empty_like(x)
    for i in range(n):
        y0 = int(torch.randint(0, h - ch + 1, (1,), generator=gen))
        x0 = int(torch.randint(0, w - cw + 1, (1,), generator=gen))
        out[i] = nn.functional.interpolate(x[i:i + 1, :, y0:y0 + ch, x0:x0 + cw], size=(h, w), mode="bilinear",
                                           align_corners=False)[0]
    return out


# ---- training -------------------------------------------------------------------------------------

class TrainingSet:
    """Batch `step` of training set (a) refs, (b) vc2 or (c) precomputed, a pure function of (seed, step).

    Every batch has `batch` images: in (a) all references; in (b) and (c) a quarter references and
    the rest VC2 views (one per camera for each of (batch - refs) / cameras frames).
    """

    def __init__(self, frames, mode, size, batch, seed, cameras=VC2_CAMERAS, precomputed_dir=None, steps=0):
        self.frames, self.mode, self.size, self.batch_size, self.seed = frames, mode, size, batch, seed
        self.refs = batch if mode == "refs" else max(1, batch // 4)
        if mode != "refs":
            per_frame = len(cameras)
            self.views = VC2Views(frames, size=size, cameras=cameras, seed=seed,
                                  frames_per_batch=max(1, (batch - self.refs) // per_frame))
            if mode == "precomputed":
                precompute(self.views, precomputed_dir, steps)
                self.views = PrecomputedViews(precomputed_dir)

    def batch(self, step):
        rng = np.random.default_rng([self.seed, step, 1])
        refs = self.frames.references(rng.choice(len(self.frames), size=self.refs, replace=len(self.frames) < self.refs), self.size)
        if self.mode == "refs":
            return refs
        views = self.views.batch(step)
        return {"images": torch.cat([refs["images"], views["images"]]),
                "cam_from_world": torch.cat([refs["cam_from_world"], views["cam_from_world"]]),
                "camera": refs["camera"] + views["camera"]}


def train(frames, args, log=print):
    torch.manual_seed(args.seed)
    gen = torch.Generator().manual_seed(args.seed)
    model = make_model(args.model, args.backbone, args.size, weights=args.weights)
    loss_fn = LearnedWeightingLoss()
    opt = torch.optim.Adam(list(model.parameters()) + list(loss_fn.parameters()), lr=args.lr, weight_decay=1e-5)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, max(1, args.steps))
    center_mean = torch.tensor(frames.centers.mean(0))
    center_scale = float(max(frames.centers.std(0).max(), 1e-6))
    data = TrainingSet(frames, args.train, args.size, args.batch, args.seed,
                       precomputed_dir=Path(args.out) / "precomputed", steps=args.steps)
    history = []
    model.train()
    t0 = time.time()
    load_s = 0.0
    for step in range(args.steps):
        t = time.time()
        b = data.batch(step)
        load_s += time.time() - t
        c_gt, q_gt = targets(b["cam_from_world"], center_mean, center_scale)
        x = augment(b["images"], gen) if args.augment else b["images"]
        c, q = model(x)
        loss, lt, lq = loss_fn(c, q, c_gt, q_gt)
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        history.append(float(loss))
        if step % max(1, args.steps // 10) == 0 or step == args.steps - 1:
            log(f"step {step}: loss {float(loss):.3f} (centre L1 {float(lt) * center_scale:.2f} m, quaternion L1 {float(lq):.3f}) "
                f"{time.time() - t0:.0f} s, loading {load_s:.0f} s")
    return model, {"center_mean": center_mean, "center_scale": center_scale}, history


# ---- evaluation -----------------------------------------------------------------------------------

def query_sequences(scene_root):
    """Every query sequence (query_360 and query_<camera>) with ground truth, as vircam eval reads them."""
    scene = vircam.open_loc360_scene(str(scene_root))
    return [s for kind in ("query_360", "query_camera") for s in scene.find(kind) if s.camera_pose_json is not None]


@torch.no_grad()
def predict(model, norm, images, size, batch=64):
    model.eval()
    poses = []
    for i in range(0, len(images), batch):
        x = resize(torch.cat([to_tensor(im[None] if im.ndim == 3 else im[None, ..., None]) for im in images[i:i + batch]]), size)
        c, q = model(x)
        poses += poses_from_outputs(c, q, norm["center_mean"], norm["center_scale"])
    return poses


def write_results(model, norm, scene_root, results_dir, size):
    """hloc results (cam_from_world) for every query image of every query sequence:
    results_dir/<query_folder>/<sequence>.txt, the names as in the sequence's camera_pose.json."""
    written = []
    for seq in query_sequences(scene_root):
        gt = vircam.read_poses(seq.camera_pose_json, "360loc-json")
        names = [n for n in seq.images if n in gt] or list(gt)
        # 360Loc's crops are named in camera_pose.json by their file name in image/
        images = [vircam.read_image(seq.image_dir / n) for n in names]
        poses = predict(model, norm, images, size)
        path = Path(results_dir) / seq.group / f"{seq.name}.txt"
        path.parent.mkdir(parents=True, exist_ok=True)
        vircam.write_poses(path, list(zip(names, poses)), "hloc")
        written.append(path)
    return written


def reference_errors(model, norm, frames, size):
    """Median centre (m) and rotation (deg) errors on the training references themselves: with the
    query errors, whether a model fits its training set but does not carry over."""
    est = predict(model, norm, list(frames.panos), size)
    dt = [np.linalg.norm(e.center_in_world - c) for e, c in zip(est, frames.centers)]
    dr = [np.degrees(np.arccos(np.clip((np.trace(e.rotation_matrix @ p[:3, :3].T) - 1) / 2, -1, 1)))
          for e, p in zip(est, frames.poses)]
    return {"median_translation_m": float(np.median(dt)), "median_rotation_deg": float(np.median(dr))}


def evaluate(scene_root, results_dir, report_dir):
    report = vircam.evaluate_scene(str(scene_root), str(results_dir))
    report.write(str(report_dir))
    return report


def summary(report):
    """camera -> time -> (median t m, median R deg, accuracy list): from the report's groups."""
    out = {}
    for g in json.loads(report.metrics_json())["groups"]:
        out.setdefault(g["camera"], {})[g["time"]] = {
            "median_translation_m": g["median_translation_m"], "median_rotation_deg": g["median_rotation_deg"],
            "accuracy": g["accuracy"], "queries": g["queries"]}
    return out


def batch_loss(model, norm, data, seed, steps=2):
    """Mean over batches 0..steps-1 of `data` of the unweighted L1 losses (normalised centre +
    quaternion), in eval mode, without augmentation: a fixed yardstick for tests."""
    model.eval()
    total = 0.0
    with torch.no_grad():
        for step in range(steps):
            b = data.batch(step)
            c_gt, q_gt = targets(b["cam_from_world"], norm["center_mean"], norm["center_scale"])
            c, q = model(b["images"])
            total += float((c - c_gt).abs().sum(1).mean() + (nn.functional.normalize(q, dim=1) - q_gt).abs().sum(1).mean())
    return total / steps


def main_parser():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene", help="a 360Loc scene folder (vircam synth writes one)")
    p.add_argument("--out", required=True, help="run folder: model.pt, results/, report/, run.json")
    p.add_argument("--train", choices=("refs", "vc2", "precomputed"), default="vc2")
    p.add_argument("--model", choices=MODELS, default="posenet",
                   help="posenet (a backbone and PoseNet's head) or mstransformer (two transformer heads on a ResNet's feature maps)")
    p.add_argument("--backbone", choices=BACKBONES, default="resnet18")
    p.add_argument("--weights", help="a local state dict for the backbone (default: from scratch)")
    p.add_argument("--size", type=int, default=64, help="network input, pixels (square)")
    p.add_argument("--pano-width", type=int, default=256, help="references kept in memory at this width")
    p.add_argument("--steps", type=int, default=600)
    p.add_argument("--batch", type=int, default=32)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--no-augment", dest="augment", action="store_false")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2, help="torch threads")
    p.add_argument("--device", default="", help="Vulkan device for vircam (docs/cli.md)")
    return p


def main(argv=None):
    args = main_parser().parse_args(argv)
    torch.set_num_threads(args.threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    frames = Frames(args.scene, pano_width=args.pano_width, gpu_device=args.device)
    model, norm, history = train(frames, args, log=lambda s: print(s, file=sys.stderr, flush=True))
    train_s = time.time() - t0
    tmp = out / f".model.pt.tmp.{os.getpid()}"
    torch.save({"model": model.state_dict(), "norm": norm, "args": vars(args)}, tmp)
    os.replace(tmp, out / "model.pt")
    write_results(model, norm, args.scene, out / "results", args.size)
    report = evaluate(args.scene, out / "results", out / "report")
    run = {"args": vars(args), "references": len(frames), "train_seconds": round(train_s, 1),
           "loss_first": history[0], "loss_last": history[-1], "references_error": reference_errors(model, norm, frames, args.size),
           "groups": summary(report)}
    tmp = out / f".run.json.tmp.{os.getpid()}"
    tmp.write_text(json.dumps(run, indent=1))
    os.replace(tmp, out / "run.json")
    print(report.table_markdown())
    return 0


if __name__ == "__main__":
    sys.exit(main())
