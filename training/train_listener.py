"""Trains the learned listener (a compact MAttNet-style comprehension network) and exports
it to ONNX for `src/lang/net.rs`.

Data: JSON lines from `cargo run --release --example grounding_data` (one rendered,
segmented scene per line: every segment's features, its true colour and category, and
referring expressions with their target segment, tokens and lexicon classes).

Loss, as the seed (Yu et al. 2018, MAttNet) trains comprehension: the hinge ranking loss
with margin m1 = 0.1 against every wrong object of the scene (lambda1 = 1) and against
expressions of the same scene for other objects (lambda2 = 1), plus an attribute loss
(the subject module predicts colour and category) and a listener cross-entropy that
separates clear expressions beyond the margin; Adam at 4e-4. Words are dropped to
<unk> 10% of the time so that the lexicon-class embedding learns to stand alone for
synonyms never seen in training.

    python training/train_listener.py --train TRAIN.jsonl --val VAL.jsonl --out models/

writes models/listener.onnx, models/listener_vocab.json, models/listener_fixtures.json
(inputs and PyTorch outputs that tract must reproduce) and prints the figures for the
model card.
"""

import argparse
import json
import random
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

MAX_TOKENS = 16
MAX_OBJECTS = 12
NEIGHBOURS = 5
NUM_SHAPE = 9
SUBJ = 20 + NUM_SHAPE
LOC_SELF = 5
LOC_NB = 5
LOC = LOC_SELF + NEIGHBOURS * LOC_NB
REL = 25
FEATS = SUBJ + LOC + NEIGHBOURS * REL
NUM_CLASSES = 31
M1 = 0.1


def load(path):
    scenes = []
    with open(path) as f:
        for line in f:
            d = json.loads(line)
            if len(d["features"]) > MAX_OBJECTS or not d["expressions"]:
                continue
            scenes.append(d)
    return scenes


def mlp(i, h, o):
    return nn.Sequential(nn.Linear(i, h), nn.ReLU(), nn.Linear(h, o))


