#!/usr/bin/python3
"""shape_sdm_probe.py PART DUMP TRAIN HOLD [options]

Does a second, different kind of local evidence move the cascade's
held-out points?  A supervised-descent refiner (Xiong and De la Torre
2013: ridge regression from gradient-orientation descriptors to the
points' offsets, in stages) is trained for one part on the TRAIN faces,
from synthetic starts (the annotated points plus noise of the held-out
residual's size), and applied to the fitted points of the HOLD faces
read from a bench_shape_fit dump (VARIANT, default `face`).

PART is `eyes` (points 37-48; a frame from the eyes' own points, outer
corners 100 units apart) or `jaw` (points 1-17; a frame from all 68
points; noise as a common slide of each half along the contour plus
per-point noise along and across it).

Printed per stage: the part's error on the training starts, on synthetic
starts of the HOLD faces, and on the HOLD faces' real fits, the last
paired against the dump's points (mean, se, faces better).  --cv instead
fits the refiner's first stage to the HOLD faces' real residuals, 10-fold
cross-validated within HOLD, at several ridge weights, and a constant
offset (the training folds' mean residual) for comparison.

Descriptors: per point, 4 x 4 cells of 8 gradient-orientation bins
(soft-binned magnitudes, cell sums from integral images), at two cell
sizes, each point's vector L2-normalised, clipped at 0.2 and normalised
again (as SIFT).  numpy and PIL only.

Options: --stages N (2)  --starts N (4 per training face)  --lambda L
(10: ridge weight over the mean eigenvalue)  --variant V  --seed S (1)
--cv
"""
import argparse
import glob
import os
import sys
import time
from multiprocessing import Pool

import numpy as np
from PIL import Image

from shape_pts import dump_points, read_pts, similarity

NB = 8


def read_gray(path):
    a = np.asarray(Image.open(path).convert('RGB'), dtype=np.float32)
    return a @ np.array([0.299, 0.587, 0.114], np.float32)


def read_dump(path, variant):
    out = {}
    for line in open(path):
        f = line.split()
        p = dump_points(f) if f[1:2] == [variant] else None
        if p is not None:
            out[f[0]] = p
    return out


def load_set(d):
    out = []
    for p in sorted(glob.glob(os.path.join(d, '*.pts'))):
        b = p[:-4]
        im = next((b + e for e in ('.jpg', '.png', '.jpeg') if os.path.exists(b + e)), None)
        if im:
            out.append((os.path.basename(b), im, read_pts(p)))
    return out


def bilinear(img, x, y):
    h, w = img.shape[-2:]
    x = np.clip(x, 0, w - 1.001)
    y = np.clip(y, 0, h - 1.001)
    x0 = np.floor(x).astype(np.intp)
    y0 = np.floor(y).astype(np.intp)
    fx, fy = x - x0, y - y0
    return (img[..., y0, x0] * (1 - fx) * (1 - fy) + img[..., y0, x0 + 1] * fx * (1 - fy)
            + img[..., y0 + 1, x0] * (1 - fx) * fy + img[..., y0 + 1, x0 + 1] * fx * fy)


