#!/usr/bin/env python3
"""shape_jaw_slide.py DUMP DATA [VARIANT] [--cache CACHE]: where the jaw's
error lies, from a bench_shape_fit --dump file of the faces in DATA (their
.pts files; the faces whose NME is at most 0.10 only).

Each jaw point's error is split along the annotated contour (the direction
from its annotated neighbour before to the one after) and across it, in
units of the annotated outer eye-corner distance (as the NME). Then, for
each half of the jaw (points 1-7, 9-15), the share of the along-contour
error variance that is one slide common to the half (the half's mean
along-contour error), and what an oracle that removed that slide from
points 0-8 and 8-16 (the chin by the mean of both halves) would make of
the NME and the jaw's error. Last, the correlation of each half's slide
with a few things the fit knows (its yaw, the jaw's width, the chin, and,
with --cache, the detector box's offset and size in the fitted face's
frame) and with the errors of the half's end points along the contour.
Then, for every part (brows, eyes, nose bridge, outer lip, jaw halves), the
share of its squared error that is its common shift (the mean of its
points' errors), the correlations of the parts' shifts along and across
the annotated eye line, and the NME with the whole face's best similarity
taken out. VARIANT defaults to "default". Needs numpy (python3-numpy)."""
import os
import sys

import numpy as np

from shape_pts import dump_points, read_pts, similarity


def main(argv):
    args = [a for a in argv if not a.startswith('--')]
    cache = None
    if '--cache' in argv:
        cache = argv[argv.index('--cache') + 1]
        args.remove(cache)
    if len(args) < 2:
        sys.stderr.write(__doc__)
        return 2
    dump, data = args[0], args[1]
    variant = args[2] if len(args) > 2 else 'default'
    names, fit, truth = [], [], []
    for line in open(dump):
        f = line.split()
        p = dump_points(f) if f[1:2] == [variant] and float(f[2]) <= 0.1 else None
        if p is None:
            continue
        names.append(f[0])
        fit.append(p)
        truth.append(read_pts(os.path.join(data, f[0] + '.pts')))
    if not names:
        sys.stderr.write('shape_jaw_slide: no faces of variant %s in %s\n' % (variant, dump))
        return 1
    F, T = np.array(fit), np.array(truth)
    iod = np.linalg.norm(T[:, 36] - T[:, 45], axis=1)
    tangent = np.zeros((len(F), 17, 2))
    along = np.zeros((len(F), 17))
    across = np.zeros((len(F), 17))
    for j in range(17):
        t = T[:, min(j + 1, 16)] - T[:, max(j - 1, 0)]
        t /= np.linalg.norm(t, axis=1)[:, None]
        tangent[:, j] = t
        r = (F[:, j] - T[:, j]) / iod[:, None]
        along[:, j] = (r * t).sum(1)
        across[:, j] = r[:, 1] * t[:, 0] - r[:, 0] * t[:, 1]
    print('%d faces (variant %s, NME <= 0.10)' % (len(F), variant))
    print('jaw error along the contour: rms %.4f; across it: rms %.4f'
          % (np.sqrt((along ** 2).mean()), np.sqrt((across ** 2).mean())))
    slide = {}
    for name, idx in (('left half (1-7)', range(1, 8)), ('right half (9-15)', range(9, 16))):
        a = along[:, list(idx)]
        m = a.mean(1)
        slide[name] = m
        share = 1 - ((a - m[:, None]) ** 2).mean() / (a ** 2).mean()
        print('%s: slide sd %.4f (mean %+.4f), %.0f%% of the along-contour variance'
              % (name, m.std(), m.mean(), 100 * share))
    left, right = slide['left half (1-7)'], slide['right half (9-15)']
    G = F.copy()
    for j in range(17):
        s = left if j < 8 else right if j > 8 else 0.5 * (left + right)
        G[:, j] -= (s * iod)[:, None] * tangent[:, j]

    def nme(P, lo=0, hi=68):
        return (np.linalg.norm(P[:, lo:hi] - T[:, lo:hi], axis=2).mean(1) / iod).mean()
    print('oracle without the slides: NME %.4f -> %.4f, jaw %.4f -> %.4f'
          % (nme(F), nme(G), nme(F, 0, 17), nme(G, 0, 17)))
    e0, e1 = F[:, 36:42].mean(1), F[:, 42:48].mean(1)
    eiod = np.linalg.norm(e1 - e0, axis=1)
    ex = (e1 - e0) / eiod[:, None]
    ey = np.stack([-ex[:, 1], ex[:, 0]], 1)
    mid = 0.5 * (e0 + e1)
    known = [
        ('yaw (nose tip along the eyes)', ((F[:, 30] - mid) * ex).sum(1) / eiod),
        ('jaw width', np.linalg.norm(F[:, 16] - F[:, 0], axis=1) / eiod),
        ('chin below the eyes', ((F[:, 8] - mid) * ey).sum(1) / eiod),
        ('point 0 along', along[:, 0]), ('point 8 along', along[:, 8]),
        ('point 16 along', along[:, 16]),
    ]
    if cache:
        box = {}
        for line in open(cache):
            f = line.split()
            box[f[0]] = [float(x) for x in f[2:6]]
        B = np.array([box[n] for n in names])
        c = np.stack([B[:, 0] + B[:, 2] / 2, B[:, 1] + B[:, 3] / 2], 1) - mid
        known += [('box centre along the eyes', (c * ex).sum(1) / eiod),
                  ('box centre below the eyes', (c * ey).sum(1) / eiod),
                  ('box size', B[:, 2] / eiod)]
    print('correlation of the slides with:')
    for name, v in known:
        print('  %-28s left %+.2f  right %+.2f'
              % (name, np.corrcoef(v, left)[0, 1], np.corrcoef(v, right)[0, 1]))
    print('  the other half\'s slide      %+.2f' % np.corrcoef(left, right)[0, 1])
    parts_report(F, T, iod)
    return 0


