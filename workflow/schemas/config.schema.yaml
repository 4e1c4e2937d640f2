$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  Study configuration of the Spinodal workflow (config/README.md documents every key).
type: object
additionalProperties: false
required: [resolution, grid, seeds, physics, output]

definitions:
  positive:
    type: number
    exclusiveMinimum: 0

properties:
  paper_check:
    description: the config file of the targets paper_check and model_study
    type: string

  resolution_sweep:
    description: the config file of the target resolution_sweep
    type: string

  resolution:
    description: the resolution of every run of the study
    type: object
    additionalProperties: false
    required: [n_particles, n_ngb, dt_max, t_max]
    properties:
      box_length: {$ref: "#/definitions/positive", default: 1.0, description: edge L of the periodic cube}
      n_particles: {type: integer, minimum: 2, description: number of SPH particles N}
      n_ngb: {type: integer, minimum: 1, description: neighbour number N_ngb}
      dt_max: {$ref: "#/definitions/positive", description: largest time step}
      sigma_rho:
        description: initial density scatter of every run (noise.sigma_rho); null keeps the glass's own
        oneOf: [{type: "null"}, {$ref: "#/definitions/positive"}]
        default: null
      t_max: {$ref: "#/definitions/positive", description: end time of every run}

  grid:
    description: the T0 x tau grid, plus the PT and ST limits for every T0
    type: object
    additionalProperties: false
    required: [T0, tau]
    properties:
      T0:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/definitions/positive"}
      tau:
        description: relaxation times of the time-scale thermostat (may be empty)
        type: array
        uniqueItems: true
        items: {$ref: "#/definitions/positive"}
      pt: {type: boolean, default: true, description: pure thermal runs (tau = inf)}
      st: {type: boolean, default: true, description: scaling thermostat runs (tau = 0)}

  seeds:
    description: glass seeds (replicas)
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: integer, minimum: 0}

  seeds_by_T0:
    description: glass seeds of the runs at one T0 (a key of the grid's T0), instead of seeds
    type: object
    additionalProperties:
      type: array
      minItems: 1
      uniqueItems: true
      items: {type: integer, minimum: 0}

  physics:
    type: object
    additionalProperties: false
    required: [kappa0]
    properties:
      kappa0: {type: number, minimum: 0, description: conduction coefficient}

  output:
    type: object
    additionalProperties: false
    required: [interval]
    properties:
      interval: {$ref: "#/definitions/positive", description: diagnostics interval}
      histogram_bins: {type: integer, minimum: 1, default: 50}
      snapshots:
        type: object
        additionalProperties: false
        default: {T0: [], times: []}
        properties:
          T0:
            type: array
            items: {$ref: "#/definitions/positive"}
            default: []
          times:
            type: array
            items: {type: number, minimum: 0}
            default: []

  figures:
    type: object
    additionalProperties: false
    default: {T0: 0.8}
    properties:
      T0: {$ref: "#/definitions/positive", default: 0.8}

  threads:
    type: object
    additionalProperties: false
    default: {glass: 1, run: 1}
    properties:
      glass: {type: integer, minimum: 1, default: 1}
      run: {type: integer, minimum: 1, default: 1}

  mpi:
    description: >
      one run across MPI ranks (docs/mpi.md): ranks per simulation, and the launcher that
      starts them ("-n RANKS" is appended); the SLURM profile sets the launcher to srun
    type: object
    additionalProperties: false
    default: {ranks: 1, launcher: mpirun}
    properties:
      ranks: {type: integer, minimum: 1, default: 1}
      launcher: {type: string, default: mpirun}

  accuracy:
    description: >
      the work-precision sweeps and the stability map of the target `accuracy` (not part
      of the default target)
    type: object
    additionalProperties: false
    default: {budget: small, jobs: 2, cost: wall_s}
    properties:
      budget:
        description: budget of spinodal.validation.work_precision and spinodal.validation.stability
        enum: [small, full]
        default: small
      stability_budget:
        description: budget of spinodal.validation.stability alone (by default the budget above)
        enum: [small, full]
      jobs: {type: integer, minimum: 1, default: 2, description: runs side by side}
      cost:
        description: x axis of the work-precision figures
        enum: [wall_s, cpu_s]
        default: wall_s

  run:
    description: extra run settings merged into every run configuration (docs/config.md)
    type: object
    default: {}

  overrides:
    description: run settings for the runs that match
    type: array
    default: []
    items:
      type: object
      additionalProperties: false
      required: [run]
      properties:
        match:
          type: object
          additionalProperties: false
          properties:
            T0:
              oneOf: [{type: number}, {type: array, minItems: 1, items: {type: number}}]
            tau:
              oneOf: [{type: number}, {type: array, minItems: 1, items: {type: number}}]
            thermostat:
              oneOf:
                - {enum: [timescale, scaling, none]}
                - {type: array, minItems: 1, items: {enum: [timescale, scaling, none]}}
            seed:
              oneOf: [{type: integer}, {type: array, minItems: 1, items: {type: integer}}]
        run: {type: object}