class Listener(nn.Module):
    def __init__(self, vocab, mean, std, emb=32, hid=32, joint=64):
        super().__init__()
        self.register_buffer("mean", torch.tensor(mean, dtype=torch.float32))
        self.register_buffer("std", torch.tensor(std, dtype=torch.float32))
        self.wemb = nn.Embedding(vocab, emb, padding_idx=0)
        self.cemb = nn.Embedding(NUM_CLASSES, emb)
        self.lstm = nn.LSTM(emb, hid, batch_first=True, bidirectional=True)
        d = emb + 2 * hid
        self.att = nn.Linear(d, 3)
        self.weights = nn.Linear(2 * hid, 3)
        self.q_subj = nn.Linear(d, joint)
        self.q_loc = nn.Linear(d, joint)
        self.q_rel = nn.Linear(d, joint)
        self.subj = mlp(SUBJ, 64, joint)
        self.attr_cat = nn.Linear(joint, 10)
        self.attr_col = nn.Linear(joint, 10)
        self.loc_self = mlp(LOC_SELF, 64, joint)
        self.loc_nb = mlp(LOC_NB, 64, joint)
        self.loc_out = nn.Linear(2 * joint, joint)
        self.rel = mlp(REL, 64, joint)

    def phrases(self, words, classes):
        mask = (words != 0).float()  # [B, T]
        e = self.wemb(words) + self.cemb(classes) * mask.unsqueeze(-1)
        h, _ = self.lstm(e)
        x = torch.cat([e, h], dim=-1)  # [B, T, d]
        logits = self.att(x) + (mask.unsqueeze(-1) - 1.0) * 1e4  # [B, T, 3]
        a = torch.softmax(logits, dim=1)
        q = torch.einsum("btm,btd->bmd", a, x)  # [B, 3, d]
        pooled = (h * mask.unsqueeze(-1)).sum(1) / mask.sum(1, keepdim=True).clamp(min=1.0)
        w = torch.softmax(self.weights(pooled), dim=-1)  # [B, 3]
        return q, w

    def visual(self, objects):
        x = (objects - self.mean) / self.std
        subj = x[..., :SUBJ]
        loc = x[..., SUBJ : SUBJ + LOC]
        rel = x[..., SUBJ + LOC :]
        raw = objects[..., SUBJ + LOC :]
        b, n = objects.shape[0], objects.shape[1]
        v_subj = self.subj(subj)
        nb = loc[..., LOC_SELF:].reshape(b, n, NEIGHBOURS, LOC_NB)
        nb_present = objects[..., SUBJ + LOC_SELF + 2 : SUBJ + LOC : LOC_NB]  # [B, N, 5]
        v_nb = self.loc_nb(nb) + (nb_present.unsqueeze(-1) - 1.0) * 1e4
        v_nb = torch.clamp(v_nb.max(dim=2).values, min=-10.0) * (
            nb_present.max(dim=2, keepdim=True).values
        )
        v_loc = self.loc_out(torch.cat([self.loc_self(loc[..., :LOC_SELF]), v_nb], dim=-1))
        r = rel.reshape(b, n, NEIGHBOURS, REL)
        r_present = raw.reshape(b, n, NEIGHBOURS, REL)[..., 2]  # [B, N, 5]
        v_rel = self.rel(r)  # [B, N, 5, J]
        return v_subj, v_loc, v_rel, r_present

    def forward(self, words, classes, objects):
        """Scores [B, N] of each object row for each sentence (one scene per sentence)."""
        q, w = self.phrases(words, classes)
        v_subj, v_loc, v_rel, r_present = self.visual(objects)
        qs = F.normalize(self.q_subj(q[:, 0]), dim=-1).unsqueeze(1)  # [B, 1, J]
        ql = F.normalize(self.q_loc(q[:, 1]), dim=-1).unsqueeze(1)
        qr = F.normalize(self.q_rel(q[:, 2]), dim=-1).unsqueeze(1).unsqueeze(1)  # [B,1,1,J]
        s_subj = (F.normalize(v_subj, dim=-1) * qs).sum(-1)
        s_loc = (F.normalize(v_loc, dim=-1) * ql).sum(-1)
        s_rel_k = (F.normalize(v_rel, dim=-1) * qr).sum(-1)  # [B, N, 5]
        s_rel_k = s_rel_k * r_present - (1.0 - r_present)
        s_rel = s_rel_k.max(dim=-1).values
        return w[:, 0:1] * s_subj + w[:, 1:2] * s_loc + w[:, 2:3] * s_rel

    def attributes(self, objects):
        v_subj = self.visual(objects)[0]
        return self.attr_cat(v_subj), self.attr_col(v_subj)


def build_vocab(scenes):
    words = {}
    for s in scenes:
        for e in s["expressions"]:
            for w, _ in trimmed(e):
                words[w] = words.get(w, 0) + 1
    return ["<pad>", "<unk>"] + sorted(words)


FILLER = 28


def trimmed(e):
    """Tokens without filler words at either end, at most MAX_TOKENS (as `src/lang/net.rs`)."""
    pairs = list(zip(e["words"], e["classes"]))
    while pairs and pairs[0][1] == FILLER:
        pairs.pop(0)
    while pairs and pairs[-1][1] == FILLER:
        pairs.pop()
    return pairs[:MAX_TOKENS]


def encode(e, index, drop=0.0, rng=None):
    w = np.zeros(MAX_TOKENS, dtype=np.int64)
    c = np.zeros(MAX_TOKENS, dtype=np.int64)
    for k, (word, cls) in enumerate(trimmed(e)):
        wid = index.get(word, 1)
        if drop and rng.random() < drop:
            wid = 1
        w[k] = wid
        c[k] = cls
    return w, c


def objects_tensor(s):
    o = np.zeros((MAX_OBJECTS, FEATS), dtype=np.float32)
    f = np.asarray(s["features"], dtype=np.float32)
    o[: len(f)] = f
    return o


