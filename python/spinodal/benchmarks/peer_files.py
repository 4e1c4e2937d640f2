"""The files of ``spinodal bench peers``: the bench particles as a peer code's initial
conditions, its parameter file, and the per-step timings read back from its output.

SWIFT (github.com/SWIFTSIM/SWIFT) reads HDF5 initial conditions (``/Header``, ``/Units``,
``/PartType0``) and a YAML parameter file, and prints one line per step with the step's
wall-clock time. Gadget-2 reads its binary format 1 and a plain parameter file, and
appends the cumulative CPU times of every step to ``cpu.txt``.

Smoothing lengths. The engine's h is the kernel's support radius, fixed by
(4π/3) h³ ρ = N_ngb m (docs/model.md). SWIFT's h is the support radius over the kernel's
gamma, H = γ h, with the neighbour number (4π/3) (γ η)³ (``hydro_props_init``:
``target_neighbours = pow_dimension(eta) * kernel_norm``, ``kernel_norm`` = (4π/3) γ³),
where η = h / (m/ρ)^(1/3). The same N_ngb in both codes is therefore

    η = (3 N_ngb / (4π))^(1/3) / γ,    γ = 2.207940 (Wendland C4, 3D, kernel_hydro.h),

η = 1.769959 for N_ngb = 250. Gadget-2's h is the support radius of its cubic spline and
its ``DesNumNgb`` the same (4π/3) h³ ρ / m: N_ngb is passed as it is.
"""

from __future__ import annotations

import math
import re
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spinodal.ic.conditions import InitialConditions

#: SWIFT's kernel_gamma of the Wendland C4 kernel in 3D: support radius over h.
SWIFT_GAMMA_WENDLAND_C4_3D = 2.207940


def swift_eta(n_ngb: float, gamma: float = SWIFT_GAMMA_WENDLAND_C4_3D) -> float:
    """SWIFT's ``SPH:resolution_eta`` for ``n_ngb`` neighbours (module docstring)."""
    if not n_ngb > 0:
        raise ValueError(f"n_ngb: must be > 0 (got {n_ngb})")
    return (3.0 * n_ngb / (4.0 * math.pi)) ** (1.0 / 3.0) / gamma


def swift_neighbours(eta: float, gamma: float = SWIFT_GAMMA_WENDLAND_C4_3D) -> float:
    """The neighbour number SWIFT aims at for ``eta`` (its ``target_neighbours``)."""
    return 4.0 * math.pi / 3.0 * (gamma * eta) ** 3


def support_radii(ic: InitialConditions, n_ngb: int) -> np.ndarray:
    """Each particle's support radius for ``n_ngb`` neighbours at the mean density, the
    start the engine takes too (its h solve, and SWIFT's, converge from there)."""
    mean_rho = ic.mass.sum() / np.prod(ic.box)
    return np.cbrt(3.0 * n_ngb * ic.mass / (4.0 * np.pi * mean_rho))


def check_box(ic: InitialConditions) -> None:
    """Both peers are set up for a cubic box; the particles must lie in it."""
    box = np.asarray(ic.box, dtype=float)
    if box.shape != (3,) or not np.allclose(box, box[0]) or not box[0] > 0:
        raise ValueError(f"box: the peers are set up for a cubic box (got {box.tolist()})")
    if ic.n < 1:
        raise ValueError("initial conditions: no particles")
    if np.any(ic.pos < 0) or np.any(ic.pos >= box):
        raise ValueError("initial conditions: particles outside the box")


