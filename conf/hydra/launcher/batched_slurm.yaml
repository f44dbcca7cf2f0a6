# The batched launcher on a Slurm cluster: each group of stacked jobs is one Slurm task, so a cluster
# runs groups in parallel with the folders, resume and results of the local launcher.
#   python -m study.run -m +experiment=robustness hydra/launcher=batched_slurm hydra.launcher.submitit.partition=cpu
defaults:
  - batched

executor: submitit_slurm
submitit:
  partition: null        # your cluster's partition (null: its default)
  account: null          # your account (null: your default)
  timeout_min: 60        # a paper-scale group of 9 trains in about 3 CPU minutes; an hour leaves room for slow nodes
  cpus_per_task: 1       # every job trains on one thread
  mem_gb: 4              # a group holds one pool and 9 stacked policies, well under 1 GB
  array_parallelism: 64  # groups running at once
