# The paper's full study (Puetz & Nielaba, PRE 94, 022616, 2016): N = 1e5, N_ngb = 250,
# dt_max = 5e-4, t_max = 50, kappa0 = 0.05; 40 runs. Meant for a cluster:
#   snakemake --workflow-profile workflow/profiles/slurm --configfile config/paper.yaml
# Every key is documented in config/README.md.

resolution:
  n_particles: 100000
  n_ngb: 250
  dt_max: 5.0e-4
  t_max: 50.0

grid:
  T0: [0.6, 0.7, 0.8, 0.9, 1.0]
  tau: [1.0e-4, 1.0e-3, 1.0e-2, 1.0e-1, 1.0, 10.0]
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
    times: [0.2, 0.4, 0.6, 0.8, 1.0, 1.5, 3.0]

figures:
  T0: 0.8

threads:
  glass: 8
  run: 8                 # the SLURM profile raises these per rule

mpi:                     # every run an MPI job: ranks x threads cores (docs/mpi.md)
  ranks: 4
  launcher: srun --mpi=pmix   # inside the SLURM job; locally e.g. mpirun

accuracy:                # target `accuracy` only (not part of the study)
  budget: small          # full: about 45 + 20 min of two cores
  jobs: 2
  cost: wall_s

run: {}
overrides: []
