"""Helpers shared by the shape benchmark scripts (shape_jaw_slide.py,
shape_sdm_probe.py): 300-W .pts files, bench_shape_fit dumps, and the
least-squares similarity between two point sets. numpy only."""
import numpy as np


def read_pts(path):
    """The 68 points of a 300-W .pts file (as written, 1-based)."""
    text = open(path).read()
    body = text.split('{', 1)[1].split('}', 1)[0].split()
    return np.array([float(x) for x in body]).reshape(68, 2)


def dump_points(fields):
    """The 68 fitted points of a split bench_shape_fit dump line, or None."""
    if len(fields) < 9 + 136:
        return None
    return np.array([float.fromhex(x) for x in fields[9:9 + 136]]).reshape(68, 2)


def similarity(src, dst):
    """A (2x2) and t with dst ~ src @ A.T + t, least squares over the rows."""
    ms, md = src.mean(0), dst.mean(0)
    s, d = src - ms, dst - md
    ss = (s * s).sum()
    a = (s * d).sum() / ss
    b = (s[:, 0] * d[:, 1] - s[:, 1] * d[:, 0]).sum() / ss
    A = np.array([[a, -b], [b, a]])
    return A, md - ms @ A.T
