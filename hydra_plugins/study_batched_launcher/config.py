"""The launcher's schema, `hydra/launcher/study_batched` (`conf/hydra/launcher/batched.yaml` sets it);
the sweeper's config is the file `conf/hydra/sweeper/study.yaml`."""

from dataclasses import dataclass, field

from hydra.core.config_store import ConfigStore


@dataclass
class SubmititConf:
    """What each group asks of a submitit executor (`executor=submitit_local|submitit_slurm`)."""

    partition: str | None = None  # Slurm partition (None: the cluster's default)
    account: str | None = None  # Slurm account (None: the user's default)
    timeout_min: int = 60  # a group's wall-time limit: 9 paper-scale policies train in about 3 CPU minutes
    cpus_per_task: int = 1  # every job trains on one thread
    mem_gb: int = 4  # a group holds a pool and 9 stacked policies, well under 1 GB
    array_parallelism: int = 64  # Slurm: groups running at once (local: n_jobs)


@dataclass
class BatchedLauncherConf:
    _target_: str = "hydra_plugins.study_batched_launcher.launcher.BatchedLauncher"
    n_jobs: int = 2  # worker processes, each running one group at a time
    group_size: int = 9  # at most this many policies in one stack
    executor: str = "loky"  # where groups run: loky (local processes), submitit_local, submitit_slurm
    submitit: SubmititConf = field(default_factory=SubmititConf)


ConfigStore.instance().store(
    group="hydra/launcher", name="study_batched", node=BatchedLauncherConf, provider="demo-audit"
)
