n_particles: 8192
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
    defaults:
    - 1
    - 2
    - 3
  scenes:
  - T0: 0.8
    couplings:
    - ST
    - 10.0
    - PT
    t_max: 4.0
  - T0: 0.6
    couplings:
    - ST
    t_max: 2.5
variants:
  defaults:
    sph:
      viscosity_sound_speed: gadget2
      balsara: true
  defaults_h_tolerance_4e-3:
    sph:
      viscosity_sound_speed: gadget2
      balsara: true
      h_tolerance: 0.004
