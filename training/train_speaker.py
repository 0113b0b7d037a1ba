"""Trains the speaker (referring-expression generation, in the manner of MAttNet's
generation branch and Mao et al. 2016's MMI speaker) and exports one decoding step to
ONNX for `src/lang/speaker.rs`.

The speaker describes one segment from the same features the listener reads
(`lang::net::object_features`: the segment's colour, category and shape, its place on the
table with offsets to other segments, and the offsets and appearance of nearby segments).
A visual encoder turns them into a 64-d code; an LSTM reads the previous word (the
listener's word embeddings, frozen: the two networks share them) beside that code and
predicts the next word. Word 0 of the listener's vocabulary (padding) stands for the
start as input and the end as output; `<unk>` is never a target.

Loss, as the seed: the expression's negative log-likelihood under its object plus the MMI
max-margin term lambda3 * max(0, m2 + log P(r | o') - log P(r | o)) with m2 = 1 and
lambda3 = 0.1, where o' is another object of the same scene. Adam.

    python training/train_speaker.py --train TRAIN.jsonl --val VAL.jsonl --out models/

writes models/speaker.onnx and models/speaker_fixtures.json (decoding steps and beam
search results that the Rust side must reproduce) and prints the figures for the model
card. The data is `grounding_data`'s, as for the listener.
"""

import argparse
import json
import random
import time

import numpy as np
import onnx
import torch
import torch.nn as nn
import torch.nn.functional as F
from onnx import numpy_helper

from train_listener import FEATS, MAX_OBJECTS, MAX_TOKENS, load, trimmed

M2 = 1.0
LAMBDA3 = 0.1
BEAM = 8
MAX_LEN = MAX_TOKENS - 1
EOS = 0
UNK = 1


class Speaker(nn.Module):
    def __init__(self, wemb, mean, std, vis=64, hid=128):
        super().__init__()
        self.register_buffer("mean", torch.tensor(mean, dtype=torch.float32))
        self.register_buffer("std", torch.tensor(std, dtype=torch.float32))
        v, e = wemb.shape
        self.wemb = nn.Embedding(v, e)
        self.wemb.weight.data.copy_(torch.tensor(wemb))
        self.wemb.weight.requires_grad_(False)
        self.vis = nn.Sequential(nn.Linear(FEATS, 128), nn.ReLU(), nn.Linear(128, vis), nn.ReLU())
        self.lstm = nn.LSTM(e + vis, hid, batch_first=True)
        self.out = nn.Linear(hid, v)
        self.hid = hid

    def code(self, feats):
        return self.vis((feats - self.mean) / self.std)

    def forward(self, feats, inputs):
        """Log-probabilities [B, T, V] of the next word after each input word."""
        v = self.code(feats)
        x = self.wemb(inputs)
        x = torch.cat([x, v.unsqueeze(1).expand(-1, x.shape[1], -1)], 2)
        h, _ = self.lstm(x)
        return F.log_softmax(self.out(h), -1)

    def step(self, feats, word, h, c):
        """One decoding step, written out so that it exports as plain ONNX operators."""
        v = self.code(feats)
        x = torch.cat([self.wemb(word), v], 1)
        gates = (
            x @ self.lstm.weight_ih_l0.t()
            + self.lstm.bias_ih_l0
            + h @ self.lstm.weight_hh_l0.t()
            + self.lstm.bias_hh_l0
        )
        i, f, g, o = gates.chunk(4, 1)
        c2 = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
        h2 = torch.sigmoid(o) * torch.tanh(c2)
        return F.log_softmax(self.out(h2), -1), h2, c2


class Step(nn.Module):
    def __init__(self, s):
        super().__init__()
        self.s = s

    def forward(self, feats, word, h, c):
        return self.s.step(feats, word, h, c)


def samples(scenes, index):
    """(scene index, target, token ids) of every expression whose words are all known."""
    out = []
    for si, s in enumerate(scenes):
        seen = set()
        for e in s["expressions"]:
            ids = [index.get(w, UNK) for w, _ in trimmed(e)]
            if not ids or UNK in ids or len(ids) > MAX_LEN:
                continue
            key = (e["target"], tuple(ids))
            if key in seen:
                continue
            seen.add(key)
            out.append((si, e["target"], ids))
    return out


