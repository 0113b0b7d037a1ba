"""Trains the relation network (a compact Spatial-RelNet-style fully convolutional net) and
exports it to ONNX for `src/place/net.rs`.

Data: the folders `cargo run --release --example relnet_data -- N --first SEED --out DIR`
writes (a top-down window of the table centred on the reference object, and for each of
the six relations the cells where the held object's centre makes a valid placement by the
contract's definition).

Input planes (as `relnet_input` builds them): other objects, height / 0.3, the reference,
the table, the held object's x and y extents / 0.3, the container flag, and the two cell
offsets. Output: six maps of probabilities (a sigmoid per cell), trained with binary
cross-entropy (positives weighted up, as they are about 4% of the cells).

    python training/train_relnet.py --train /tmp/relnet_train --val /tmp/relnet_val --out models/

writes models/relnet.onnx and models/relnet_fixtures.json (inputs from Rust and the
PyTorch outputs that tract must reproduce) and prints the figures for the model card.
"""

import argparse
import json
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

GRID = 48
CHANNELS = 9
RELATIONS = 6


def load(folder):
    g2 = GRID * GRID
    planes = np.fromfile(f"{folder}/planes.u8", dtype=np.uint8).reshape(-1, 3, GRID, GRID)
    n = planes.shape[0]
    height = np.fromfile(f"{folder}/height.f32", dtype="<f4").reshape(n, GRID, GRID)
    scalars = np.fromfile(f"{folder}/scalars.f32", dtype="<f4").reshape(n, 3)
    labels = np.fromfile(f"{folder}/labels.u8", dtype=np.uint8).reshape(n, RELATIONS, GRID, GRID)
    x = np.zeros((n, CHANNELS, GRID, GRID), dtype=np.float32)
    x[:, 0] = planes[:, 0]
    x[:, 1] = height
    x[:, 2] = planes[:, 1]
    x[:, 3] = planes[:, 2]
    x[:, 4] = scalars[:, 0, None, None]
    x[:, 5] = scalars[:, 1, None, None]
    x[:, 6] = scalars[:, 2, None, None]
    h = (GRID - 1) / 2.0
    off = ((np.arange(GRID, dtype=np.float64) - h) / (GRID / 2.0)).astype(np.float32)
    x[:, 7] = off[None, :, None]
    x[:, 8] = off[None, None, :]
    full = np.fromfile(f"{folder}/full_inputs.f32", dtype="<f4").reshape(-1, CHANNELS, GRID, GRID)
    assert np.abs(full - x[: full.shape[0]]).max() < 1e-6, "reconstruction differs from Rust"
    return x, labels.astype(np.float32), full


class RelNet(nn.Module):
    """Dilated convolutions over the window (a receptive field of the whole window), then a
    1x1 head per relation."""

    def __init__(self, width=32):
        super().__init__()
        self.convs = nn.ModuleList(
            [nn.Conv2d(CHANNELS, width, 3, padding=1)]
            + [nn.Conv2d(width, width, 3, padding=d, dilation=d) for d in (2, 4, 8, 16, 1)]
        )
        self.head = nn.Conv2d(width, RELATIONS, 1)

    def forward(self, x):
        h = x
        for i, c in enumerate(self.convs):
            y = F.relu(c(h))
            h = y if i == 0 else h + y
        return torch.sigmoid(self.head(h))


def mode_ok(p, y):
    """Per sample and relation with any valid cell: whether the map's best cell is valid."""
    n, r = p.shape[:2]
    flat_p = p.reshape(n, r, -1)
    flat_y = y.reshape(n, r, -1)
    best = flat_p.argmax(-1)
    hit = np.take_along_axis(flat_y, best[..., None], -1)[..., 0]
    any_valid = flat_y.max(-1) > 0
    return hit[any_valid], any_valid


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--train", required=True)
    ap.add_argument("--val", required=True)
    ap.add_argument("--out", default="models")
    ap.add_argument("--epochs", type=int, default=10)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--width", type=int, default=16)
    a = ap.parse_args()
    torch.manual_seed(a.seed)
    np.random.seed(a.seed)
    torch.set_num_threads(max(1, torch.get_num_threads()))
    xt, yt, _ = load(a.train)
    xv, yv, full = load(a.val)
    print(f"train {xt.shape[0]} samples, val {xv.shape[0]}")
    net = RelNet(a.width)
    print(f"{sum(p.numel() for p in net.parameters())} parameters")
    opt = torch.optim.Adam(net.parameters(), lr=2e-3)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, a.epochs)
    pos_w = 4.0
    xt_t, yt_t = torch.from_numpy(xt), torch.from_numpy(yt)
    for ep in range(a.epochs):
        t0 = time.time()
        net.train()
        perm = torch.randperm(xt_t.shape[0])
        total = 0.0
        for k in range(0, len(perm), 64):
            idx = perm[k : k + 64]
            xb, yb = xt_t[idx], yt_t[idx]
            # Mirror across the x axis (left <-> right) half the time: the world is symmetric.
            if torch.rand(()) < 0.5:
                xb = xb.flip(-1).clone()
                xb[:, 8] = -xb[:, 8]
                yb = yb.flip(-1)[:, [1, 0, 2, 3, 4, 5]]
            p = net(xb).clamp(1e-6, 1 - 1e-6)
            w = 1.0 + (pos_w - 1.0) * yb
            loss = F.binary_cross_entropy(p, yb, weight=w)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        sched.step()
        net.eval()
        with torch.no_grad():
            pv = torch.cat([net(torch.from_numpy(xv[k : k + 128])) for k in range(0, len(xv), 128)]).numpy()
        hit, _ = mode_ok(pv, yv)
        print(
            f"epoch {ep + 1}: loss {total / len(perm):.4f}, val mode valid {100 * hit.mean():.1f}% "
            f"({time.time() - t0:.0f} s)"
        )
    # Held-out figures per relation.
    names = ["left", "right", "behind", "in front", "on top", "inside"]
    hit_all, any_valid = mode_ok(pv, yv)
    per = {}
    hits = np.zeros(any_valid.shape)
    hits[any_valid] = hit_all
    for r, name in enumerate(names):
        m = any_valid[:, r]
        per[name] = (float(hits[m, r].mean()) if m.any() else float("nan"), int(m.sum()))
    print("held-out mode valid:", {k: f"{100 * v[0]:.1f}% of {v[1]}" for k, v in per.items()})
    print(f"all: {100 * hit_all.mean():.1f}% of {len(hit_all)}")
    # Export.
    dummy = torch.from_numpy(full[:1])
    torch.onnx.export(
        net,
        dummy,
        f"{a.out}/relnet.onnx",
        input_names=["window"],
        output_names=["maps"],
        opset_version=17,
        dynamo=False,
    )
    with torch.no_grad():
        outs = net(torch.from_numpy(full[:1])).numpy()
    fixtures = {
        "input": full[0].ravel().tolist(),
        # Every 7th value of the output (the whole maps would make a large file).
        "stride": 7,
        "output": outs[0].ravel()[::7].tolist(),
    }
    with open(f"{a.out}/relnet_fixtures.json", "w") as f:
        json.dump(fixtures, f)
    print(json.dumps({"held_out": per}))


if __name__ == "__main__":
    main()
