# The resolution sweep (target `resolution_sweep`, not part of the default study;
# docs/study/resolution.md): the couplings the fidelity score reads, at each resolution
# below, every other setting from the study config (config/config.yaml: t_max, overrides,
# output, run settings). Each point's runs are the study's own runs when the study is at
# that resolution (same paths), so the sweep and the study share them.
#
#   snakemake --cores 2 resolution_sweep   # -> results/resolution/frontier.{csv,md,png}
#
# The paper's smoothing length: N / L^3 = 1e5 at N_ngb = 250, i.e. N = 400 N_ngb L^3.

grid:
  T0: [0.6, 0.7, 0.8, 0.9, 1.0]
  tau: [1.0e-4, 1.0, 10.0]
  pt: true
  st: true

seeds: [1]

points:
  # the quick profile (config/quick.yaml): h 1.46 x the paper's, the glass's scatter
  - {box_length: 1.0, n_particles: 8192, n_ngb: 64, dt_max: 5.0e-3}
  # the paper's h in small boxes: N_ngb 100 (spacing 1.36 x the paper's) and 160 (1.16 x)
  - {box_length: 0.5, n_particles: 5000, n_ngb: 100, dt_max: 5.0e-3}
  - {box_length: 0.4, n_particles: 4096, n_ngb: 160, dt_max: 5.0e-3}
  # ... and the paper's initial scatter (the default study)
  - {box_length: 0.4, n_particles: 4096, n_ngb: 160, dt_max: 5.0e-3, sigma_rho: 3.5e-4}
