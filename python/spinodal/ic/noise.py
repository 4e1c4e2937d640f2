"""The initial noise of a run: what seeds the spinodal instability.

Without a gradient term nothing cuts the instability off at short wavelengths, so the
onset time depends on the amplitude (and spectrum) of the density noise at t = 0, not
only on the resolution (docs/model.md). The paper gives only its glass's scatter,
σ_ρ = 3.5 × 10⁻⁴ at N = 10⁵, N_ngb = 250; our glass recipe reaches 2.1 × 10⁻⁴ there.
The ``noise`` section of a run configuration sets the amplitude in one of two ways:

- ``noise.jitter``: every particle moves by a Gaussian displacement of standard
  deviation ``jitter`` mean spacings (V/N)^(1/3) per component;
- ``noise.sigma_rho``: the jitter is chosen so that the SPH density scatter (at the
  run's N_ngb) becomes the given σ_ρ. Independent noise adds in quadrature,
  σ² = σ_glass² + (k ε)², so one trial jitter measures k and a second step corrects
  the small nonlinearity.

``noise.velocities: zero`` removes any velocities the file carries (our glasses have
none). The jitter is applied once, at the start of a run (a resumed run continues from
its checkpoint), and recorded in the run file (``initial_sigma_rho``, ``noise_jitter``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from spinodal import _engine
from spinodal.config.model import ConfigError, RunConfig
from spinodal.ic.conditions import InitialConditions


@dataclass(frozen=True)
class NoiseRecord:
    """What :func:`apply_noise` did: the jitter (mean spacings) and σ_ρ before and after."""

    jitter: float
    sigma_rho_before: float
    sigma_rho: float


def mean_spacing(ic: InitialConditions) -> float:
    """(V/N)^(1/3), the mean interparticle spacing."""
    return float(np.prod(ic.box) / len(ic.mass)) ** (1.0 / 3.0)


def density_scatter(ic: InitialConditions, n_ngb: int, threads: int = 0) -> float:
    """Standard deviation of the SPH density at the particles (the run's N_ngb).

    Measured with an ideal gas (a = b = 0), since only the positions matter and a
    clump in a strongly jittered set may exceed the van der Waals limit 1/b.
    """
    p = _engine.Params()
    p.a, p.b, p.n_ngb, p.threads = 0.0, 0.0, n_ngb, threads
    p.momentum = False  # one density pass, no forces to speak of
    p.conduction = False
    n = len(ic.mass)
    sim = _engine.Simulation(ic.pos, np.zeros((n, 3)), ic.mass, np.ones(n), ic.box, p)
    return float(np.std(np.asarray(sim.rho)))


def jitter_positions(ic: InitialConditions, jitter: float, seed: int) -> InitialConditions:
    """``ic`` with every position displaced by N(0, (jitter × spacing)²) per component."""
    rng = np.random.default_rng(seed)
    step = jitter * mean_spacing(ic)
    pos = np.mod(ic.pos + step * rng.standard_normal(ic.pos.shape), ic.box)
    return replace(ic, pos=pos)


def apply_noise(
    ic: InitialConditions, config: RunConfig
) -> tuple[InitialConditions, NoiseRecord | None]:
    """The initial conditions a run starts from, after ``config.noise``; None if untouched."""
    noise = config.noise
    if noise.velocities == "zero":
        ic = replace(ic, vel=np.zeros_like(ic.vel))
    if noise.sigma_rho is None and noise.jitter == 0.0:
        return ic, None
    n_ngb, threads = config.sph.n_ngb, config.threads
    before = density_scatter(ic, n_ngb, threads)
    if noise.sigma_rho is None:
        out = jitter_positions(ic, noise.jitter, noise.seed)
        return out, NoiseRecord(noise.jitter, before, density_scatter(out, n_ngb, threads))
    target = noise.sigma_rho
    if target <= before:
        raise ConfigError(
            f"noise.sigma_rho: the initial conditions already scatter by σ_ρ = {before:.4g} "
            f"at n_ngb = {n_ngb}; jitter can only raise it (got {target:g})"
        )
    # Quadrature: sigma(eps)^2 = before^2 + (k eps)^2. One trial measures k; a second,
    # at the corrected jitter, takes out the small nonlinearity (secant in sigma^2).
    eps = 0.01
    sigma = density_scatter(jitter_positions(ic, eps, noise.seed), n_ngb, threads)
    for _ in range(2):
        k = math.sqrt(max(sigma**2 - before**2, 1e-300)) / eps
        eps = math.sqrt(target**2 - before**2) / k
        out = jitter_positions(ic, eps, noise.seed)
        sigma = density_scatter(out, n_ngb, threads)
    return out, NoiseRecord(eps, before, sigma)