def batch(scenes, index, drop, rng):
    W, C, O, T, S, N = [], [], [], [], [], []
    cats, cols, amask, aobj = [], [], [], []
    for si, s in enumerate(scenes):
        o = objects_tensor(s)
        n = len(s["features"])
        cat = np.zeros(MAX_OBJECTS, dtype=np.int64)
        col = np.zeros(MAX_OBJECTS, dtype=np.int64)
        m = np.zeros(MAX_OBJECTS, dtype=np.float32)
        cat[:n] = s["category"]
        col[:n] = s["color"]
        m[:n] = 1
        cats.append(cat)
        cols.append(col)
        amask.append(m)
        aobj.append(o)
        for e in s["expressions"]:
            w, c = encode(e, index, drop, rng)
            W.append(w)
            C.append(c)
            O.append(o)
            T.append(e["target"])
            S.append(si)
            N.append(n)
    t = lambda x, dt=torch.float32: torch.tensor(np.asarray(x), dtype=dt)
    return (
        t(W, torch.int64),
        t(C, torch.int64),
        t(O),
        t(T, torch.int64),
        t(S, torch.int64),
        t(N, torch.int64),
        t(aobj),
        t(cats, torch.int64),
        t(cols, torch.int64),
        t(amask),
    )


def losses(model, b):
    W, C, O, T, S, N, AO, CAT, COL, AM = b
    s = model(W, C, O)  # [B, 12]
    B = s.shape[0]
    valid = torch.arange(MAX_OBJECTS).unsqueeze(0) < N.unsqueeze(1)
    pos = s.gather(1, T.unsqueeze(1)).squeeze(1)
    wrong = valid & (torch.arange(MAX_OBJECTS).unsqueeze(0) != T.unsqueeze(1))
    h1 = F.relu(M1 + s - pos.unsqueeze(1)) * wrong
    l1 = (h1.sum(1) / wrong.sum(1).clamp(min=1)).mean() + h1.max(1).values.mean()
    # Wrong expressions: other sentences of the same scene about other objects, scored on
    # this sentence's target.
    same = (S.unsqueeze(0) == S.unsqueeze(1)) & (T.unsqueeze(0) != T.unsqueeze(1))  # [b', b]
    s_other = s[:, T]  # s_other[b', b] = score of b's target under sentence b'
    h2 = F.relu(M1 + s_other - pos.unsqueeze(0)) * same
    l2 = (h2.sum(0) / same.sum(0).clamp(min=1)).mean()
    lc, lo = model.attributes(AO)
    m = AM.reshape(-1)
    la = (
        (F.cross_entropy(lc.reshape(-1, 10), CAT.reshape(-1), reduction="none") * m).sum()
        + (F.cross_entropy(lo.reshape(-1, 10), COL.reshape(-1), reduction="none") * m).sum()
    ) / m.sum()
    acc = ((s.masked_fill(~valid, -9.0).argmax(1) == T).float().mean()).item()
    # A listener cross-entropy over the scene's objects (scores times 10): the hinges stop
    # at the margin m1, which is also the margin that flags ambiguity, so without it the
    # runner-up of a clear expression sits just at m1 below the best and is asked about.
    lce = F.cross_entropy((s * 10.0).masked_fill(~valid, -1e4), T)
    return l1 + l2 + 0.1 * la + 0.1 * lce, acc, B


def evaluate(model, scenes, index):
    model.eval()
    right = total = 0
    with torch.no_grad():
        for i in range(0, len(scenes), 64):
            b = batch(scenes[i : i + 64], index, 0.0, None)
            W, C, O, T, S, N = b[:6]
            s = model(W, C, O)
            valid = torch.arange(MAX_OBJECTS).unsqueeze(0) < N.unsqueeze(1)
            right += (s.masked_fill(~valid, -9.0).argmax(1) == T).sum().item()
            total += len(T)
    model.train()
    return right / max(total, 1), total


def held_out_split(scenes, held):
    """Expressions with and without a held-out form."""
    def has(e):
        t = " " + e["text"] + " "
        return any(
            (" " + h.replace("X", "").strip() + " ") in t for h in held
        )
    a, b = [], []
    for s in scenes:
        ea = [e for e in s["expressions"] if has(e)]
        eb = [e for e in s["expressions"] if not has(e)]
        if ea:
            a.append(dict(s, expressions=ea))
        if eb:
            b.append(dict(s, expressions=eb))
    return a, b


