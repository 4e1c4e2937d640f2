"""The paper's reference values: Tables I and II of Pütz & Nielaba, PRE 94, 022616 (2016).

Transcribed as printed; the study's tables (:mod:`spinodal.paper.tables`) and the paper
check (:mod:`spinodal.validation.paper_check`) list them beside the computed values.
"""

from __future__ import annotations

import pandas as pd

from spinodal.analysis.fits import canonical_form

__all__ = ["PAPER_TABLE_I", "PAPER_TABLE_II"]


def _tau(log10_tau: int | str) -> float:
    return float("inf") if log10_tau == "PT" else 10.0 ** float(log10_tau)


# Table I of the paper: early-stage fits of xi_l.  "type" is the paper's label
# ("scale" = power law), "form" the name used by fit_growth; beta(err) as printed,
# e.g. 6.88(43) -> beta = 6.88, beta_err = 0.43.
_TABLE_I_ROWS = [
    # T0, log10_tau, type, t_start, t_end, beta, beta_err, plateau
    (0.6, -4, "exp", 0.15, 0.30, 6.88, 0.43, False),
    (0.7, -4, "exp", 0.20, 0.40, 4.56, 0.25, False),
    (0.8, -4, "exp", 0.35, 0.70, 2.23, 0.04, False),
    (0.9, -4, "exp", 0.90, 1.60, 0.73, 0.01, False),
    (0.6, 1, "scale", 0.15, 0.40, 0.43, 0.01, True),
    (0.7, 1, "scale", 0.20, 0.45, 0.460, 0.008, True),
    (0.8, 1, "scale", 0.35, 0.65, 0.46, 0.01, True),
    (0.9, 1, "scale", 0.90, 1.45, 0.52, 0.03, True),
    (1.0, -4, "log", 4.05, 5.55, 0.401, 0.003, False),
    (1.0, 1, "log", 4.10, 5.25, 0.436, 0.005, True),
]

PAPER_TABLE_I = pd.DataFrame(
    [
        {
            "T0": T0,
            "log10_tau": lt,
            "tau": _tau(lt),
            "type": kind,
            "form": canonical_form(kind),
            "t_start": ts,
            "t_end": te,
            "beta": beta,
            "beta_err": err,
            "plateau": plateau,
        }
        for T0, lt, kind, ts, te, beta, err, plateau in _TABLE_I_ROWS
    ]
)
"""Table I of Pütz & Nielaba (2016): early-stage growth fits of xi_l."""

# Table II of the paper: reflection points of rho_l, only runs with an intermediate
# stage.  log10_tau is "PT" (pure thermal, tau = inf) or the printed exponent.
_TABLE_II_ROWS = [
    # T0, log10_tau, t1, t2, delta_t
    (0.6, "PT", 0.50, 2.35, 1.85),
    (0.6, 1, 0.50, 1.75, 1.25),
    (0.7, "PT", 0.55, 2.35, 1.80),
    (0.7, 1, 0.55, 2.10, 1.55),
    (0.7, 0, 0.70, 0.90, 0.20),
    (0.8, "PT", 0.65, 2.75, 2.10),
    (0.8, 1, 0.65, 2.65, 2.00),
    (0.8, 0, 0.90, 1.35, 0.45),
    (0.9, "PT", 1.55, 4.25, 2.70),
    (0.9, 1, 1.55, 3.40, 1.85),
    (0.9, 0, 2.00, 2.50, 0.50),
    (1.0, "PT", 6.20, 9.70, 3.50),
    (1.0, 1, 6.25, 7.15, 0.90),
]

PAPER_TABLE_II = pd.DataFrame(
    [
        {
            "T0": T0,
            "log10_tau": lt,
            "tau": _tau(lt),
            "t1": t1,
            "t2": t2,
            "delta_t": dt,
        }
        for T0, lt, t1, t2, dt in _TABLE_II_ROWS
    ]
)
"""Table II of Pütz & Nielaba (2016): reflection points t1, t2 of rho_l."""
