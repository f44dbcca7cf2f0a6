"""The launcher's schema, `hydra/launcher/study_batched` (`conf/hydra/launcher/batched.yaml` sets it);
the sweeper's config is the file `conf/hydra/sweeper/study.yaml`."""

from dataclasses import dataclass

from hydra.core.config_store import ConfigStore


@dataclass
class BatchedLauncherConf:
    _target_: str = "hydra_plugins.study_batched_launcher.launcher.BatchedLauncher"
    n_jobs: int = 2  # worker processes, each running one group at a time
    group_size: int = 9  # at most this many policies in one stack


ConfigStore.instance().store(
    group="hydra/launcher", name="study_batched", node=BatchedLauncherConf, provider="demo-audit"
)