HELD_OUT = [
    "coffee mug", "glass", "crate", "sphere", "tin", "dish", "cube", "item",
    "X in the center", "nearest X", "farthest X", "on the left of",
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--train", required=True)
    ap.add_argument("--val", required=True)
    ap.add_argument("--out", default="models")
    ap.add_argument("--epochs", type=int, default=12)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    torch.manual_seed(a.seed)
    random.seed(a.seed)
    torch.set_num_threads(a.threads)
    rng = random.Random(a.seed)
    train = load(a.train)
    val = load(a.val)
    vocab = build_vocab(train)
    index = {w: i for i, w in enumerate(vocab)}
    feats = np.concatenate([np.asarray(s["features"], dtype=np.float32) for s in train])
    mean = feats.mean(0)
    std = np.maximum(feats.std(0), 1e-2)
    model = Listener(len(vocab), mean, std)
    opt = torch.optim.Adam(model.parameters(), lr=4e-4)
    n_expr = sum(len(s["expressions"]) for s in train)
    print(f"{len(train)} training scenes, {n_expr} expressions, vocabulary {len(vocab)}")
    t0 = time.time()
    for epoch in range(a.epochs):
        rng.shuffle(train)
        tot, accs = 0.0, []
        for i in range(0, len(train), 24):
            b = batch(train[i : i + 24], index, 0.1, rng)
            loss, acc, _ = losses(model, b)
            opt.zero_grad()
            loss.backward()
            opt.step()
            tot += loss.item()
            accs.append(acc)
        va, vn = evaluate(model, val, index)
        print(
            f"epoch {epoch}: loss {tot / max(1, len(accs)):.4f} train acc {np.mean(accs):.4f} "
            f"val acc {va:.4f} ({vn}) {time.time() - t0:.0f} s",
            flush=True,
        )
    held, seen = held_out_split(val, HELD_OUT)
    ha, hn = evaluate(model, held, index)
    sa, sn = evaluate(model, seen, index)
    va, vn = evaluate(model, val, index)
    print(f"held-out val: all {va:.4f} ({vn}); with held-out forms {ha:.4f} ({hn}); others {sa:.4f} ({sn})")
    model.eval()
    # Export with the shapes the Rust side uses.
    words = torch.zeros(1, MAX_TOKENS, dtype=torch.int64)
    classes = torch.zeros(1, MAX_TOKENS, dtype=torch.int64)
    objects = torch.zeros(1, MAX_OBJECTS, FEATS)
    torch.onnx.export(
        model,
        (words, classes, objects),
        f"{a.out}/listener.onnx",
        input_names=["words", "classes", "objects"],
        output_names=["scores"],
        opset_version=17,
        dynamo=False,
    )
    with open(f"{a.out}/listener_vocab.json", "w") as f:
        json.dump({"words": vocab}, f)
    # Fixtures: the first expressions of the first validation scenes.
    fixtures = []
    with torch.no_grad():
        for s in val[:8]:
            e = s["expressions"][0]
            w, c = encode(e, index)
            o = objects_tensor(s)
            out = model(
                torch.tensor(w).unsqueeze(0), torch.tensor(c).unsqueeze(0), torch.tensor(o).unsqueeze(0)
            )[0]
            fixtures.append(
                {
                    "text": e["text"],
                    "words": w.tolist(),
                    "classes": c.tolist(),
                    "objects": o[: len(s["features"])].tolist(),
                    "scores": out[: len(s["features"])].tolist(),
                    "target": e["target"],
                }
            )
    with open(f"{a.out}/listener_fixtures.json", "w") as f:
        json.dump({"fixtures": fixtures}, f)
    print(json.dumps({"val_all": va, "val_held_out_forms": ha, "val_other_forms": sa, "n_val": vn, "n_held": hn,
                      "train_scenes": len(train), "train_expressions": n_expr, "vocabulary": len(vocab)}))


if __name__ == "__main__":
    main()