def write_swift_ic(path: Path, ic: InitialConditions, n_ngb: int) -> Path:
    """``ic`` as SWIFT's HDF5 initial conditions (gas, unit system cgs = 1, SWIFT's h)."""
    import h5py  # only the peers case needs it

    check_box(ic)
    n = ic.n
    counts = np.array([n, 0, 0, 0, 0, 0], dtype=np.uint32)
    with h5py.File(path, "w") as f:
        header = f.create_group("Header")
        header.attrs["BoxSize"] = np.asarray(ic.box, dtype=np.float64)
        header.attrs["NumPart_Total"] = counts
        header.attrs["NumPart_ThisFile"] = counts
        header.attrs["NumPart_Total_HighWord"] = np.zeros(6, dtype=np.uint32)
        header.attrs["MassTable"] = np.zeros(6, dtype=np.float64)
        header.attrs["Flag_Entropy_ICs"] = np.zeros(6, dtype=np.int32)
        header.attrs["NumFilesPerSnapshot"] = np.int32(1)
        header.attrs["Dimension"] = np.int32(3)
        header.attrs["Time"] = 0.0
        units = f.create_group("Units")
        for name in ("length", "mass", "time", "current", "temperature"):
            symbol = {"length": "L", "mass": "M", "time": "t", "current": "I"}.get(name, "T")
            units.attrs[f"Unit {name} in cgs (U_{symbol})"] = 1.0
        gas = f.create_group("PartType0")
        gas.create_dataset("Coordinates", data=np.asarray(ic.pos, dtype=np.float64))
        gas.create_dataset("Velocities", data=np.asarray(ic.vel, dtype=np.float32))
        gas.create_dataset("Masses", data=np.asarray(ic.mass, dtype=np.float32))
        h = support_radii(ic, n_ngb) / SWIFT_GAMMA_WENDLAND_C4_3D
        gas.create_dataset("SmoothingLength", data=h.astype(np.float32))
        gas.create_dataset("InternalEnergy", data=np.asarray(ic.u, dtype=np.float32))
        gas.create_dataset("ParticleIDs", data=np.arange(1, n + 1, dtype=np.uint64))
    return path


def fixed_step(dt: float, time_end: float = 1.0) -> float:
    """The step SWIFT and Gadget-2 take for a largest step ``dt``: both round a particle's
    step down to ``time_end`` over a power of two (their integer time lines)."""
    if not 0 < dt <= time_end:
        raise ValueError(f"dt: must be in (0, {time_end}] (got {dt})")
    return time_end / 2.0 ** math.ceil(math.log2(time_end / dt))


def swift_parameters(ic_file: str, eta: float, dt: float) -> str:
    """SWIFT's parameter file: hydrodynamics of ``ic_file`` with every particle on the
    step ``dt`` (dt_max; the CFL condition must allow it), no snapshot, no restart file,
    statistics only at the end."""
    return f"""\
InternalUnitSystem:
  UnitMass_in_cgs: 1.
  UnitLength_in_cgs: 1.
  UnitVelocity_in_cgs: 1.
  UnitCurrent_in_cgs: 1.
  UnitTemp_in_cgs: 1.
TimeIntegration:
  time_begin: 0.
  time_end: 1.
  dt_min: 1e-12
  dt_max: {dt!r}
Snapshots:
  basename: snapshot
  time_first: 2.
  delta_time: 1.
Statistics:
  delta_time: 1.
Restarts:
  enable: 0
SPH:
  resolution_eta: {eta!r}
  CFL_condition: 0.1
InitialConditions:
  file_name: {ic_file}
  periodic: 1
"""


@dataclass(frozen=True)
class PeerStep:
    """One step of a peer's output: its number, step size, particles updated, seconds."""

    step: int
    dt: float
    updates: int
    seconds: float


_SWIFT_UNIT = re.compile(r"Wall-clock time\s*\[(\w+)\]")
_SCALE = {"ms": 1e-3, "s": 1.0, "us": 1e-6, "ticks": math.nan}


def parse_swift_steps(text: str) -> list[PeerStep]:
    """SWIFT's per-step lines (stdout or timesteps.txt): step, time, scale factor,
    redshift, time step, min and max active bin, updates, g-, s-, sink- and b-updates,
    wall-clock time of the step [unit of the header, ms unless it says otherwise],
    step properties, dead time."""
    unit = _SWIFT_UNIT.search(text)
    scale = _SCALE.get(unit.group(1), math.nan) if unit else 1e-3
    if math.isnan(scale):
        raise ValueError(f"SWIFT output: unknown clock unit {unit.group(1) if unit else ''!r}")
    steps = []
    for line in text.splitlines():
        words = line.split()
        if len(words) not in (15, 16) or not words[0].isdigit():
            continue
        try:
            steps.append(
                PeerStep(int(words[0]), float(words[4]), int(words[7]), float(words[12]) * scale)
            )
        except ValueError:
            continue
    if not steps:
        raise ValueError("SWIFT output: no step lines found")
    return steps