PARTS = [('brow 17-21', range(17, 22)), ('brow 22-26', range(22, 27)),
         ('eye 36-41', range(36, 42)), ('eye 42-47', range(42, 48)),
         ('nose bridge 27-30', range(27, 31)), ('outer lip 48-59', range(48, 60)),
         ('jaw 0-7', range(0, 8)), ('jaw 9-16', range(9, 17))]


def best_similarity(P, Q):
    """P moved by the similarity that best maps it onto Q (least squares)."""
    A, t = similarity(P, Q)
    return P @ A.T + t


def parts_report(F, T, iod):
    e0, e1 = T[:, 36:42].mean(1), T[:, 42:48].mean(1)
    ex = (e1 - e0) / np.linalg.norm(e1 - e0, axis=1)[:, None]
    ey = np.stack([-ex[:, 1], ex[:, 0]], 1)
    shift = {}
    print('each part\'s common shift:')
    for name, idx in PARTS:
        idx = list(idx)
        r = (F[:, idx] - T[:, idx]) / iod[:, None, None]
        m = r.mean(1)
        share = 1 - ((r - m[:, None]) ** 2).sum(2).mean() / (r ** 2).sum(2).mean()
        shift[name] = np.stack([(m * ex).sum(1), (m * ey).sum(1)], 1)
        print('  %-18s error %.4f, its shift %.0f%% of the squared error'
              % (name, np.linalg.norm(r, axis=2).mean(), 100 * share))
    for axis, label in ((0, 'along'), (1, 'across')):
        print('correlations of the shifts %s the eye line:' % label)
        for a, _ in PARTS:
            print('  %-18s %s' % (a, ' '.join(
                '%+.2f' % np.corrcoef(shift[a][:, axis], shift[b][:, axis])[0, 1]
                for b, _ in PARTS)))
    G = np.array([best_similarity(F[i], T[i]) for i in range(len(F))])
    print('NME %.4f; with the whole face\'s best similarity taken out %.4f'
          % ((np.linalg.norm(F - T, axis=2).mean(1) / iod).mean(),
             (np.linalg.norm(G - T, axis=2).mean(1) / iod).mean()))


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
