# The study's own launcher (hydra_plugins/study_batched_launcher): the policies of jobs that share a
# learner train in one stacked model, each job's folder and numbers as under any other launcher.
defaults:
  - study_batched

n_jobs: 2          # worker processes: this machine has 2 cores and every job runs on one thread
group_size: 9      # policies per stack: the 9 conditions of a (regime, seed); 3 to 9 train at the same speed
executor: loky     # where each group runs: loky (local workers), submitit_local, submitit_slurm (batched_slurm)
