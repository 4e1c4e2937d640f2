"""In-situ diagnostics of a run, computed from particle arrays.

Pütz & Nielaba, Phys. Rev. E 94, 022616 (2016), secs. II C and III. Every particle is
either liquid (rho_i > rho_threshold, by default the critical density rho_c = 1/(3b) = 2/3)
or vapour (rho_i <= rho_threshold). From that split:

- the characteristic domain lengths xi_l and xi_v (eq. 17): the mean, over the particles
  of one phase, of the periodic minimum distance to the nearest particle of the other
  phase;
- the liquid mass fraction mu_l = M_l / M_tot (eq. 18);
- the phase tracks of Fig. 2: median density and arithmetic-mean temperature per phase;
- density histograms on fixed bin edges (Fig. 8, 50 bins);
- the conserved totals (kinetic, internal and total energy, momentum) as checks;
- a kernel-interpolated density slice for Fig. 1.

All functions take plain numpy arrays: ``pos`` and ``vel`` of shape (N, 3), per-particle
arrays of shape (N,), ``box = (Lx, Ly, Lz)`` of the periodic box (non-cubic boxes are
fine). Nearest-neighbour distances use :class:`scipy.spatial.cKDTree` with
``boxsize=box``, so a full diagnostics call costs two tree builds and two k=1 queries,
O(N log N) (about 0.1 s at N = 10^5 on two cores).

Empty phases: when either phase has no particle, xi_l and xi_v are undefined and are
returned as NaN (the paper plots xi_v(0) = 1 at t = 0, a convention for "no liquid yet";
plotting code may substitute that). Phase medians and means of an empty phase are NaN too;
counts and masses are 0.

Density slice (Fig. 1). The PyPI package ``sarracen`` (1.4.1) was inspected and not
adopted: it ships only B-spline kernels (cubic, quartic, quintic; no Wendland C4 without
writing a numba kernel class), it has no periodic boundaries (ghost particles would have to
be made by hand), its 3D cross-section is a single plane rather than a slab average, and it
pulls in numba/llvmlite and seaborn, which the project does not otherwise need. Instead
:func:`density_slice` evaluates the SPH interpolant rho(x) = sum_j m_j W(|x - x_j|, h_j)
(eq. 5 at arbitrary points, Wendland C4 kernel of eq. 4 with h the support radius) on a
pixel grid at a few z levels across the slab, with periodic images through cKDTree, and
averages over the levels.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

#: Van der Waals b of the paper (reduced units); 1/b = 2 is the density singularity.
B_DEFAULT = 0.5
#: Critical density rho_c = 1/(3b) = 2/3: the liquid/vapour threshold of sec. II C.
RHO_C_DEFAULT = 2.0 / 3.0
#: Default histogram edges: 50 bins between 0 and 1/b = 2 (Fig. 8).
HIST_EDGES_DEFAULT = np.linspace(0.0, 1.0 / B_DEFAULT, 51)


def wrap_positions(pos: np.ndarray, box: np.ndarray | tuple[float, ...]) -> np.ndarray:
    """Return positions wrapped into [0, L) per axis (cKDTree's periodic domain).

    ``np.mod`` can round a tiny negative coordinate up to exactly L, and a coordinate may
    sit exactly at L already; both are mapped to 0.
    """
    box = np.asarray(box, dtype=np.float64)
    p = np.mod(np.asarray(pos, dtype=np.float64), box)
    return np.where(p >= box, 0.0, p)


def liquid_mask(rho: np.ndarray, rho_threshold: float = RHO_C_DEFAULT) -> np.ndarray:
    """Boolean mask of liquid particles, rho_i > rho_threshold (sec. II C)."""
    return np.asarray(rho) > rho_threshold


def _nearest_other_phase(
    pos_from: np.ndarray, pos_to: np.ndarray, box: np.ndarray, workers: int
) -> np.ndarray:
    """Periodic distance from each point of ``pos_from`` to its nearest in ``pos_to``."""
    tree = cKDTree(pos_to, boxsize=box)
    dist, _ = tree.query(pos_from, k=1, workers=workers)
    return dist


def _domain_lengths(
    pos: np.ndarray,
    rho: np.ndarray,
    box: np.ndarray | tuple[float, ...],
    rho_threshold: float,
    workers: int,
    which: str,
) -> tuple[float, float]:
    """(xi_l, xi_v) of eq. (17); ``which`` in {"l", "v", "both"} skips unneeded work."""
    box = np.asarray(box, dtype=np.float64)
    p = wrap_positions(pos, box)
    liquid = liquid_mask(rho, rho_threshold)
    p_l, p_v = p[liquid], p[~liquid]
    if len(p_l) == 0 or len(p_v) == 0:
        return float("nan"), float("nan")
    xi_l = xi_v = float("nan")
    if which in ("l", "both"):
        xi_l = float(np.mean(_nearest_other_phase(p_l, p_v, box, workers)))
    if which in ("v", "both"):
        xi_v = float(np.mean(_nearest_other_phase(p_v, p_l, box, workers)))
    return xi_l, xi_v


def liquid_domain_length(
    pos: np.ndarray,
    rho: np.ndarray,
    box: np.ndarray | tuple[float, ...],
    rho_threshold: float = RHO_C_DEFAULT,
    workers: int = -1,
) -> float:
    """Characteristic length of the liquid, xi_l (eq. 17).

    The mean, over liquid particles (rho_i > rho_threshold), of the periodic minimum
    distance to the nearest vapour particle. NaN if either phase is empty.
    ``workers`` is passed to :meth:`cKDTree.query` (-1: all cores).
    """
    return _domain_lengths(pos, rho, box, rho_threshold, workers, "l")[0]


def vapour_domain_length(
    pos: np.ndarray,
    rho: np.ndarray,
    box: np.ndarray | tuple[float, ...],
    rho_threshold: float = RHO_C_DEFAULT,
    workers: int = -1,
) -> float:
    """Characteristic length of the vapour, xi_v (eq. 17 with the phases swapped).

    The mean, over vapour particles (rho_i <= rho_threshold), of the periodic minimum
    distance to the nearest liquid particle. NaN if either phase is empty.
    """
    return _domain_lengths(pos, rho, box, rho_threshold, workers, "v")[1]


def liquid_mass_fraction(
    mass: np.ndarray | float, rho: np.ndarray, rho_threshold: float = RHO_C_DEFAULT
) -> float:
    """Liquid mass fraction mu_l = M_l / M_tot (eq. 18); ``mass`` may be a scalar."""
    rho = np.asarray(rho)
    m = np.broadcast_to(np.asarray(mass, dtype=np.float64), rho.shape)
    m_tot = float(np.sum(m))
    if m_tot == 0.0:
        return float("nan")
    return float(np.sum(m[liquid_mask(rho, rho_threshold)])) / m_tot


def phase_tracks(
    rho: np.ndarray,
    T: np.ndarray,
    mass: np.ndarray | float,
    rho_threshold: float = RHO_C_DEFAULT,
) -> dict[str, float]:
    """Phase tracks of Fig. 2: median density and mean temperature of each phase.

    The paper uses the median density (robust against the strong deviations of diffuse
    interfaces) and the arithmetic mean temperature (sec. III). Returns ``rho_l``,
    ``rho_v``, ``T_l``, ``T_v`` (NaN for an empty phase), the counts ``N_l``, ``N_v`` and
    the phase masses ``M_l``, ``M_v`` (``mass`` is used only for the latter).
    """
    rho = np.asarray(rho, dtype=np.float64)
    T = np.asarray(T, dtype=np.float64)
    m = np.broadcast_to(np.asarray(mass, dtype=np.float64), rho.shape)
    liquid = liquid_mask(rho, rho_threshold)
    out: dict[str, float] = {}
    for name, sel in (("l", liquid), ("v", ~liquid)):
        n = int(np.count_nonzero(sel))
        out[f"rho_{name}"] = float(np.median(rho[sel])) if n else float("nan")
        out[f"T_{name}"] = float(np.mean(T[sel])) if n else float("nan")
        out[f"N_{name}"] = n
        out[f"M_{name}"] = float(np.sum(m[sel]))
    return out


def density_histogram(rho: np.ndarray, bins: np.ndarray | None = None) -> np.ndarray:
    """Counts of particle densities on fixed bin edges (Fig. 8).

    ``bins`` are the edges (default: 50 equal bins on [0, 1/b] = [0, 2]). Bins are
    half-open [e_k, e_k+1) except the last, which includes its right edge (numpy's
    convention); densities outside [e_0, e_last] are not counted. Returns int64 counts.
    """
    edges = HIST_EDGES_DEFAULT if bins is None else np.asarray(bins, dtype=np.float64)
    counts, _ = np.histogram(np.asarray(rho), bins=edges)
    return counts.astype(np.int64)


def diagnostics(
    pos: np.ndarray,
    vel: np.ndarray,
    rho: np.ndarray,
    u: np.ndarray,
    T: np.ndarray,
    mass: np.ndarray | float,
    box: np.ndarray | tuple[float, ...],
    rho_threshold: float = RHO_C_DEFAULT,
    hist_edges: np.ndarray | None = None,
    workers: int = -1,
) -> dict[str, float | np.ndarray]:
    """All per-output diagnostics of a run file in one call.

    Keys (reduced units):

    - ``xi_l``, ``xi_v``: domain lengths (eq. 17), NaN if a phase is empty;
    - ``mu_l``: liquid mass fraction (eq. 18);
    - ``rho_l``, ``rho_v``, ``T_l``, ``T_v``, ``N_l``, ``N_v``: phase tracks (median density,
      mean temperature, counts), see :func:`phase_tracks`;
    - ``T_mean``: arithmetic mean of the particle temperatures (the thermostat's T-bar,
      eq. 14);
    - ``rho_min``, ``rho_max``: density extremes (rho -> 1/b is the vdW singularity);
    - ``E_kin`` = sum m v^2 / 2, ``E_int`` = sum m u, ``E_tot`` = E_kin + E_int;
    - ``momentum``: the 3-vector sum m v;
    - ``density_histogram``: int64 counts on ``hist_edges`` (default 50 bins on [0, 2]).
    """
    pos = np.asarray(pos, dtype=np.float64)
    vel = np.asarray(vel, dtype=np.float64)
    rho = np.asarray(rho, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)
    T = np.asarray(T, dtype=np.float64)
    m = np.broadcast_to(np.asarray(mass, dtype=np.float64), rho.shape)

    xi_l, xi_v = _domain_lengths(pos, rho, box, rho_threshold, workers, "both")
    tracks = phase_tracks(rho, T, m, rho_threshold)
    m_tot = float(np.sum(m))
    e_kin = 0.5 * float(np.dot(m, np.einsum("ij,ij->i", vel, vel)))
    e_int = float(np.dot(m, u))
    return {
        "xi_l": xi_l,
        "xi_v": xi_v,
        "mu_l": tracks["M_l"] / m_tot if m_tot else float("nan"),
        "rho_l": tracks["rho_l"],
        "rho_v": tracks["rho_v"],
        "T_l": tracks["T_l"],
        "T_v": tracks["T_v"],
        "T_mean": float(np.mean(T)),
        "N_l": tracks["N_l"],
        "N_v": tracks["N_v"],
        "rho_min": float(np.min(rho)),
        "rho_max": float(np.max(rho)),
        "E_kin": e_kin,
        "E_int": e_int,
        "E_tot": e_kin + e_int,
        "momentum": m @ vel,
        "density_histogram": density_histogram(rho, hist_edges),
    }


def wendland_c4(r: np.ndarray, h: np.ndarray | float) -> np.ndarray:
    """Wendland C4 kernel in 3D (eq. 4), h the support radius.

    W(r, h) = 495 / (32 pi h^3) (1 - q)^6 (1 + 6 q + 35 q^2 / 3) for q = r/h < 1, else 0.
    """
    r = np.asarray(r, dtype=np.float64)
    h = np.asarray(h, dtype=np.float64)
    q = r / h
    one_m_q = np.clip(1.0 - q, 0.0, None)
    return 495.0 / (32.0 * np.pi * h**3) * one_m_q**6 * (1.0 + 6.0 * q + (35.0 / 3.0) * q * q)


class DensitySlice(NamedTuple):
    """A density map: pixel centres ``x`` (nx,), ``y`` (ny,) and ``rho`` (ny, nx)."""

    x: np.ndarray
    y: np.ndarray
    rho: np.ndarray


def density_slice(
    pos: np.ndarray,
    rho: np.ndarray | None,
    h: np.ndarray | float,
    mass: np.ndarray | float,
    box: np.ndarray | tuple[float, ...],
    z0: float,
    thickness: float = 0.02,
    y_range: tuple[float, float] = (0.0, 0.5),
    resolution: int = 256,
    n_z: int = 3,
    max_pairs: int = 2_000_000,
) -> DensitySlice:
    """Kernel-interpolated density averaged over a slab in z (Fig. 1).

    rho(x) = sum_j m_j W(|x - x_j|, h_j) (eq. 5 evaluated at grid points, Wendland C4
    kernel of eq. 4, h_j the support radius), periodic images included, on a grid of
    square pixels: ``resolution`` pixels across the box in x, y within the absolute
    coordinates ``y_range`` (default (0, 0.5): half of a unit box). The map is the mean
    over ``n_z`` equally spaced z levels (midpoints of equal sub-slabs) across
    [z0 - thickness/2, z0 + thickness/2]. ``rho`` (the particles' own densities) is not
    needed by the interpolant and is accepted for interface symmetry only.
    ``max_pairs`` bounds the memory of one neighbour search (about 24 bytes per pair).

    Why not an SPH renderer: sarracen 1.4.1's cross-section (``interpolate_3d_cross``
    with ``normalize=False`` and a Wendland C4 kernel class) gives these values to
    round-off (relative 1e-15) more than h_max from the box faces, but it has no periodic
    images, so within h_max of a face it is up to 92 % low; it ships no Wendland C4 and
    adds numba, seaborn and scikit-learn.
    """
    del rho  # the interpolant uses masses and smoothing lengths only
    box = np.asarray(box, dtype=np.float64)
    p = wrap_positions(pos, box)
    n = len(p)
    h = np.broadcast_to(np.asarray(h, dtype=np.float64), (n,))
    m = np.broadcast_to(np.asarray(mass, dtype=np.float64), (n,))

    lx, lz = box[0], box[2]
    y0, y1 = float(y_range[0]), float(y_range[1])
    dx = lx / resolution
    ny = max(1, round((y1 - y0) / dx))
    dy = (y1 - y0) / ny
    xs = (np.arange(resolution) + 0.5) * dx
    ys = y0 + (np.arange(ny) + 0.5) * dy
    zs = z0 + thickness * ((np.arange(n_z) + 0.5) / n_z - 0.5)

    # Grid points, ordered (z, y, x); wrapped into the box for the periodic tree.
    gz, gy, gx = np.meshgrid(zs, ys, xs, indexing="ij")
    grid = wrap_positions(np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()]), box)
    grid_tree = cKDTree(grid, boxsize=box)

    # Keep particles whose support reaches the slab (periodic distance in z).
    dz = np.abs(p[:, 2] - z0)
    dz = np.minimum(dz, lz - dz)
    keep = np.flatnonzero(dz < 0.5 * thickness + h)
    keep = keep[np.argsort(h[keep])]

    acc = np.zeros(len(grid))
    grid_density = 1.0 / (dx * dy)  # grid points per unit area and z level
    start = 0
    while start < len(keep):
        # A block of particles with similar h (sorted), sized to bound the pair count.
        h_lo = h[keep[start]]
        stop = int(np.searchsorted(h[keep], 1.25 * h_lo, side="right"))
        stop = max(stop, start + 1)
        h_hi = h[keep[stop - 1]]
        pairs_per_particle = np.pi * h_hi**2 * grid_density * n_z + 1.0
        stop = min(stop, start + max(1, int(max_pairs / pairs_per_particle)))
        idx = keep[start:stop]
        h_hi = h[idx[-1]]
        tree = cKDTree(p[idx], boxsize=box)
        res = grid_tree.sparse_distance_matrix(tree, h_hi, output_type="ndarray")
        if len(res):
            jj = idx[res["j"]]
            w = m[jj] * wendland_c4(res["v"], h[jj])
            acc += np.bincount(res["i"], weights=w, minlength=len(grid))
        start = stop

    rho_map = acc.reshape(n_z, ny, resolution).mean(axis=0)
    return DensitySlice(x=xs, y=ys, rho=rho_map)