def batch(scenes, items, rng):
    B = len(items)
    inp = np.zeros((B, MAX_LEN + 1), dtype=np.int64)
    tgt = np.zeros((B, MAX_LEN + 1), dtype=np.int64)
    mask = np.zeros((B, MAX_LEN + 1), dtype=np.float32)
    pos = np.zeros((B, FEATS), dtype=np.float32)
    neg = np.zeros((B, FEATS), dtype=np.float32)
    for b, (si, t, ids) in enumerate(items):
        f = scenes[si]["features"]
        pos[b] = f[t]
        others = [k for k in range(len(f)) if k != t]
        neg[b] = f[rng.choice(others)] if others else f[t]
        inp[b, 1 : len(ids) + 1] = ids
        tgt[b, : len(ids)] = ids
        tgt[b, len(ids)] = EOS
        mask[b, : len(ids) + 1] = 1
    t = torch.tensor
    return t(pos), t(neg), t(inp), t(tgt), t(mask)


def seq_logp(model, feats, inp, tgt, mask):
    lp = model(feats, inp).gather(2, tgt.unsqueeze(2)).squeeze(2)
    return (lp * mask).sum(1)


def beam_search(model, feats, width=BEAM):
    """Beam search as `src/lang/speaker.rs` does it: every step expands the live beams by
    every word but `<unk>`, keeps the `width` best of the extensions (ties by token ids),
    and moves those that end to the finished list. Returns up to `width` finished
    (log-probability, ids), best first."""
    f = torch.tensor(np.asarray(feats, dtype=np.float32)).unsqueeze(0)
    live = [(0.0, [], torch.zeros(1, model.hid), torch.zeros(1, model.hid))]
    done = []
    with torch.no_grad():
        for _ in range(MAX_LEN + 1):
            if not live:
                break
            words = torch.tensor([ids[-1] if ids else 0 for _, ids, _, _ in live])
            h = torch.cat([x[2] for x in live])
            c = torch.cat([x[3] for x in live])
            lp, h2, c2 = model.step(f.expand(len(live), -1), words, h, c)
            cand = []
            for b, (score, ids, _, _) in enumerate(live):
                for w in range(lp.shape[1]):
                    if w == UNK or (w == EOS and not ids):
                        continue
                    if w != EOS and len(ids) >= MAX_LEN:
                        continue
                    cand.append((score + lp[b, w].item(), ids + [w], b))
            cand.sort(key=lambda x: (-x[0], x[1]))
            live = []
            for score, ids, b in cand[:width]:
                if ids[-1] == EOS:
                    done.append((score, ids[:-1]))
                else:
                    live.append((score, ids, h2[b : b + 1], c2[b : b + 1]))
    done.sort(key=lambda x: (-x[0], x[1]))
    return done[:width]


