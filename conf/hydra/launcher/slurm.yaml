# Slurm through hydra-submitit-launcher: python -m study.run -m hydra/launcher=slurm ...
# Each job needs one CPU and well under 1 GB; edit partition/account for your cluster.
defaults:
  - submitit_slurm

cpus_per_task: 1
mem_gb: 2
timeout_min: 30
array_parallelism: 64
