# dask-jobqueue settings for slipcast campaigns on SLURM (see README.md beside this file)
jobqueue:
  slurm:
    queue: compute
    account: my-project
    cores: 32
    processes: 32          # one single-threaded dask worker per core: one YADE process each
    memory: 64GB
    walltime: "12:00:00"
    job-script-prologue:
      - export OMP_NUM_THREADS=1
      - export SLIPCAST_RUNS=/scratch/$USER/slipcast-runs
      - cd $HOME/slipcast
    scheduler-options:
      port: 8786
      dashboard-address: null
