"""Did a regeneration of the study's work-precision table move any observable beyond the
glass-seed spread?

    python -m spinodal.validation.compare_work_precision OLD.csv NEW.csv

OLD and NEW are two ``work_precision_study.csv`` tables (e.g. ``git show
REV:docs/accuracy/work_precision_study.csv`` and the freshly generated one). For every
setting (N, N_ngb, Δt_max) of role ``variant``, observable and scene present in both,
the change of the error against the reference, |error_new - error_old|, is compared with
the seed spread of that observable and scene: the larger of the two tables' ``seed_spread``
errors (the other seeds against seed 1 at the same setting). Prints one line per
observable and scene: the largest change, at which setting, and the spread; then the
settings whose change exceeds the spread. Exit status 0 either way: this reports, it does
not judge.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

KEYS = ["N", "n_ngb", "dt_max", "error_kind", "scene"]


def compare(old: pd.DataFrame, new: pd.DataFrame) -> pd.DataFrame:
    """One row per (setting, observable, scene) in both tables: the change and the spread."""
    spread = (
        pd.concat([old, new])
        .query("role == 'seed_spread'")
        .groupby(["error_kind", "scene"])["error"]
        .max()
        .rename("seed_spread")
    )
    both = old.query("role == 'variant'").merge(
        new.query("role == 'variant'"), on=KEYS, suffixes=("_old", "_new")
    )
    both["change"] = (both["error_new"] - both["error_old"]).abs()
    both = both.join(spread, on=["error_kind", "scene"])
    both["beyond_spread"] = both["change"] > both["seed_spread"]
    return both[[*KEYS, "error_old", "error_new", "change", "seed_spread", "beyond_spread"]]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path)
    parser.add_argument("new", type=Path)
    args = parser.parse_args(argv)
    table = compare(pd.read_csv(args.old), pd.read_csv(args.new))
    for (kind, scene), group in table.groupby(["error_kind", "scene"]):
        worst = group.loc[group["change"].idxmax()]
        print(
            f"{kind:8s} {scene:9s} largest change {worst['change']:.4g} at "
            f"{int(worst['N'])}/{int(worst['n_ngb'])}/{worst['dt_max']:g}; "
            f"seed spread {worst['seed_spread']:.4g}"
        )
    beyond = table[table["beyond_spread"]]
    print(f"{len(beyond)} of {len(table)} beyond the seed spread")
    if len(beyond):
        print(beyond.to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
