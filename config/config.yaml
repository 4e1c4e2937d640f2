# The default study: `snakemake --cores 2` runs it on a 2-core machine. Its resolution
# is the paper's smoothing length (N / L^3 = 1e5 at N_ngb = 250, i.e. N = 400 N_ngb L^3)
# and the paper's initial scatter in a small box, chosen by the fidelity score against
# cost (target `resolution_sweep`, docs/resolution/). config/quick.yaml is the old coarse
# profile. Every key is documented in config/README.md; run settings follow docs/config.md.

resolution:
  box_length: 0.4        # L (the paper: 1)
  n_particles: 4096      # N (the paper: 1e5)
  n_ngb: 160             # N_ngb (the paper: 250); with N and L: the paper's h
  dt_max: 5.0e-3         # largest time step (the paper: 5e-4)
  sigma_rho: 3.5e-4      # initial density scatter (the paper's; the glass has 2.3e-4)
  t_max: 5.0             # end time (the paper: 50)

# The grid: every T0 with every tau of the time-scale thermostat, plus PT and ST.
grid:
  T0: [0.6, 0.7, 0.8, 0.9, 1.0]
  tau: [1.0e-4, 1.0e-3, 1.0e-2, 1.0e-1, 1.0, 10.0]
  pt: true               # pure thermal runs (no heat bath, tau = inf)
  st: true               # scaling thermostat runs (tau = 0)

seeds: [1]               # glass seeds (replicas); one glass per resolution and seed
# Three glass seeds at the figures' T0: there one seed's t2 and power-law beta lie outside
# the other two's (docs/study.md), and the score's tolerance grows by the seeds' spread.
seeds_by_T0: {0.8: [1, 2, 3]}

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
# viscosity (sqrt(gamma P/rho) and the Balsara switch). The h solve stops within 4e-3 of
# N_ngb masses (0.64 neighbours; the engine's default is 1e-4): at 8192/64 mu_l(t) moved
# by at most 0.003 with it, against a seed spread of 0.011-0.024, and demixed steps cost
# 1.2-1.3 x less (docs/paper_check, "The default study's resolution").
run:
  sph: {h_tolerance: 4.0e-3}
# The slow couplings at T0 = 0.9 and 1.0 reach Table II's reflection points late (the
# paper: PT at T0 = 1.0 has t1 = 6.2, t2 = 9.7; tau = 10 has 6.25 and 7.15; at T0 = 0.9,
# 1.55 and 4.25): those runs go on to t = 12 and 8. The intermediate couplings
# (tau = 1e-3 to 0.1) away from the figures' T0 = 0.8 serve only Table I, whose
# intervals end by t = 1.6: they stop at t = 2.
overrides:
  - match: {T0: [0.6, 0.7, 0.9], thermostat: timescale, tau: [1.0e-3, 1.0e-2, 1.0e-1]}
    run: {time: {t_max: 2.0}}
  - match: {T0: 1.0, thermostat: none}
    run: {time: {t_max: 12.0}}
  - match: {T0: 1.0, thermostat: timescale, tau: 10.0}
    run: {time: {t_max: 12.0}}
  - match: {T0: 0.9, thermostat: none}
    run: {time: {t_max: 8.0}}
  - match: {T0: 0.9, thermostat: timescale, tau: 10.0}
    run: {time: {t_max: 8.0}}
