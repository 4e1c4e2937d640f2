"""Validation: the engine and the study checked against exact answers and the paper.

Nothing here is needed to run the study (``spinodal.run.driver``, ``spinodal.analysis.study``, the
figures and tables). These modules measure how right it is:

- :mod:`~spinodal.validation.work_precision`: run time against error over N, N_ngb and
  Δt_max (``snakemake --cores 2 accuracy`` -> ``docs/accuracy``), from
  :mod:`~spinodal.validation.analytic_cases` (Sod, sound, conduction, thermostat) and
  :mod:`~spinodal.validation.study_observables` (the study's quenches against a
  reference), with :mod:`~spinodal.validation.sweep_tools` shared between them;
- :mod:`~spinodal.validation.riemann`: the exact Riemann solution of the Sod problem;
- :mod:`~spinodal.validation.stability` and :mod:`~spinodal.validation.stability_plot`:
  the stability map of the time-step criteria;
- :mod:`~spinodal.validation.paper_check`: our numbers beside the paper's at its own
  resolution (``snakemake --cores 2 paper_check`` -> ``docs/paper_check``).
"""
