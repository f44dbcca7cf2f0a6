"""The plugins' schemas: `hydra/launcher/study_batched` (`conf/hydra/launcher/batched.yaml` sets it)
and `hydra/sweeper/study` (selected in `conf/config.yaml`)."""

from dataclasses import dataclass

from hydra._internal.core_plugins.basic_sweeper import BasicSweeperConf
from hydra.core.config_store import ConfigStore


@dataclass
class BatchedLauncherConf:
    _target_: str = "hydra_plugins.study_batched_launcher.launcher.BatchedLauncher"
    n_jobs: int = 2  # worker processes, each running one group at a time
    group_size: int = 9  # at most this many policies in one stack


ConfigStore.instance().store(
    group="hydra/launcher", name="study_batched", node=BatchedLauncherConf, provider="demo-audit"
)


@dataclass
class StudySweeperConf(BasicSweeperConf):
    _target_: str = "hydra_plugins.study_batched_launcher.sweeper.StudySweeper"


ConfigStore.instance().store(
    group="hydra/sweeper", name="study", node=StudySweeperConf, provider="demo-audit"
)
