# The paper check and the study of the model choices, at the paper's own resolution
# (docs/paper_check.md). Not part of the default study:
#
#   snakemake --cores 2 paper_check    # runs `default` below -> docs/paper_check/
#   snakemake --cores 2 model_study    # every variant, at T0 = 0.8 -> docs/paper_check/
#
# Read by workflow/rules/paper_check.smk (another file: --config paper_check=FILE).
# Paths: results/paper_check/runs/L~L/N~N/variant~V/seed~S/T0~X/thermostat~K/tau~Y/t_max~Z/run.nc
# (the check and the model study share the runs they have in common); the glass
# is the study's rule (results/glass/L~1/N~100000/ngb~250/seed~S/glass.nc), made once.

n_particles: 100000        # the paper's N
n_ngb: 250                 # the paper's N_ngb
kappa0: 0.05               # the paper's conduction

# Run settings of every paper-check run (docs/config.md); the variants change these.
run:
  time: {dt_max: 5.0e-3}   # dt_max does not move the study's observables (docs/accuracy)
  output: {interval: 0.05, snapshots: []}
  threads: 1               # two runs at a time on 2 cores (one run gains only 1.5-1.6x from a second thread once demixed, benchmarks/README.md)

# The paper check proper: the runs of Tables I and II at T0 = 0.8 and 0.6, with the
# chosen model options and the paper's noise level (variant below).
check:
  variant: paper
  seeds: [1]
  scenes:
    - {T0: 0.8, couplings: [ST, 1.0e-4, 1.0, 10.0, PT], t_max: 4.0}
    - {T0: 0.6, couplings: [ST, PT], t_max: 2.5}

# The check over the whole grid (target `paper_check_grid`): the paper's h in a small box
# (N = 400 N_ngb L^3 at N_ngb = 250), every T0 with the couplings of the paper's tables,
# three glass seeds at T0 = 0.8; set beside the check at L = 1 above to measure the box's
# effect (docs/paper_check/box_comparison.md). A scene's `seeds` replace `seeds`.
grid_check:
  variant: paper
  box_length: 0.4
  n_particles: 6400
  seeds: [1]
  scenes:
    - {T0: 0.6, couplings: [ST, 1.0e-4, 10.0, PT], t_max: 3.0}
    - {T0: 0.7, couplings: [ST, 1.0e-4, 1.0, 10.0, PT], t_max: 3.0}
    - {T0: 0.8, couplings: [ST, 1.0e-4, 1.0, 10.0, PT], t_max: 4.0, seeds: [1, 2, 3]}
    - {T0: 0.9, couplings: [ST, 1.0e-4, 1.0, 10.0, PT], t_max: 5.0}
    - {T0: 1.0, couplings: [ST], t_max: 5.0}
    - {T0: 1.0, couplings: [10.0, PT], t_max: 12.0}

# The controlled study: one model choice varied at a time (sph and noise keys of
# docs/config.md), each run for these scenes and seeds (ST to t = 1.5 for the
# onset and Table I's beta, PT to t = 4 for Table II's t1 and t2). The glass-seed spread
# is measured on the paper check's variant, with three seeds.
model_study:
  seeds: [1]
  seeds_by_variant: {paper: [1, 2, 3], paper_h_one_neighbour: [1, 2]}
  scenes:
    - {T0: 0.8, couplings: [ST], t_max: 1.5}
    - {T0: 0.8, couplings: [PT], t_max: 4.0}

# Each variant states every choice it makes, so that its meaning does not change with
# the defaults (docs/paper_check/model_study.md has the results).
variants:
  # The first reading of the paper: the repulsive-part sound speed, no switch, the glass's
  # own noise (sigma_rho = 2.1e-4 at N = 1e5 for seed 1).
  repulsive: {sph: {viscosity_sound_speed: repulsive, balsara: false}}
  gadget2: {sph: {viscosity_sound_speed: gadget2, balsara: false}}
  # The engine's defaults: Gadget-2's standard viscosity (sqrt(gamma P/rho), Balsara).
  gadget2_balsara: {sph: {viscosity_sound_speed: gadget2, balsara: true}}
  gadget2_noise:
    sph: {viscosity_sound_speed: gadget2, balsara: false}
    noise: {sigma_rho: 3.5e-4}
  # The paper check: the defaults and the paper's glass scatter, 3.5e-4 at N = 1e5.
  paper:
    sph: {viscosity_sound_speed: gadget2, balsara: true}
    noise: {sigma_rho: 3.5e-4}
  # The paper's variant with one choice changed each.
  # The h solve to one neighbour in N_ngb = 250 (Gadget-2's MaxNumNgbDeviation = 1),
  # instead of the engine's 1e-4 (0.025 neighbours).
  paper_h_one_neighbour:
    sph: {viscosity_sound_speed: gadget2, balsara: true, h_tolerance: 4.0e-3}
    noise: {sigma_rho: 3.5e-4}
  # The glass's residual velocities removed.
  paper_zero_velocities:
    sph: {viscosity_sound_speed: gadget2, balsara: true}
    noise: {sigma_rho: 3.5e-4, velocities: zero}
  # The adiabatic sound speed in the viscosity.
  paper_adiabatic:
    sph: {viscosity_sound_speed: adiabatic, balsara: true}
    noise: {sigma_rho: 3.5e-4}
