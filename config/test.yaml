# A tiny study for the test suite (tests/python/test_workflow.py): a few hundred
# particles, two T0, two tau, PT and ST, short runs (8 runs of a few seconds each).
# T0 = 0.75 and 0.8: both demix before t_max at this coarse resolution (under ST, mu_l
# about 0.99 and 0.82 at t = 2.5), away from the deeper quenches (T0 <= 0.7), where a
# coarse glass of N = 500, N_ngb = 40 can stop with T < 0 (tests/python/test_faults.py).
# Every key is documented in config/README.md.

resolution:
  n_particles: 500
  n_ngb: 40
  dt_max: 5.0e-3
  t_max: 2.5

grid:
  T0: [0.75, 0.8]
  tau: [1.0e-4, 10.0]
  pt: true
  st: true

seeds: [1]

physics:
  kappa0: 0.05

output:
  interval: 0.05
  histogram_bins: 50
  snapshots:
    T0: [0.8]
    times: [1.0, 1.75, 2.5]

figures:
  T0: 0.8

threads:
  glass: 1
  run: 1

accuracy:                # target `accuracy` only (not part of the study)
  budget: small          # full: about 45 + 20 min of two cores
  jobs: 2
  cost: wall_s

run:                     # the default study's viscosity (config/config.yaml)
  sph: {viscosity_sound_speed: repulsive, balsara: false}
overrides: []
