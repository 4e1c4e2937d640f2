"""Glass initial conditions (paper sec. II D).

Random positions in the periodic box are first pushed apart by a short-range repulsive
body force until they are evenly spread, then relaxed with the SPH equations themselves
at the supercritical temperature T = 1.5 (where the fluid is stable), removing the
kinetic energy every few steps so that the particles settle into a glass whose density
is as uniform as SPH can measure it. The density scatter sigma_rho is the quality
figure (paper: 3.5e-4 at N = 1e5).

The same seed, N, N_ngb and thread count give the same file, to the bit.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from spinodal import _engine
from spinodal.ic.conditions import InitialConditions


@dataclass
class GlassResult:
    """A relaxed glass and the history of its relaxation."""

    ic: InitialConditions
    sigma_rho: float
    history: dict[str, list[float]] = field(default_factory=dict)
    wall_time_s: float = 0.0


def repulsive_relaxation(
    pos: np.ndarray, box: np.ndarray, iterations: int = 60, reach: float = 2.0
) -> tuple[np.ndarray, list[float]]:
    """Spread points by a soft repulsion F = (1 - r/r_c)^2 between pairs closer than r_c.

    r_c is ``reach`` mean interparticle spacings. Each iteration moves every point along
    its net force, the step capped at a tenth of the spacing (overdamped motion, so no
    velocities are needed). Returns the positions and the mean step of every iteration.
    """
    n = pos.shape[0]
    spacing = (np.prod(box) / n) ** (1.0 / 3.0)
    r_c = reach * spacing
    history: list[float] = []
    pos = pos.copy()
    for _ in range(iterations):
        tree = cKDTree(pos, boxsize=box)
        pairs = tree.query_pairs(r_c, output_type="ndarray")
        d = pos[pairs[:, 0]] - pos[pairs[:, 1]]
        d -= box * np.round(d / box)
        r = np.linalg.norm(d, axis=1)
        r = np.maximum(r, 1e-12 * spacing)
        magnitude = (1.0 - r / r_c) ** 2
        f = d * (magnitude / r)[:, None]
        force = np.empty_like(pos)
        for d in range(3):
            force[:, d] = np.bincount(pairs[:, 0], f[:, d], n) - np.bincount(
                pairs[:, 1], f[:, d], n
            )
        norm = np.linalg.norm(force, axis=1)
        scale = 0.1 * spacing / max(norm.max(), 1e-300)
        step = force * scale
        pos = np.mod(pos + step, box)
        pos[pos >= box] = 0.0
        history.append(float(np.linalg.norm(step, axis=1).mean() / spacing))
    return pos, history


def _check_arguments(
    n: int,
    seed: int,
    n_ngb: int,
    rho0: float,
    temperature: float,
    box_length: float,
    b: float,
    threads: int,
) -> None:
    """Refuse arguments no glass can be made from (ValueError naming the argument)."""
    if n < 1:
        raise ValueError(f"n: must be >= 1 (got {n})")
    # 21: a particle's own kernel holds 20.6 of its masses (kernel.hpp, kMinNeighbours).
    if n_ngb < 21 or n_ngb >= n:
        raise ValueError(f"n_ngb: must be in [21, n) (got {n_ngb} for n = {n})")
    if not rho0 > 0 or (b > 0 and rho0 >= 1.0 / b):
        raise ValueError(f"rho0: must be in (0, 1/b = {1.0 / b if b > 0 else np.inf}) (got {rho0})")
    if not (np.isfinite(temperature) and temperature > 0):
        raise ValueError(f"temperature: must be finite and > 0 (got {temperature})")
    if not (np.isfinite(box_length) and box_length > 0):
        raise ValueError(f"box_length: must be finite and > 0 (got {box_length})")
    if seed < 0:
        raise ValueError(f"seed: must be >= 0 (got {seed})")
    if threads < 0:
        raise ValueError(f"threads: must be >= 0 (0: all cores) (got {threads})")


def make_glass(
    n: int,
    seed: int,
    n_ngb: int = 250,
    rho0: float = 0.5,
    temperature: float = 1.5,
    box_length: float = 1.0,
    sph_rounds: int = 60,
    steps_per_round: int = 10,
    a: float = 2.0,
    b: float = 0.5,
    k_b: float = 1.0,
    threads: int = 0,
    progress: bool = False,
) -> GlassResult:
    """A glass of ``n`` equal-mass particles at density ``rho0`` in a periodic cube."""
    _check_arguments(n, seed, n_ngb, rho0, temperature, box_length, b, threads)
    start = time.perf_counter()
    rng = np.random.default_rng(seed)
    box = np.full(3, float(box_length))
    mass = np.full(n, rho0 * np.prod(box) / n)
    pos_random = rng.random((n, 3)) * box
    pos, repulsion_history = repulsive_relaxation(pos_random, box)

    params = _engine.Params()
    params.a, params.b, params.k_b = a, b, k_b
    params.n_ngb = n_ngb
    params.thermostat = _engine.ThermostatKind.scaling  # hold T while the glass settles
    params.T0 = temperature
    params.conduction = False  # the temperature is uniform; conduction has nothing to do
    params.dt_max = 1.0  # Courant-limited
    params.threads = threads
    u = np.full(n, k_b * temperature - a * rho0)
    # The scatter of the random start, for the record (the quality gained by relaxing);
    # measured with an ideal gas, since clumps of a random set can exceed 1/b.
    ideal = _engine.Params()
    ideal.a, ideal.b, ideal.n_ngb, ideal.threads = 0.0, 0.0, n_ngb, threads
    start_sim = _engine.Simulation(pos_random, np.zeros((n, 3)), mass, np.ones(n), box, ideal)
    sigma_random = float(np.std(start_sim.rho))
    sim = _engine.Simulation(pos, np.zeros((n, 3)), mass, u, box, params)
    sim.set_temperature(temperature)
    sigma_history = [float(np.std(sim.rho))]
    zero = np.zeros((n, 3))
    for k in range(sph_rounds):
        sim.advance(steps_per_round)
        sim.set_velocity(zero)  # remove the kinetic energy: relax, do not oscillate
        sim.set_temperature(temperature)
        sigma_history.append(float(np.std(sim.rho)))
        if progress:
            print(f"glass round {k + 1}/{sph_rounds}: sigma_rho = {sigma_history[-1]:.3e}")
        # Settled: the scatter improved by less than 1 % over the last five rounds.
        if k >= 10 and sigma_history[-1] > 0.99 * sigma_history[-6]:
            break
    order = np.argsort(np.asarray(sim.ids))
    pos_final = np.asarray(sim.pos)[order].copy()
    rho = np.asarray(sim.rho)[order].copy()
    sigma_rho = float(np.std(rho))
    wall = time.perf_counter() - start
    attrs = {
        "title": "SPH glass (Puetz & Nielaba 2016, sec. II D)",
        "n_particles": n,
        "seed": seed,
        "n_ngb": n_ngb,
        "rho0": rho0,
        "temperature": temperature,
        "sigma_rho": sigma_rho,
        "sigma_rho_relative": sigma_rho / rho0,
        "sigma_rho_random_start": sigma_random,
        "repulsion_iterations": len(repulsion_history),
        "repulsion_mean_step_history": repulsion_history,
        "sph_rounds": len(sigma_history) - 1,
        "sph_steps_per_round": steps_per_round,
        "sigma_rho_history": sigma_history,
        "wall_time_s": wall,
        "threads": threads,
    }
    ic = InitialConditions(
        pos=pos_final,
        vel=np.zeros((n, 3)),
        mass=mass,
        u=k_b * temperature - a * rho,
        box=box,
        attrs=attrs,
    )
    history = {
        "repulsion_mean_step": repulsion_history,
        "sigma_rho": sigma_history,
        "sigma_rho_random_start": [sigma_random],
    }
    return GlassResult(ic=ic, sigma_rho=sigma_rho, history=history, wall_time_s=wall)
