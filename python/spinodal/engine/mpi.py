"""Runs across MPI ranks, seen from Python (docs/mpi.md).

The engine does the decomposition, halos, migration and reductions in C++ (one halo
exchange sits between the density and force passes of every step, so it belongs there);
Python only needs to know whether it runs under ``mpirun`` and which rank it is, before
the engine exists (to decide who holds the output's lock and writes files). That comes
from the launcher's environment; no MPI call is made here.

Every rank runs the same driver: the engine's collective calls (steps, reductions,
``gather``) keep them in step, rank 0 computes the diagnostics from the gathered fields
and writes every file.
"""

from __future__ import annotations

import os

# Environment variables of the common launchers: Open MPI's mpirun, PMI (MPICH, Intel MPI,
# srun --mpi=pmi2) and PMIx (srun --mpi=pmix). Slurm's PMIx plugin sets PMIX_RANK but no
# PMIX_SIZE: under it the size is the job step's task count.
_SIZE_VARS = ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE")
_RANK_VARS = ("OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK")
_SLURM_PMIX_SIZE = "SLURM_STEP_NUM_TASKS"


def _first_int(names: tuple[str, ...], default: int) -> int:
    for name in names:
        value = os.environ.get(name)
        if value:
            return int(value)
    return default


def world_size() -> int:
    """Ranks of the job this process belongs to (1 outside mpirun)."""
    size = _first_int(_SIZE_VARS, 0)
    if not size and "PMIX_RANK" in os.environ:
        size = _first_int((_SLURM_PMIX_SIZE,), 0)
    return size or 1


def world_rank() -> int:
    """This process's rank (0 outside mpirun)."""
    return _first_int(_RANK_VARS, 0)


def distributed() -> bool:
    """True under a launcher with more than one rank: the run spans the ranks."""
    return world_size() > 1
