# The default study: `snakemake --cores 2` runs it on a 2-core machine.
# Every key is documented in config/README.md; run settings follow docs/config.md.

# ---- Resolution (the one block to change; chosen from the accuracy study) -------------
resolution:
  n_particles: 8192      # N (the paper: 1e5)
  n_ngb: 64              # N_ngb (the paper: 250)
  dt_max: 5.0e-3         # largest time step (the paper: 5e-4)
  t_max: 5.0             # end time (the paper: 50)
# ---------------------------------------------------------------------------------------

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

# Extra run settings for every run (docs/config.md). The default study keeps the
# viscosity of the accuracy study that chose its resolution (docs/accuracy): Gadget-2's
# (the engine's default since issue 9, docs/paper_check) took twice the steps once the
# liquid formed in a short test (README), and the default study was not re-timed with it.
run:
  sph: {viscosity_sound_speed: repulsive, balsara: false}
overrides: []            # per-scene run settings, e.g.
#  - match: {T0: 1.0}                 # any of T0, thermostat, tau, seed
#    run: {time: {t_max: 20.0}}