def timed_steps(steps: list[PeerStep], warmup: int, count: int, n: int) -> list[PeerStep]:
    """Steps warmup + 1 .. warmup + count (step 0 is the set-up); each must have updated
    all ``n`` particles, otherwise its cost is not a full step's."""
    wanted = [s for s in steps if warmup < s.step <= warmup + count]
    if len(wanted) != count:
        raise ValueError(
            f"peer output: {len(wanted)} of the {count} timed steps found "
            f"(steps {warmup + 1}..{warmup + count}; the run printed {len(steps)})"
        )
    partial = [s.step for s in wanted if s.updates != n]
    if partial:
        raise ValueError(
            f"peer output: steps {partial} updated fewer than all {n} particles (the fixed "
            "step is above what the peer's CFL condition allows: give a smaller --dt)"
        )
    return wanted


# Gadget-2's binary format 1: a 256-byte header and one block per field, each between two
# 4-byte lengths (Fortran records).
_GADGET_HEADER = struct.Struct("<6i6dddii6Iiiddddii6Ii")


def _record(payload: bytes) -> bytes:
    length = struct.pack("<I", len(payload))
    return length + payload + length


def write_gadget_ic(path: Path, ic: InitialConditions) -> Path:
    """``ic`` as Gadget-2's initial conditions (format 1, gas only, masses per particle)."""
    check_box(ic)
    n = ic.n
    counts = (n, 0, 0, 0, 0, 0)
    header = _GADGET_HEADER.pack(
        *counts, *([0.0] * 6), 0.0, 0.0, 0, 0, *counts, 0, 1, float(ic.box[0]),
        0.0, 0.0, 1.0, 0, 0, *([0] * 6), 0,
    )  # fmt: skip
    header += b"\0" * (256 - len(header))
    blocks = [
        header,
        np.asarray(ic.pos, dtype="<f4").tobytes(),
        np.asarray(ic.vel, dtype="<f4").tobytes(),
        np.arange(1, n + 1, dtype="<u4").tobytes(),
        np.asarray(ic.mass, dtype="<f4").tobytes(),
        np.asarray(ic.u, dtype="<f4").tobytes(),
    ]
    path.write_bytes(b"".join(_record(b) for b in blocks))
    return path


def read_gadget_header(path: Path) -> dict[str, object]:
    """The header fields of a format-1 file that Gadget-2 reads for gas-only ICs."""
    data = path.read_bytes()
    (length,) = struct.unpack_from("<I", data, 0)
    if length != 256:
        raise ValueError(f"{path}: not Gadget format 1 (first record of {length} bytes)")
    v = _GADGET_HEADER.unpack_from(data, 4)
    return {
        "npart": list(v[0:6]),
        "mass": list(v[6:12]),
        "time": v[12],
        "npartTotal": list(v[16:22]),
        "num_files": v[23],
        "BoxSize": v[24],
    }


