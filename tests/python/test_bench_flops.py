"""``spinodal bench flops``: the instruction classes and their lanes, the callgrind reader on
a written profile, and the case on a tiny problem, whose density pass must make about the
flops per pair that density_pairs.cpp's arithmetic has (a hand count below)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from spinodal.benchmarks import callgrind
from spinodal.benchmarks.host import HOST_FIELDS

N, NGB = 512, 40


@pytest.mark.parametrize(
    ("mnemonic", "operands", "expected"),
    [
        ("vfmadd231pd", "%ymm2,%ymm1,%ymm0", ("fma", 4)),
        ("vfnmadd132sd", "%xmm2,%xmm1,%xmm0", ("fma", 1)),
        ("vaddpd", "%xmm2,%xmm1,%xmm0", ("add", 2)),
        ("vsubpd", "0x20(%rax),%ymm1,%ymm0", ("add", 4)),
        ("vmulps", "%ymm1,%ymm2,%ymm3", ("mul", 8)),
        ("vmulpd", "%zmm1,%zmm2,%zmm3", ("mul", 8)),
        ("mulsd", "%xmm1,%xmm0", ("mul", 1)),
        ("vdivsd", "%xmm1,%xmm2,%xmm3", ("div", 1)),
        ("vsqrtpd", "%ymm1,%ymm0", ("sqrt", 4)),
        ("vmaxpd", "%ymm1,%ymm2,%ymm0", ("minmax", 4)),
        ("vcmpltpd", "%ymm1,%ymm2,%ymm0", ("compare", 4)),
        ("vucomisd", "%xmm1,%xmm0", ("compare", 1)),
        ("vmovapd", "%ymm1,%ymm0", None),
        ("vpaddd", "%ymm1,%ymm2,%ymm0", None),
        ("vxorpd", "%ymm1,%ymm1,%ymm1", None),
        ("addq", "$0x8,%rax", None),
        ("vgatherdpd", "%ymm3,(%rax,%xmm2,8),%ymm0", None),
    ],
)
def test_instruction_classes(mnemonic: str, operands: str, expected: tuple | None) -> None:
    assert callgrind.classify(mnemonic, operands) == expected


PROFILE = """\
version: 1
positions: instr line
events: Ir
ob=(1) /lib/engine.so
fl=(1) ???
fn=(1) spinodal::DensityKernel<true>::row(unsigned long)
0x1000 0 10
+4 * 10
+4 * 2
cob=(2) /lib/libc.so
cfn=(2) memset
calls=2 0x9000 0
+4 * 1000
fn=(3) spinodal::CellGrid::build(double const*)
0x2000 0 7
ob=(2)
fn=(2)
0x9000 0 500
"""

OBJDUMP = """\
    1000:\tvfmadd231pd %ymm2,%ymm1,%ymm0
    1004:\tvsqrtpd %ymm1,%ymm0
    1008:\tvmaxpd %ymm1,%ymm2,%ymm0
    100c:\tcall   9000 <memset@plt>
    2000:\tvaddsd %xmm1,%xmm2,%xmm0