class Part:
    def __init__(self, name, train_truths, sizes):
        self.name = name
        if name == 'eyes':
            self.idx = np.arange(36, 48)
            self.frame_idx = self.idx
            self.pw, self.ph = 160, 80
            self.cells = [2.5, 5.0]
        else:
            self.idx = np.arange(17)
            self.frame_idx = np.arange(68)
            self.pw, self.ph = 280, 280
            self.cells = [5.0, 10.0]
        self.sizes = sizes
        acc = [self.canon(t)[self.frame_idx] for t in train_truths]
        self.mean = np.mean(acc, 0) + np.array([self.pw / 2, self.ph / 2 - (0 if name == 'eyes' else 30)])

    @staticmethod
    def canon(t):
        A, c = similarity(np.array([t[36], t[45]]), np.array([[-50., 0], [50., 0]]))
        return t @ A.T + c

    def frame(self, s):
        return similarity(s[self.frame_idx], self.mean)

    def perturb(self, t, rng):
        A, c = similarity(np.array([t[36], t[45]]), np.array([[-50., 0], [50., 0]]))
        u = t @ A.T + c
        k = self.idx
        if self.name == 'eyes':
            sh, pt = self.sizes
            for h in (0, 6):
                u[k[h:h + 6]] += rng.normal(0, sh, 2)
            u[k] += rng.normal(0, pt, (len(k), 2))
        else:
            slide, along, across = self.sizes
            j = u[k]
            tg = np.gradient(j, axis=0)
            tg /= np.linalg.norm(tg, axis=1, keepdims=True)
            nm = np.stack([-tg[:, 1], tg[:, 0]], 1)
            al = rng.normal(0, along, len(k))
            al[1:8] += rng.normal(0, slide)
            al[9:16] += rng.normal(0, slide)
            ac = rng.normal(0, across, len(k))
            u[k] += al[:, None] * tg + ac[:, None] * nm
            u += rng.normal(0, 0.5, u.shape)
        return (u - c) @ np.linalg.inv(A).T

    def descriptor(self, img, s):
        A, c = self.frame(s)
        Ai = np.linalg.inv(A)
        yy, xx = np.mgrid[0:self.ph, 0:self.pw].astype(np.float64)
        src = (np.stack([xx.ravel(), yy.ravel()], 1) - c) @ Ai.T
        patch = bilinear(img, src[:, 0], src[:, 1]).reshape(self.ph, self.pw)
        gy, gx = np.gradient(patch)
        mag = np.hypot(gx, gy)
        ang = (np.arctan2(gy, gx) % (2 * np.pi)) * (NB / (2 * np.pi))
        i0 = np.floor(ang).astype(np.intp) % NB
        f = ang - np.floor(ang)
        ch = np.zeros((NB, self.ph + 1, self.pw + 1))
        for b in range(NB):
            v = mag * ((i0 == b) * (1 - f) + (((i0 + 1) % NB) == b) * f)
            ch[b, 1:, 1:] = v.cumsum(0).cumsum(1)   # integral image
        p = s[self.idx] @ A.T + c
        out = []
        for cs in self.cells:
            offs = (np.arange(4) - 2) * cs
            gx0, gy0 = np.meshgrid(offs, offs)
            x0 = (p[:, 0:1] + gx0.ravel()[None]).ravel()
            y0 = (p[:, 1:2] + gy0.ravel()[None]).ravel()
            box = (bilinear(ch, x0 + cs, y0 + cs) - bilinear(ch, x0, y0 + cs)
                   - bilinear(ch, x0 + cs, y0) + bilinear(ch, x0, y0))
            v = box.T.reshape(len(self.idx), 16 * NB)
            v = np.minimum(v / (np.linalg.norm(v, axis=1, keepdims=True) + 1e-3), 0.2)
            v /= np.linalg.norm(v, axis=1, keepdims=True) + 1e-6
            out.append(v)
        return np.concatenate(out, 1).ravel()

    def target(self, s, t):
        return ((t[self.idx] - s[self.idx]) @ self.frame(s)[0].T).ravel()

    def step(self, s, dy):
        s2 = s.copy()
        s2[self.idx] += dy.reshape(-1, 2) @ np.linalg.inv(self.frame(s)[0]).T
        return s2

    def error(self, s, t):
        return np.linalg.norm(s[self.idx] - t[self.idx], axis=1).mean() / np.linalg.norm(t[36] - t[45])


PART = None


def _job(a):
    path, shapes = a
    g = read_gray(path)
    return [PART.descriptor(g, s) for s in shapes]


def describe(pool, items, shapes):
    return pool.map(_job, [(it[1], sh) for it, sh in zip(items, shapes)], chunksize=8)


def ridge(X, Y, lam):
    mu, ym = X.mean(0), Y.mean(0)
    Xc = X - mu
    if Xc.shape[0] < Xc.shape[1]:   # dual form
        K = Xc @ Xc.T
        a = np.linalg.solve(K + lam * np.trace(K) / K.shape[0] * np.eye(K.shape[0]), Y - ym)
        R = Xc.T @ a
    else:
        C = Xc.T @ Xc
        R = np.linalg.solve(C + lam * np.trace(C) / C.shape[0] * np.eye(C.shape[0]), Xc.T @ (Y - ym))
    return mu, ym, R


def paired(e, e0):
    d = e - e0
    return '%.5f -> %.5f (median %.5f -> %.5f), paired %+.5f (se %.5f), %d of %d better' % (
        e0.mean(), e.mean(), np.median(e0), np.median(e), d.mean(), d.std(ddof=1) / np.sqrt(len(d)),
        (d < 0).sum(), len(d))