def gadget_parameters(
    ic_file: str, output_dir: str, box: float, n_ngb: int, dt: float, steps: int
) -> str:
    """Gadget-2's parameter file: SPH of ``ic_file`` in a periodic box, every particle on
    the step ``dt`` (a power-of-two fraction of 1) for at least ``steps`` steps (its time
    line ends at dt × the next power of two), no snapshot before the end."""
    span = dt * 2.0 ** math.ceil(math.log2(max(steps, 1)))
    values = {
        "InitCondFile": ic_file, "OutputDir": output_dir, "EnergyFile": "energy.txt",
        "InfoFile": "info.txt", "TimingsFile": "timings.txt", "CpuFile": "cpu.txt",
        "RestartFile": "restart", "SnapshotFileBase": "snapshot",
        "OutputListFilename": "outputs.txt", "TimeLimitCPU": 1e9, "ResubmitOn": 0,
        "ResubmitCommand": "none", "ICFormat": 1, "SnapFormat": 1,
        "ComovingIntegrationOn": 0, "TypeOfTimestepCriterion": 0, "OutputListOn": 0,
        "PeriodicBoundariesOn": 1, "TimeBegin": 0.0, "TimeMax": span, "Omega0": 0,
        "OmegaLambda": 0, "OmegaBaryon": 0, "HubbleParam": 1.0, "BoxSize": box,
        "TimeBetSnapshot": 2 * span, "TimeOfFirstSnapshot": 2 * span,
        "CpuTimeBetRestartFile": 1e9, "TimeBetStatistics": 2 * span,
        "NumFilesPerSnapshot": 1, "NumFilesWrittenInParallel": 1,
        "ErrTolIntAccuracy": 0.025, "CourantFac": 0.1, "MaxSizeTimestep": dt,
        "MinSizeTimestep": 0.0, "ErrTolTheta": 0.5, "TypeOfOpeningCriterion": 1,
        "ErrTolForceAcc": 0.005, "TreeDomainUpdateFrequency": 0.1,
        "MaxRMSDisplacementFac": 0.25, "DesNumNgb": n_ngb, "MaxNumNgbDeviation": 2,
        "ArtBulkViscConst": 0.8, "InitGasTemp": 0, "MinGasTemp": 0,
        "PartAllocFactor": 1.5, "TreeAllocFactor": 0.8, "BufferSize": 30,
        "UnitLength_in_cm": 1.0, "UnitMass_in_g": 1.0, "UnitVelocity_in_cm_per_s": 1.0,
        "GravityConstantInternal": 1.0, "MinGasHsmlFractional": 0.0,
    }  # fmt: skip
    for kind in ("Gas", "Halo", "Disk", "Bulge", "Stars", "Bndry"):
        values[f"Softening{kind}"] = 0.01
        values[f"Softening{kind}MaxPhys"] = 0.01
    return "".join(f"{key:<28} {value}\n" for key, value in values.items())


_GADGET_STEP = re.compile(r"^Step (\d+), Time: (\S+), CPUs: (\d+)\s*$")


def parse_gadget_cpu(text: str) -> dict[int, float]:
    """Gadget-2's ``cpu.txt``: for every step, the cumulative total time (seconds, the
    first number of the line after ``Step k, ...``) when step k began."""
    totals: dict[int, float] = {}
    lines = text.splitlines()
    for i, line in enumerate(lines[:-1]):
        m = _GADGET_STEP.match(line.strip())
        if m:
            totals[int(m.group(1))] = float(lines[i + 1].split()[0])
    if not totals:
        raise ValueError("Gadget-2 cpu.txt: no step lines found")
    return totals


def gadget_step_seconds(totals: dict[int, float], warmup: int, count: int) -> list[float]:
    """Seconds of Gadget-2's steps warmup .. warmup + count - 1 (its steps count from 0):
    the growth of the total from the start of each to the start of the next."""
    needed = range(warmup, warmup + count + 1)
    missing = [k for k in needed if k not in totals]
    if missing:
        raise ValueError(f"Gadget-2 cpu.txt: steps {missing} missing (it has {len(totals)})")
    return [totals[k + 1] - totals[k] for k in needed[:-1]]


_GADGET_FORCE = re.compile(r"^Step= (\d+)\s+t= (\S+)\s+dt= (\S+)\s*\nNf= (\d+)", re.MULTILINE)


def parse_gadget_timings(text: str) -> dict[int, tuple[float, int]]:
    """Gadget-2's ``timings.txt``: for every step, its step size and the particles its
    force computation updated (Nf)."""
    steps = {
        int(m.group(1)): (float(m.group(3)), int(m.group(4))) for m in _GADGET_FORCE.finditer(text)
    }
    if not steps:
        raise ValueError("Gadget-2 timings.txt: no step entries found")
    return steps


def check_gadget_steps(
    steps: dict[int, tuple[float, int]], warmup: int, count: int, n: int, dt: float
) -> None:
    """Each timed step (warmup .. warmup + count - 1) moved all ``n`` particles on ``dt``."""
    bad = [
        k
        for k in range(warmup, warmup + count)
        if k not in steps or steps[k][1] != n or not math.isclose(steps[k][0], dt, rel_tol=1e-5)
    ]
    if bad:
        raise ValueError(
            f"Gadget-2: steps {bad} did not move all {n} particles on dt = {dt} (give a "
            "smaller --dt)"
        )
