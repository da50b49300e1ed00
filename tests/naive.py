"""Slow, obviously correct twins of the engine's kernels (for the tests only)."""
import numpy as np


def pairs_within(x, radius, fixed, box, periodic, cutoff_extra):
    """All pairs i < j closer than r_i + r_j + cutoff_extra, by brute force."""
    n = len(x)
    out = []
    for i in range(n):
        d = x - x[i]
        for a in range(3):
            if periodic[a]:
                d[:, a] -= box[a] * np.rint(d[:, a] / box[a])
        dist = np.linalg.norm(d, axis=1)
        for j in range(i + 1, n):
            if fixed[i] and fixed[j]:
                continue
            if dist[j] < radius[i] + radius[j] + cutoff_extra:
                out.append((i, j))
    return sorted(out)


def normal_forces(x, v, radius, mass, fixed, box, periodic, kn, c_e):
    """Frictionless spring-dashpot forces of all overlapping pairs (N, 3) [N].

    Plain Eq. FC of the seed with eta_n = c_e sqrt(m_eff kn), using the given
    velocities for the dashpot (no edge weights: compare away from onsets).
    """
    n = len(x)
    f = np.zeros((n, 3))
    invm = np.where(fixed, 0.0, 1.0 / mass)
    for i, j in pairs_within(x, radius, fixed, box, periodic, 0.0):
        d = x[j] - x[i]
        for a in range(3):
            if periodic[a]:
                d[a] -= box[a] * np.rint(d[a] / box[a])
        dist = np.linalg.norm(d)
        nrm = d / dist
        delta = radius[i] + radius[j] - dist
        m_eff = 1.0 / (invm[i] + invm[j])
        vn = np.dot(v[i] - v[j], nrm)
        fn = kn * delta + c_e * np.sqrt(m_eff * kn) * vn
        f[i] -= fn * nrm
        f[j] += fn * nrm
    return f
