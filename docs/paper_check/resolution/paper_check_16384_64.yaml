n_particles: 16384
n_ngb: 64
kappa0: 0.05
run:
  time:
    dt_max: 0.005
  output:
    interval: 0.05
    snapshots: []
  threads: 1
check:
  variant: defaults
  seeds:
  - 1
  scenes:
  - T0: 0.8
    couplings:
    - ST
    - 0.0001
    - 1.0
    - 10.0
    - PT
    t_max: 4.0
  - T0: 0.6
    couplings:
    - ST
    - PT
    t_max: 2.5
model_study:
  seeds:
  - 1
  seeds_by_variant:
    paper:
    - 1
    - 2
    - 3
    paper_h_one_neighbour:
    - 1
    - 2
  scenes:
  - T0: 0.8
    couplings:
    - ST
    t_max: 1.5
  - T0: 0.8
    couplings:
    - PT
    t_max: 4.0
variants:
  defaults:
    sph:
      viscosity_sound_speed: gadget2
      balsara: true