def evaluate(model, scenes, items):
    """Mean negative log-likelihood per expression and how often the true object explains
    an expression better than every other object of its scene (the MMI criterion)."""
    model.eval()
    nll = 0.0
    right = total = 0
    with torch.no_grad():
        for i in range(0, len(items), 256):
            chunk = items[i : i + 256]
            _, _, inp, tgt, mask = batch(scenes, chunk, random.Random(0))
            lps = []
            for k in range(MAX_OBJECTS):
                f = np.zeros((len(chunk), FEATS), dtype=np.float32)
                have = np.zeros(len(chunk), dtype=bool)
                for b, (si, _, _) in enumerate(chunk):
                    fs = scenes[si]["features"]
                    if k < len(fs):
                        f[b] = fs[k]
                        have[b] = True
                lp = seq_logp(model, torch.tensor(f), inp, tgt, mask).numpy()
                lps.append(np.where(have, lp, -1e9))
            lps = np.stack(lps, 1)
            for b, (si, t, _) in enumerate(chunk):
                nll -= lps[b, t]
                right += int(np.argmax(lps[b]) == t)
                total += 1
    model.train()
    return float(nll / max(total, 1)), right / max(total, 1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--train", required=True)
    ap.add_argument("--val", required=True)
    ap.add_argument("--out", default="models")
    ap.add_argument("--epochs", type=int, default=12)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    torch.manual_seed(a.seed)
    torch.set_num_threads(a.threads)
    rng = random.Random(a.seed)
    vocab = json.load(open(f"{a.out}/listener_vocab.json"))["words"]
    index = {w: i for i, w in enumerate(vocab)}
    listener = onnx.load(f"{a.out}/listener.onnx")
    wemb = next(
        numpy_helper.to_array(i) for i in listener.graph.initializer if i.name == "wemb.weight"
    )
    assert wemb.shape[0] == len(vocab)
    train = load(a.train)
    val = load(a.val)
    items = samples(train, index)
    vitems = samples(val, index)
    feats = np.concatenate([np.asarray(s["features"], dtype=np.float32) for s in train])
    mean = feats.mean(0)
    std = np.maximum(feats.std(0), 1e-2)
    model = Speaker(wemb, mean, std)
    opt = torch.optim.Adam([p for p in model.parameters() if p.requires_grad], lr=a.lr)
    print(f"{len(train)} training scenes, {len(items)} expressions; {len(vitems)} validation")
    t0 = time.time()
    for epoch in range(a.epochs):
        rng.shuffle(items)
        tot = n = 0
        for i in range(0, len(items), 128):
            pos, neg, inp, tgt, mask = batch(train, items[i : i + 128], rng)
            lp = seq_logp(model, pos, inp, tgt, mask)
            ln = seq_logp(model, neg, inp, tgt, mask)
            loss = (-lp).mean() + LAMBDA3 * F.relu(M2 + ln - lp).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            tot += loss.item()
            n += 1
        vn, vm = evaluate(model, val, vitems)
        print(
            f"epoch {epoch}: loss {tot / max(n, 1):.4f} val nll {vn:.3f} "
            f"val mmi-right {vm:.4f} {time.time() - t0:.0f} s",
            flush=True,
        )
    model.eval()
    step = Step(model)
    f0 = torch.zeros(BEAM, FEATS)
    w0 = torch.zeros(BEAM, dtype=torch.int64)
    h0 = torch.zeros(BEAM, model.hid)
    torch.onnx.export(
        step,
        (f0, w0, h0, h0),
        f"{a.out}/speaker.onnx",
        input_names=["features", "word", "h", "c"],
        output_names=["logp", "h_out", "c_out"],
        opset_version=17,
        dynamo=False,
    )
    # Fixtures: random steps, and beam searches over validation objects.
    g = torch.Generator().manual_seed(1)
    steps = []
    with torch.no_grad():
        for k in range(3):
            f = torch.tensor(
                np.asarray([val[k]["features"][j % len(val[k]["features"])] for j in range(BEAM)],
                           dtype=np.float32)
            )
            w = torch.randint(0, len(vocab), (BEAM,), generator=g)
            h = torch.randn(BEAM, model.hid, generator=g) * 0.5
            c = torch.randn(BEAM, model.hid, generator=g) * 0.5
            lp, h2, c2 = model.step(f, w, h, c)
            steps.append({"features": f.tolist(), "word": w.tolist(), "h": h.tolist(),
                          "c": c.tolist(), "logp": lp.tolist(), "h_out": h2.tolist(),
                          "c_out": c2.tolist()})
    beams = []
    for s in val[:6]:
        for t in range(min(2, len(s["features"]))):
            out = beam_search(model, s["features"][t])
            beams.append({"features": s["features"][t],
                          "beams": [{"logp": lp, "text": " ".join(vocab[i] for i in ids)}
                                    for lp, ids in out]})
    with open(f"{a.out}/speaker_fixtures.json", "w") as f:
        json.dump({"hidden": model.hid, "steps": steps, "beams": beams}, f)
    vn, vm = evaluate(model, val, vitems)
    n_params = sum(p.numel() for p in model.parameters() if p.requires_grad)
    print(json.dumps({"val_nll": vn, "val_mmi_right": vm, "n_val": len(vitems),
                      "train_expressions": len(items), "trained_parameters": n_params,
                      "seconds": time.time() - t0}))
    for b in beams[:4]:
        print(b["beams"][:3])


if __name__ == "__main__":
    main()
