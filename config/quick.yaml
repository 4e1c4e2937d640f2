# The quick profile: the default study's grid at a coarse resolution, for smoke tests
# (`snakemake --cores 2 --configfile config/quick.yaml`). Its smoothing length is 1.46 x
# the paper's, and it scores 1 of the paper's 26 fidelity rows (docs/study.md).
# Every key is documented in config/README.md; run settings follow docs/config.md.

resolution:
  box_length: 1.0        # L (the paper: 1)
  n_particles: 8192      # N (the paper: 1e5)
  n_ngb: 64              # N_ngb (the paper: 250)
  dt_max: 5.0e-3         # largest time step (the paper: 5e-4)
  t_max: 5.0             # end time (the paper: 50)

# The grid: every T0 with every tau of the time-scale thermostat, plus PT and ST.
grid:
  T0: [0.6, 0.7, 0.8, 0.9, 1.0]
  tau: [1.0e-4, 1.0e-3, 1.0e-2, 1.0e-1, 1.0, 10.0]
  pt: true               # pure thermal runs (no heat bath, tau = inf)
  st: true               # scaling thermostat runs (tau = 0)

seeds: [1]               # glass seeds (replicas); one glass per resolution and seed

physics:
  kappa0: 0.05           # conduction coefficient (kappa = kappa0 rho)

output:
  interval: 0.05         # diagnostics and histograms every interval
  histogram_bins: 50
  snapshots:             # particle snapshots (Fig. 1), only for runs at these T0
    T0: [0.8]
    times: [0.2, 0.4, 0.6, 0.8, 1.0, 1.5, 3.0]   # times beyond t_max are dropped

figures:
  T0: 0.8                # T0 of Figs. 1-4 and 8 (the nearest in the grid)

threads:
  glass: 2
  run: 1                 # 2 runs side by side on 2 cores

# Extra run settings for every run (docs/config.md). The study runs the engine's model
# defaults, the choices of the paper check (docs/paper_check): Gadget-2's
# viscosity (sqrt(gamma P/rho) and the Balsara switch). The glass's own scatter is kept:
# at N_ngb = 64 it is sigma_rho = 1.3e-3, above the paper's 3.5e-4 at N_ngb = 250.
# The h solve stops within 4e-3 of N_ngb masses (the engine's default is 1e-4): at this
# resolution mu_l(t) moved by at most 0.003, against a seed spread of 0.011-0.024, and
# demixed steps cost 1.2-1.3 x less (docs/paper_check, "The default study's resolution").
run:
  sph: {h_tolerance: 4.0e-3}
# The slow couplings at T0 = 0.9 and 1.0 reach Table II's reflection points late (the
# paper: PT at T0 = 1.0 has t1 = 6.2, t2 = 9.7; tau = 10 has 6.25 and 7.15; at T0 = 0.9,
# 1.55 and 4.25): those runs go on to t = 12 and 8.
overrides:
  - match: {T0: 1.0, thermostat: none}
    run: {time: {t_max: 12.0}}
  - match: {T0: 1.0, thermostat: timescale, tau: 10.0}
    run: {time: {t_max: 12.0}}
  - match: {T0: 0.9, thermostat: none}
    run: {time: {t_max: 8.0}}
  - match: {T0: 0.9, thermostat: timescale, tau: 10.0}
    run: {time: {t_max: 8.0}}
