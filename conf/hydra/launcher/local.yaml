# Jobs as local subprocesses through submitit (how the Slurm path is tested here).
defaults:
  - submitit_local

cpus_per_task: 1
mem_gb: 2
timeout_min: 30