"""


def test_profile_read_and_flops_summed(tmp_path: Path) -> None:
    path = tmp_path / "callgrind.out.2"
    path.write_text(PROFILE)
    prof = callgrind.read_profile(path)
    # The call's inclusive cost (1000) is the callee's, not the caller's own.
    assert prof.counts[("/lib/engine.so", "spinodal::DensityKernel<true>::row(unsigned long)")] == {
        0x1000: 10,
        0x1004: 10,
        0x1008: 2,
    }
    assert prof.objects() == {"/lib/engine.so": 29, "/lib/libc.so": 500}
    table = callgrind.disassemble("engine.so", OBJDUMP)
    functions = callgrind.count_flops(prof, {"/lib/engine.so": table})
    row = functions["engine.so:spinodal::DensityKernel<true>::row(unsigned long)"]
    # 10 FMAs of 4 lanes (80 flops) and 10 square roots of 4 (40); the maxima apart.
    assert (row["flops"], row["fma"], row["sqrt"], row["minmax"]) == (120, 40, 40, 8)
    passes = callgrind.by_pass(functions)
    assert passes["density"]["flops"] == 120 and passes["density"]["instructions"] == 22
    assert passes["neighbour_search"]["flops"] == 7
    assert passes["forces"]["flops"] == 0


# The density pass's arithmetic per selected pair, as density_pairs.cpp writes it (the
# bench's physics: viscosity with the Balsara switch, so the velocity sums are on):
#   r_ij: 3 sub, r² 3 mul + 2 add, sqrt 1, q_i and q_j 2 mul                       = 11
#   kernel_sums(q), twice: t = 1 - q 1, t² 1, t⁵ 2, the polynomial 1 + 6q + 35/3 q²
#     5, w = t⁵ t poly 2, dh = 3w - 56/3 q² (1 + 5q) t⁵ 8: 19 each                   = 38
#   w_i, dh_i += m_j (2 each), the row's m_i w_j, m_i dh_j (1 each)                    = 6
#   v_ij 3, v_ij . r_ij 5, v_ij x r_ij 9, gradient_shape twice (1 - q, t², 1 + 5q
#     2, three products: 7 each) 14, g_i, g_j 2, div_i and curl_i += 8, the row's 4  = 45
#   the scatter after the row: 6 sums += per pair                                      = 6
# 106 flops per selected pair (a compiler may share 1 - q and t² between the kernel
# functions of one q, and fuse a multiply and an add: the count stays within 10 %), and
# the selection (pair_select.hpp) 9 per candidate: r_ij 3, r² 5, h_j² times the margin 1.
DENSITY_FLOPS_PER_PAIR = 106
SELECTION_FLOPS_PER_CANDIDATE = 9


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_flops_of_a_tiny_run(tmp_path: Path) -> None:
    done = subprocess.run(
        [
            *(sys.executable, "-m", "spinodal.cli", "bench", "flops", "--n", str(N)),
            *("--ngb", str(NGB), "--steps", "2", "--time-repeats", "1", "--time-steps", "2"),
            "--no-bandwidth",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=1200,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    r = json.loads(done.stdout.strip().splitlines()[-1])
    assert set(HOST_FIELDS) <= set(r)
    assert (r["N"], r["N_ngb"], r["steps"]) == (N, NGB, 2)
    assert r["isa_counted"] == "avx2" and r["vector_bits_counted"] == 256
    density, forces = r["passes"]["density"], r["passes"]["forces"]
    pairs = r["interacting_pairs_per_particle"] / 2.0  # each pair once per pass
    # About N_ngb neighbours; every pass selects its pairs from more candidates.
    assert 0.7 * NGB < r["interacting_pairs_per_particle"] < 1.5 * NGB
    for name in ("density", "forces"):
        assert pairs < r["candidates_per_particle_step"][name] < 40 * pairs
    # The density pass: the hand count above within a factor of 2 (the vector loops'
    # unused lanes, the per-particle work and the rare Newton solves come on top).
    per_pair = (
        density["flops_per_particle_step"]
        - SELECTION_FLOPS_PER_CANDIDATE * r["candidates_per_particle_step"]["density"]
    ) / pairs
    assert 0.5 * DENSITY_FLOPS_PER_PAIR < per_pair < 2.0 * DENSITY_FLOPS_PER_PAIR
    # The force pass has more physics per pair than the density pass.
    assert forces["flops_per_particle_step"] > density["flops_per_particle_step"]
    assert r["flops_per_particle_step"] == pytest.approx(
        sum(p["flops_per_particle_step"] for p in r["passes"].values()), abs=1.0
    )
    for p in (density, forces):
        low, high = p["percent_of_peak"]
        assert 0.0 < low <= high < 100.0
        assert p["gflops"][1] == pytest.approx(high / 100.0 * r["peak_gflops_per_core"], rel=0.02)
