#!/usr/bin/env python3
"""lids_paired.py A.dump B.dump: two models' bench_lids --dump files (the
same faces and levels) compared face by face.

For every row kind (photo; fit and track at each level) over the faces
both dumps hold: the paired difference B - A of the eye NME (all faces,
and the faces whose two fits are both at most 0.10) and of the opening
error |fitted - true| (both eyes averaged; a face is left out of the
opening figures when either fit's eye NME exceeds 0.10, as bench_lids
does), with its standard error and how many faces got better
/ worse, and each model's "followed" (the drop of the mean fitted
opening from the open frame's fit over the drop of the true one; the open
frame is the level-1 fit row, so the dumps need level 1 among --levels).
The photo rows also for the faces whose narrower annotated eye opening is
below 0.2. Standard library only."""
import math
import sys


def read(path):
    d = {}
    for line in open(path):
        f = line.split()
        if len(f) < 10:
            continue
        v = [float(x) for x in f[3:10]]
        d[(f[0], f[1], float(f[2]))] = {
            'eye': v[0], 'nme': v[1], 'true': v[2:4], 'fit': v[4:6], 'conf': v[6]}
    return d


def paired(ds):
    n = len(ds)
    if n < 2:
        return float('nan'), float('nan')
    m = sum(ds) / n
    sd = math.sqrt(sum((x - m) ** 2 for x in ds) / (n - 1))
    return m, sd / math.sqrt(n)


def operr(r):
    return sum(abs(r['fit'][k] - r['true'][k]) for k in (0, 1)) / 2


def followed(d, names, path, level):
    dt = df = 0.0
    for n in names:
        o, q = d.get((n, 'fit', 1.0)), d[(n, path, level)]
        if o is None or o['eye'] > 0.1 or q['eye'] > 0.1:
            continue
        for k in (0, 1):
            dt += o['true'][k] - q['true'][k]
            df += o['fit'][k] - q['fit'][k]
    return df / dt if abs(dt) > 1e-9 else float('nan')


def row(a, b, names, path, level, tag):
    de = [b[(n, path, level)]['eye'] - a[(n, path, level)]['eye'] for n in names]
    ok = [n for n in names
          if a[(n, path, level)]['eye'] <= 0.1 and b[(n, path, level)]['eye'] <= 0.1]
    do = [operr(b[(n, path, level)]) - operr(a[(n, path, level)]) for n in ok]
    dk = [b[(n, path, level)]['eye'] - a[(n, path, level)]['eye'] for n in ok]
    me, se = paired(de)
    mk, sk = paired(dk)
    mo, so = paired(do)
    better = sum(1 for x in de if x < 0)
    worse = sum(1 for x in de if x > 0)
    out = (f"| {tag} | {len(names)} | {sum(a[(n, path, level)]['eye'] for n in names) / len(names):.4f}"
           f" | {sum(b[(n, path, level)]['eye'] for n in names) / len(names):.4f}"
           f" | {me:+.5f} ({se:.5f}) {better}b/{worse}w"
           f" | {mk:+.5f} ({sk:.5f}) | {mo:+.5f} ({so:.5f}) | {len(ok)} |")
    if path != 'photo' and level != 1.0:
        out += (f" {followed(a, names, path, level):.2f} -> "
                f"{followed(b, names, path, level):.2f} |")
    else:
        out += " - |"
    print(out)


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip().split('\n')[0], file=sys.stderr)
        return 2
    a, b = read(sys.argv[1]), read(sys.argv[2])
    keys = sorted(set(a) & set(b))
    kinds = sorted({(k[1], k[2]) for k in keys},
                   key=lambda t: ({'photo': 0, 'fit': 1, 'track': 2}.get(t[0], 3), -t[1]))
    print(f"A = {sys.argv[1]}, B = {sys.argv[2]}: paired B - A (se), b/w = faces better / worse")
    print("| rows | faces | eye NME A | eye NME B | eye NME B - A | the same, both <= 0.10 | "
          "opening error B - A | faces <= 0.10 | followed A -> B |")
    print("|---|---|---|---|---|---|---|---|---|")
    for path, level in kinds:
        names = sorted(k[0] for k in keys if k[1] == path and k[2] == level)
        if path == 'photo':
            row(a, b, names, path, level, 'photo, all')
            narrow = [n for n in names if min(a[(n, path, level)]['true']) < 0.2]
            if len(narrow) > 1:
                row(a, b, narrow, path, level, 'photo, annotated opening < 0.2')
        else:
            row(a, b, names, path, level, f"{path} {level:g}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