def main():
    global PART
    ap = argparse.ArgumentParser(description='supervised-descent probe of the fitted points')
    ap.add_argument('part', choices=['eyes', 'jaw'])
    ap.add_argument('dump')
    ap.add_argument('train')
    ap.add_argument('hold')
    ap.add_argument('--variant', default='face')
    ap.add_argument('--stages', type=int, default=2)
    ap.add_argument('--starts', type=int, default=4)
    ap.add_argument('--lambda', dest='lam', type=float, default=10.0)
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--cv', action='store_true')
    a = ap.parse_args()
    t0 = time.time()
    rng = np.random.default_rng(a.seed)
    train = load_set(a.train)
    fits = read_dump(a.dump, a.variant)
    hold = [h for h in load_set(a.hold) if h[0] in fits]
    if not train or not hold:
        sys.exit('shape_sdm_probe: no training faces or no held-out faces in the dump')
    # noise sizes (units: outer eye corners 100 apart) from the held-out residual
    # (bench/shape_jaw_slide.py; the eyes' common shift and per-point remainder)
    sizes = (1.1, 0.9) if a.part == 'eyes' else (5.7, 3.3, 3.9)
    PART = Part(a.part, [t for _, _, t in train], sizes)
    ht = [h[2] for h in hold]
    hs = [fits[h[0]] for h in hold]
    e0 = np.array([PART.error(s, t) for s, t in zip(hs, ht)])
    print('%s: %d training faces, %d held-out fits (%s)' % (a.part, len(train), len(hold), a.variant))
    with Pool(2) as pool:
        if a.cv:
            X = np.array([d[0] for d in describe(pool, hold, [[s] for s in hs])])
            Y = np.array([PART.target(s, t) for s, t in zip(hs, ht)])
            order = np.random.default_rng(0).permutation(len(X))
            for lam in (1, 10, 100, 1000, None):
                pred = np.zeros_like(Y)
                for k in range(10):
                    te = order[k::10]
                    tr = np.setdiff1d(order, te)
                    tr = tr[e0[tr] < 0.1]
                    if lam is None:
                        pred[te] = Y[tr].mean(0)
                    else:
                        mu, ym, R = ridge(X[tr], Y[tr], lam)
                        pred[te] = (X[te] - mu) @ R + ym
                e = np.array([PART.error(PART.step(s, p), t) for s, p, t in zip(hs, pred, ht)])
                print('cv on real residuals, %s: %s' % ('constant offset' if lam is None else 'lambda %g' % lam, paired(e, e0)))
            return
        truths = [t for _, _, t in train]
        S = [[PART.perturb(t, rng) for _ in range(a.starts)] for t in truths]
        hy = [PART.perturb(t, rng) for t in ht]
        flat = lambda L: [s for x in L for s in x]
        rep = [t for t in truths for _ in range(a.starts)]
        print('start: training %.5f, held-out synthetic %.5f (median %.5f), held-out fits %.5f (median %.5f)' % (
            np.mean([PART.error(s, t) for s, t in zip(flat(S), rep)]),
            np.mean([PART.error(s, t) for s, t in zip(hy, ht)]), np.median([PART.error(s, t) for s, t in zip(hy, ht)]),
            e0.mean(), np.median(e0)), flush=True)
        for st in range(a.stages):
            F = describe(pool, train, S)
            X = np.array(flat(F))
            Y = np.array([PART.target(s, t) for s, t in zip(flat(S), rep)])
            mu, ym, R = ridge(X, Y, a.lam)
            S = [[PART.step(s, (f - mu) @ R + ym) for s, f in zip(ss, ff)] for ss, ff in zip(S, F)]
            hy2 = [PART.step(s, (f[0] - mu) @ R + ym) for s, f in zip(hy, describe(pool, hold, [[s] for s in hy]))]
            hs2 = [PART.step(s, (f[0] - mu) @ R + ym) for s, f in zip(hs, describe(pool, hold, [[s] for s in hs]))]
            # how far the stage moves the points (the error's units), synthetic and real starts
            mv_y = np.mean([np.linalg.norm(b[PART.idx] - a_[PART.idx], axis=1).mean()
                            / np.linalg.norm(t[36] - t[45]) for a_, b, t in zip(hy, hy2, ht)])
            mv_s = np.mean([np.linalg.norm(b[PART.idx] - a_[PART.idx], axis=1).mean()
                            / np.linalg.norm(t[36] - t[45]) for a_, b, t in zip(hs, hs2, ht)])
            hy, hs = hy2, hs2
            e = np.array([PART.error(s, t) for s, t in zip(hs, ht)])
            print('stage %d: training %.5f, held-out synthetic %.5f (median %.5f, moved %.5f), held-out fits %s (moved %.5f) [%.0f s]' % (
                st + 1, np.mean([PART.error(s, t) for s, t in zip(flat(S), rep)]),
                np.mean([PART.error(s, t) for s, t in zip(hy, ht)]),
                np.median([PART.error(s, t) for s, t in zip(hy, ht)]), mv_y, paired(e, e0), mv_s, time.time() - t0), flush=True)


if __name__ == '__main__':
    main()
