"""``spinodal bench``: the engine's cost per particle-step, as one JSON line.

It runs the real engine on a relaxed glass right after the quench to T0 = 0.8 (the
study's first steps, the most expensive ones per step since nothing has separated yet),
with every physics module on unless told otherwise, and reports the wall time split
between neighbour search, density (with the h solve and equation of state), forces and
the rest, the peak memory per particle and the build's flags.

Glasses are cached in ``results/bench/glasses/`` so that repeated benchmarks measure the
engine, not the glass maker.
"""

from __future__ import annotations

import resource
import time
from pathlib import Path
from typing import Any

import numpy as np

from spinodal import _engine
from spinodal.io import InitialConditions, read_initial_conditions, write_initial_conditions

GLASS_CACHE = Path("results/bench/glasses")

PHYSICS_CHOICES = {
    "all": {},
    "no-conduction": {"conduction": False},
    "no-viscosity": {"viscosity": False},
    "no-thermostat": {"thermostat": "none"},
    "hydro-only": {"conduction": False, "viscosity": False, "thermostat": "none"},
    # The viscosity before issue 9 (the default study's): no Balsara pass in the density.
    "repulsive-viscosity": {"sound_speed": "repulsive", "balsara": False},
}


def _peak_rss_bytes() -> int:
    """Peak resident memory of this process (VmHWM), in bytes."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def bench_glass(n: int, n_ngb: int, seed: int, threads: int) -> InitialConditions:
    """A relaxed glass for the benchmark (made once, then read from the cache)."""
    from spinodal.glass import make_glass

    path = GLASS_CACHE / f"glass_N{n}_ngb{n_ngb}_seed{seed}.nc"
    if path.exists():
        return read_initial_conditions(path)
    ic = make_glass(n, seed, n_ngb=n_ngb, threads=threads, sph_rounds=15).ic
    path.parent.mkdir(parents=True, exist_ok=True)
    write_initial_conditions(path, ic)
    return ic


def lattice_ic(n: int, seed: int = 1, rho0: float = 0.5, jitter: float = 0.05) -> InitialConditions:
    """A jittered cubic lattice of about n particles (n is rounded to a cube), at rest.

    For benchmarks at sizes where relaxing a glass costs more than the measurement; the
    cost per particle-step depends on the neighbour number, not on the glass quality.
    """
    side = max(2, round(n ** (1.0 / 3.0)))
    g = (np.arange(side) + 0.5) / side
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    pos = np.mod(pos + rng.normal(0.0, jitter / side, pos.shape), 1.0)
    count = pos.shape[0]
    mass = np.full(count, rho0 / count)
    u = np.full(count, 1.5 - 2.0 * rho0)
    return InitialConditions(
        pos=pos, vel=np.zeros((count, 3)), mass=mass, u=u, box=np.ones(3), attrs={}
    )


def tiled_glass(n: int, n_ngb: int, seed: int, threads: int, tile: int) -> InitialConditions:
    """A relaxed glass of n particles made of tile³ copies of a cached glass of n / tile³.

    A periodic glass tiled periodically is still a relaxed glass (its density scatter is
    the small one's), so large-N benchmarks need not relax a glass of their own size.
    """
    base_n = n // tile**3
    if tile < 1 or base_n * tile**3 != n:
        raise ValueError(f"tile: n = {n} must be tile³ = {tile**3} times an integer")
    base = bench_glass(base_n, n_ngb, seed, threads)
    shifts = np.stack(np.meshgrid(*[np.arange(tile)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    pos = ((base.pos[None, :, :] + shifts[:, None, :] * base.box) / tile).reshape(-1, 3)
    return InitialConditions(
        pos=pos,
        vel=np.tile(base.vel, (tile**3, 1)),
        mass=np.tile(base.mass, tile**3) / tile**3,
        u=np.tile(base.u, tile**3),
        box=np.asarray(base.box, dtype=float),
        attrs={},
    )


def bench(
    n: int = 32768,
    n_ngb: int = 250,
    threads: int = 1,
    steps: int = 20,
    physics: str = "all",
    seed: int = 1,
    ic: InitialConditions | None = None,
    lattice: bool = False,
    tile: int = 1,
) -> dict[str, Any]:
    """Measure the engine; returns the JSON-ready record."""
    if physics not in PHYSICS_CHOICES:
        raise ValueError(f"physics: must be one of {sorted(PHYSICS_CHOICES)} (got {physics!r})")
    if n < 2 or n_ngb < 1 or threads < 1 or steps < 1 or tile < 1:
        raise ValueError("n >= 2, ngb >= 1, threads >= 1, steps >= 1 and tile >= 1 are required")
    if ic is None:
        if lattice:
            ic = lattice_ic(n, seed)
        elif tile > 1:
            ic = tiled_glass(n, n_ngb, seed, threads, tile)
        else:
            ic = bench_glass(n, n_ngb, seed, threads)
    choice = PHYSICS_CHOICES[physics]
    params = _engine.Params()
    params.n_ngb = n_ngb
    params.threads = threads
    params.T0 = 0.8
    params.thermostat = (
        _engine.ThermostatKind.none
        if choice.get("thermostat") == "none"
        else _engine.ThermostatKind.scaling
    )
    params.conduction = choice.get("conduction", True)
    params.viscosity = choice.get("viscosity", True)
    if "sound_speed" in choice:
        params.viscosity_sound_speed = getattr(_engine.ViscositySoundSpeed, choice["sound_speed"])
        params.balsara = choice["balsara"]
    rss_before = _peak_rss_bytes()
    sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, params)
    sim.set_temperature(0.8)  # the quench
    sim.advance(2)  # warm up: first steps after the quench, caches, thread pool
    t0 = dict(sim.timers)
    start = time.perf_counter()
    cpu_start = time.process_time()
    sim.advance(steps)
    wall = time.perf_counter() - start
    cpu = time.process_time() - cpu_start
    split = {k: (v - t0[k]) for k, v in sim.timers.items()}
    per = steps * ic.n
    info = _engine.build_info()
    return {
        "N": int(ic.n),
        "N_ngb": n_ngb,
        "threads": threads,
        "steps": steps,
        "physics": physics,
        "initial_conditions": (
            "jittered lattice" if lattice else f"glass tiled {tile}³" if tile > 1 else "glass"
        ),
        "wall_s": round(wall, 4),
        "cpu_s": round(cpu, 4),
        "us_per_particle_step_per_core": round(wall * threads / per * 1e6, 3),
        "us_per_particle_step_wall": round(wall / per * 1e6, 3),
        "split_us_per_particle_step_wall": {k: round(v / per * 1e6, 3) for k, v in split.items()},
        "engine_memory_bytes_per_particle": round(sim.memory_bytes() / ic.n, 1),
        "peak_rss_growth_bytes_per_particle": round(
            max(_peak_rss_bytes() - rss_before, 0) / ic.n, 1
        ),
        "dt": sim.dt,
        "mean_h": float(np.mean(sim.h)),
        "compiler": info["compiler"],
        "flags": info["flags"],
    }
