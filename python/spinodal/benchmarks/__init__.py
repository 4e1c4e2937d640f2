"""The benchmark suite behind ``spinodal bench`` (benchmarks/README.md).

Each case is one module: :mod:`~spinodal.benchmarks.step` (the cost per particle-step,
the default), :mod:`~spinodal.benchmarks.scaling` (against N),
:mod:`~spinodal.benchmarks.parallel` (``mpi``: ranks, threads and independent copies),
:mod:`~spinodal.benchmarks.quench` (whole quenches: steps and mu_l(t)),
:mod:`~spinodal.benchmarks.study_run` (a study run timed over a stretch),
:mod:`~spinodal.benchmarks.pairs` (interacting pairs against evaluations),
:mod:`~spinodal.benchmarks.h_prediction` (the h prediction's misses) and
:mod:`~spinodal.benchmarks.ab` (engines alternated on any of these). The particles come
from :mod:`~spinodal.benchmarks.states`, the machine's description from
:mod:`~spinodal.benchmarks.host`, the record format from
:mod:`~spinodal.benchmarks.records`. Nothing in the package imports this one.
"""
