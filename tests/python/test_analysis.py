"""Tests of spinodal.analysis.diagnostics against brute force and planted geometries."""

from __future__ import annotations

import numpy as np
import pytest

from spinodal.analysis import diagnostics as A


def lattice(n: tuple[int, int, int], box: tuple[float, float, float]) -> np.ndarray:
    """Cubic-cell lattice with n[k] points along axis k, cell centres."""
    axes = [(np.arange(nk) + 0.5) * lk / nk for nk, lk in zip(n, box, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def brute_force_lengths(
    pos: np.ndarray, liquid: np.ndarray, box: np.ndarray
) -> tuple[float, float]:
    """O(N^2) eq. (17) with the minimum-image convention."""
    d = pos[:, None, :] - pos[None, :, :]
    d -= box * np.round(d / box)
    r = np.sqrt(np.sum(d * d, axis=-1))
    xi_l = np.mean(np.min(r[np.ix_(liquid, ~liquid)], axis=1))
    xi_v = np.mean(np.min(r[np.ix_(~liquid, liquid)], axis=1))
    return float(xi_l), float(xi_v)


# ----------------------------------------------------------------- domain lengths


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_domain_lengths_match_brute_force_in_noncubic_box(seed: int) -> None:
    rng = np.random.default_rng(seed)
    box = np.array([1.0, 0.7, 1.6])
    n = 400
    # Some positions outside the box: the functions must wrap them.
    pos = rng.uniform(-0.5, 1.5, size=(n, 3)) * box
    rho = rng.uniform(0.0, 2.0, size=n)
    liquid = rho > A.RHO_C_DEFAULT
    ref_l, ref_v = brute_force_lengths(pos, liquid, box)
    assert A.liquid_domain_length(pos, rho, box) == pytest.approx(ref_l, rel=1e-12)
    assert A.vapour_domain_length(pos, rho, box) == pytest.approx(ref_v, rel=1e-12)


def test_domain_lengths_custom_threshold() -> None:
    rng = np.random.default_rng(5)
    box = np.array([0.5, 1.0, 0.8])
    pos = rng.random((300, 3)) * box
    rho = rng.random(300)
    ref_l, ref_v = brute_force_lengths(pos, rho > 0.3, box)
    assert A.liquid_domain_length(pos, rho, box, 0.3) == pytest.approx(ref_l)
    assert A.vapour_domain_length(pos, rho, box, 0.3) == pytest.approx(ref_v)


def test_slab_planted_geometry() -> None:
    """Liquid slab |x - 0.5| < w in vapour: xi is half the half-width of each phase."""
    box = (1.0, 0.5, 0.25)
    n = 40
    a = 1.0 / n
    pos = lattice((n, n // 2, n // 4), box)
    w = 0.2
    rho = np.where(np.abs(pos[:, 0] - 0.5) < w, 1.2, 0.2)
    xi_l = A.liquid_domain_length(pos, rho, box)
    xi_v = A.vapour_domain_length(pos, rho, box)
    # Continuum: distance to the nearer interface is uniform on [0, half-width].
    assert abs(xi_l - w / 2) < a
    assert abs(xi_v - (0.5 - w) / 2) < a
    # Lattice: K planes per side of a phase are 1..K spacings from the other phase.
    k_l = 8  # liquid planes x = (i + 1/2)/40 for i = 12..19 on one side
    k_v = 12
    assert xi_l == pytest.approx(a * (k_l + 1) / 2, rel=1e-12)
    assert xi_v == pytest.approx(a * (k_v + 1) / 2, rel=1e-12)


def test_spherical_droplet_is_quarter_radius() -> None:
    """A uniform ball of radius R: mean distance to its surface is R/4 (sec. II C)."""
    n = 40
    a = 1.0 / n
    pos = lattice((n, n, n), (1.0, 1.0, 1.0))
    radius = 0.3
    rho = np.where(np.linalg.norm(pos - 0.5, axis=1) < radius, 1.5, 0.3)
    assert abs(A.liquid_domain_length(pos, rho, (1, 1, 1)) - radius / 4) < a


def test_domain_length_is_periodic() -> None:
    box = (1.0, 2.0, 3.0)
    pos = np.array(
        [
            [0.01, 1.0, 1.5],  # liquid near x = 0
            [0.98, 1.0, 1.5],  # vapour near x = L: 0.03 away through the boundary
            [0.50, 1.0, 1.5],  # vapour in the middle: 0.49 away
        ]
    )
    rho = np.array([1.5, 0.1, 0.1])
    assert A.liquid_domain_length(pos, rho, box) == pytest.approx(0.03)
    # Vapour: 0.03 and 0.49 from the single liquid particle.
    assert A.vapour_domain_length(pos, rho, box) == pytest.approx((0.03 + 0.49) / 2)
    # The same along z, the longest axis, across the z = 0 / z = Lz boundary.
    pos_z = pos[:, [1, 2, 0]].copy()
    pos_z[:, 2] = [0.05, 2.97, 1.5]
    assert A.liquid_domain_length(pos_z, rho, box) == pytest.approx(0.08)


def test_positions_exactly_at_box_edge_and_negative() -> None:
    box = np.array([1.0, 1.0, 0.5])
    pos = np.array(
        [
            [1.0, 0.5, 0.5],  # exactly at Lx and Lz: same as (0, 0.5, 0)
            [-1e-17, 0.5, 0.0],  # mod rounds to exactly L
            [0.1, 0.5, -0.5],  # one box below: (0.1, 0.5, 0)
        ]
    )
    wrapped = A.wrap_positions(pos, box)
    assert np.all(wrapped >= 0.0) and np.all(wrapped < box)
    rho = np.array([1.5, 0.1, 0.1])
    assert A.liquid_domain_length(pos, rho, box) == pytest.approx(1e-17, abs=1e-15)
    assert A.vapour_domain_length(pos, rho, box) == pytest.approx(0.05)


def test_empty_phase_gives_nan() -> None:
    pos = np.random.default_rng(0).random((50, 3))
    all_vapour = np.full(50, 0.5)
    all_liquid = np.full(50, 1.0)
    for rho in (all_vapour, all_liquid):
        assert np.isnan(A.liquid_domain_length(pos, rho, (1, 1, 1)))
        assert np.isnan(A.vapour_domain_length(pos, rho, (1, 1, 1)))


def test_threshold_is_strict_for_liquid() -> None:
    rho = np.array([A.RHO_C_DEFAULT, np.nextafter(A.RHO_C_DEFAULT, 1.0)])
    assert A.liquid_mask(rho).tolist() == [False, True]
    assert A.RHO_C_DEFAULT == pytest.approx(1.0 / (3 * 0.5))


# ------------------------------------------------------ mass fraction and tracks


def test_liquid_mass_fraction_hand_values() -> None:
    rho = np.array([0.1, 0.9, 1.2, 0.5, 0.7])
    mass = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    # Liquid: rho = 0.9, 1.2, 0.7 -> masses 2 + 3 + 5 = 10 of 15.
    assert A.liquid_mass_fraction(mass, rho) == pytest.approx(10.0 / 15.0)
    assert A.liquid_mass_fraction(0.25, rho) == pytest.approx(3.0 / 5.0)
    assert A.liquid_mass_fraction(mass, rho, rho_threshold=1.0) == pytest.approx(0.2)
    assert A.liquid_mass_fraction(mass, np.zeros(5)) == 0.0


def test_phase_tracks_hand_values() -> None:
    rho = np.array([0.1, 0.9, 1.2, 0.5, 0.7, 1.5, 0.2])
    T = np.array([0.5, 1.0, 2.0, 0.7, 3.0, 0.0, 0.9])
    mass = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 2.0])
    tr = A.phase_tracks(rho, T, mass)
    # Liquid: rho 0.9, 1.2, 0.7, 1.5 (median of even count = mean of middle two).
    assert tr["rho_l"] == pytest.approx((0.9 + 1.2) / 2)
    assert tr["T_l"] == pytest.approx((1.0 + 2.0 + 3.0 + 0.0) / 4)
    assert tr["N_l"] == 4
    assert tr["M_l"] == pytest.approx(4.0)
    # Vapour: rho 0.1, 0.5, 0.2; temperature is the unweighted mean.
    assert tr["rho_v"] == pytest.approx(0.2)
    assert tr["T_v"] == pytest.approx((0.5 + 0.7 + 0.9) / 3)
    assert tr["N_v"] == 3
    assert tr["M_v"] == pytest.approx(4.0)


def test_phase_tracks_empty_phase() -> None:
    tr = A.phase_tracks(np.full(4, 0.5), np.ones(4), 0.1)
    assert np.isnan(tr["rho_l"]) and np.isnan(tr["T_l"]) and tr["N_l"] == 0
    assert tr["rho_v"] == 0.5 and tr["T_v"] == 1.0 and tr["N_v"] == 4


# ------------------------------------------------------------------- histogram


def test_density_histogram_default_edges() -> None:
    rng = np.random.default_rng(3)
    rho = rng.uniform(0.0, 2.0, 10_000)
    counts = A.density_histogram(rho)
    assert counts.dtype == np.int64
    assert counts.shape == (50,)
    assert counts.sum() == len(rho)
    edges = A.HIST_EDGES_DEFAULT
    assert edges[0] == 0.0 and edges[-1] == 2.0 and len(edges) == 51
    for k in (0, 17, 49):
        expected = np.count_nonzero((rho >= edges[k]) & (rho < edges[k + 1]))
        assert counts[k] == expected


def test_density_histogram_respects_edges() -> None:
    edges = np.array([0.0, 0.5, 1.0, 2.0])
    rho = np.array([0.0, 0.49, 0.5, 0.99, 1.0, 1.7, 2.0, 2.1, -0.1])
    counts = A.density_histogram(rho, edges)
    # [0, .5): 0, .49 | [.5, 1): .5, .99 | [1, 2]: 1, 1.7, 2 ; 2.1 and -0.1 dropped.
    assert counts.tolist() == [2, 2, 3]


# ----------------------------------------------------------------- diagnostics


def test_diagnostics_against_direct_formulas() -> None:
    rng = np.random.default_rng(7)
    n = 500
    box = np.array([1.0, 0.6, 0.9])
    pos = rng.random((n, 3)) * box
    vel = rng.normal(size=(n, 3))
    rho = rng.uniform(0.05, 1.9, n)
    T = rng.uniform(0.5, 1.5, n)
    u = T - 2.0 * rho  # eq. (13) with k_b = 1, a = 2
    mass = rng.uniform(0.5, 1.5, n) / n

    d = A.diagnostics(pos, vel, rho, u, T, mass, box)

    e_kin = sum(0.5 * mass[i] * vel[i] @ vel[i] for i in range(n))
    e_int = sum(mass[i] * u[i] for i in range(n))
    assert d["E_kin"] == pytest.approx(e_kin, rel=1e-12)
    assert d["E_int"] == pytest.approx(e_int, rel=1e-12)
    assert d["E_tot"] == pytest.approx(e_kin + e_int, rel=1e-12)
    np.testing.assert_allclose(d["momentum"], (mass[:, None] * vel).sum(axis=0))
    assert d["momentum"].shape == (3,)
    assert d["T_mean"] == pytest.approx(T.mean())

    liquid = rho > A.RHO_C_DEFAULT
    ref_l, ref_v = brute_force_lengths(pos, liquid, box)
    assert d["xi_l"] == pytest.approx(ref_l)
    assert d["xi_v"] == pytest.approx(ref_v)
    assert d["mu_l"] == pytest.approx(mass[liquid].sum() / mass.sum())
    assert d["rho_l"] == pytest.approx(np.median(rho[liquid]))
    assert d["rho_v"] == pytest.approx(np.median(rho[~liquid]))
    assert d["T_l"] == pytest.approx(T[liquid].mean())
    assert d["T_v"] == pytest.approx(T[~liquid].mean())
    assert d["N_l"] + d["N_v"] == n and d["N_l"] == liquid.sum()
    assert d["rho_min"] == rho.min() and d["rho_max"] == rho.max()
    assert d["density_histogram"].sum() == n
    np.testing.assert_array_equal(d["density_histogram"], A.density_histogram(rho))


def test_diagnostics_scalar_mass_and_custom_edges() -> None:
    rng = np.random.default_rng(8)
    n = 200
    pos = rng.random((n, 3))
    vel = rng.normal(size=(n, 3))
    rho = rng.uniform(0.0, 1.0, n)
    u = rng.random(n)
    edges = np.linspace(0.0, 1.0, 11)
    d = A.diagnostics(pos, vel, rho, u, u, 0.01, (1, 1, 1), 0.4, edges)
    assert d["E_kin"] == pytest.approx(0.005 * np.sum(vel**2))
    assert d["mu_l"] == pytest.approx(np.mean(rho > 0.4))
    assert d["density_histogram"].shape == (10,)


# --------------------------------------------------------------- density slice


def test_wendland_c4_normalised_and_compact() -> None:
    h = 0.7
    r = np.linspace(0.0, h, 200_001)
    integrand = 4.0 * np.pi * r**2 * A.wendland_c4(r, h)
    assert np.trapezoid(integrand, r) == pytest.approx(1.0, rel=1e-8)
    assert A.wendland_c4(np.array([h, 1.5 * h]), h).tolist() == [0.0, 0.0]
    assert A.wendland_c4(0.0, 1.0) == pytest.approx(495.0 / (32.0 * np.pi))


def test_density_slice_uniform_lattice() -> None:
    n = 32
    rho0 = 0.5
    pos = lattice((n, n, n), (1.0, 1.0, 1.0))
    mass = rho0 / len(pos)
    for z0 in (0.5, 0.005):  # the second slab straddles z = 0
        s = A.density_slice(pos, None, 3.0 / n, mass, (1, 1, 1), z0, resolution=64)
        assert s.rho.shape == (32, 64)
        assert s.x.shape == (64,) and s.y.shape == (32,)
        assert s.y.min() > 0.0 and s.y.max() < 0.5
        np.testing.assert_allclose(s.rho, rho0, rtol=0.01)


def test_density_slice_matches_brute_force() -> None:
    rng = np.random.default_rng(11)
    box = np.array([1.0, 0.8, 0.6])
    n = 300
    pos = rng.random((n, 3)) * box
    h = rng.uniform(0.1, 0.28, n)  # below L/2: only the nearest image contributes
    mass = rng.uniform(0.5, 1.5, n) / n
    z0, thickness, n_z = 0.58, 0.04, 4
    s = A.density_slice(pos, None, h, mass, box, z0, thickness, (0.1, 0.6), resolution=12, n_z=n_z)
    zs = z0 + thickness * ((np.arange(n_z) + 0.5) / n_z - 0.5)
    ref = np.zeros((len(s.y), len(s.x)))
    for iy, y in enumerate(s.y):
        for ix, x in enumerate(s.x):
            for z in zs:
                d = pos - np.array([x, y, z])
                d -= box * np.round(d / box)
                r = np.sqrt(np.sum(d * d, axis=1))
                ref[iy, ix] += np.sum(mass * A.wendland_c4(r, h)) / n_z
    np.testing.assert_allclose(s.rho, ref, rtol=1e-10, atol=1e-12)


def test_density_slice_orientation() -> None:
    """rho[iy, ix]: a heavy region at small x and y shows up in that corner only."""
    n = 24
    pos = lattice((n, n, n), (1.0, 1.0, 1.0))
    mass = np.full(len(pos), 1.0 / len(pos))
    heavy = (pos[:, 0] < 0.3) & (pos[:, 1] > 0.1) & (pos[:, 1] < 0.3)
    mass[heavy] *= 3.0
    s = A.density_slice(pos, None, 3.0 / n, mass, (1, 1, 1), 0.5, resolution=50)
    ix = np.searchsorted(s.x, [0.15, 0.7])
    iy = np.searchsorted(s.y, [0.2, 0.45])
    assert s.rho[iy[0], ix[0]] == pytest.approx(3.0, rel=0.02)
    assert s.rho[iy[1], ix[0]] == pytest.approx(1.0, rel=0.02)
    assert s.rho[iy[0], ix[1]] == pytest.approx(1.0, rel=0.02)
