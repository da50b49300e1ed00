"""Initial particle arrangements: rough frozen plates and loose beds to pour.

All functions return positions in metres, as NumPy arrays of shape (N, 3),
with the seed's axes (x streamwise, y up, z spanwise).
"""
import numpy as np

__all__ = ["bumpy_plate", "loose_lattice", "slab_volume_fraction"]


def _rng(seed):
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


def bumpy_plate(length_x, length_z, diameter, y=None, relief=0.5, seed=0):
    """A rough plate of frozen spheres: a square lattice with random heights.

    Parameters
    ----------
    length_x, length_z : float
        Plate size [m]; the lattice spacing is adjusted so that a whole number
        of spheres (spacing >= one diameter) tiles each periodic length.
    diameter : float
        Sphere diameter [m].
    y : float, optional
        Mean height of the sphere centres [m]; default ``relief * diameter``
        above one radius, so that no sphere pokes below y = 0.
    relief : float
        Heights are uniform in ``y +- relief * diameter / 2`` (dimensionless).
        With the default 0.5 and spacing ~d the surface felt by a grain of the
        same size has a peak-to-valley relief of about one diameter.  (The
        scenes pass their own ``plate_relief``, default 0.8: the seed's
        roughness; this default is the DEM core's settling tests'.)
    seed : int or numpy.random.Generator
        Random seed.

    Returns
    -------
    numpy.ndarray (N, 3)
        Sphere centres [m].
    """
    if diameter <= 0 or length_x < diameter or length_z < diameter:
        raise ValueError("diameter must be > 0 m and the plate at least one diameter wide")
    if not (0.0 <= relief <= 2.0):
        raise ValueError(f"relief must be in [0, 2] diameters, got {relief!r}")
    rng = _rng(seed)
    nx = int(np.floor(length_x / diameter))
    nz = int(np.floor(length_z / diameter))
    sx = length_x / nx
    sz = length_z / nz
    gx, gz = np.meshgrid((np.arange(nx) + 0.5) * sx, (np.arange(nz) + 0.5) * sz, indexing="ij")
    if y is None:
        y = 0.5 * diameter + 0.5 * relief * diameter
    heights = y + relief * diameter * (rng.random(gx.size) - 0.5)
    return np.column_stack([gx.ravel(), heights, gz.ravel()])


def loose_lattice(lower, upper, diameter, n=None, spacing=1.2, jitter=0.1, seed=0):
    """Spheres on a jittered cubic lattice, for pouring.

    Parameters
    ----------
    lower, upper : sequence of 3 float
        Corners of the region to fill [m] (centres stay half a spacing inside).
    diameter : float
        Sphere diameter [m].
    n : int, optional
        Number of spheres; default: fill the region.  Lattice sites are filled
        from the bottom (low y) up.
    spacing : float
        Lattice spacing in diameters (> 1 + jitter, so nothing overlaps).
    jitter : float
        Random displacement of each sphere, uniform in +- jitter/2 diameters
        per axis.
    seed : int or numpy.random.Generator
        Random seed.

    Returns
    -------
    numpy.ndarray (N, 3)
        Sphere centres [m].
    """
    if spacing - jitter <= 1.0:
        raise ValueError(f"spacing - jitter must exceed 1 diameter, got {spacing} - {jitter}")
    rng = _rng(seed)
    lower = np.asarray(lower, float)
    upper = np.asarray(upper, float)
    step = spacing * diameter
    counts = np.floor((upper - lower) / step).astype(int)
    if np.any(counts < 1):
        raise ValueError("the region is smaller than one lattice spacing")
    axes = [lower[a] + (np.arange(counts[a]) + 0.5) * (upper[a] - lower[a]) / counts[a]
            for a in range(3)]
    gy, gx, gz = np.meshgrid(axes[1], axes[0], axes[2], indexing="ij")
    pts = np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()])
    if n is not None:
        if n > len(pts):
            raise ValueError(f"n = {n} spheres do not fit: the region holds {len(pts)}")
        pts = pts[:n]
    return pts + jitter * diameter * (rng.random(pts.shape) - 0.5)


def slab_volume_fraction(positions, radius, y0, y1, area):
    """Solid volume fraction of spheres inside the slab y0 < y < y1.

    Each sphere contributes the exact volume of its part inside the slab
    (spherical caps), so the result has no binning error.

    Parameters
    ----------
    positions : array (N, 3)
        Centres [m].
    radius : float or array (N,)
        Radii [m].
    y0, y1 : float
        Slab bounds [m].
    area : float
        Horizontal cross-section of the slab [m^2].

    Returns
    -------
    float
        Volume fraction (dimensionless).
    """
    y = np.asarray(positions, float)[:, 1]
    r = np.broadcast_to(np.asarray(radius, float), y.shape)

    def below(h):  # volume of the part of each sphere below height h
        t = np.clip(h - (y - r), 0.0, 2.0 * r)
        return np.pi * t**2 * (3.0 * r - t) / 3.0

    vol = np.sum(below(y1) - below(y0))
    return float(vol / (area * (y1 - y0)))
