"""`hydra/sweeper=study`: Hydra's basic sweeper, less its second composing of every job, plus the
range checks of every job before the first one runs.

The basic sweeper composes each job's config to validate it, and the launcher then
composes it again to run it. The batched launcher composes every job of a batch
before it runs any, so a config that does not compose still fails the sweep before
any work and before any job folder exists: with it, the sweeper's pass is skipped and
each config is composed once per sweep. Any other launcher keeps the validation.

Composing checks types, not ranges (`seed=-1` composes; the schema's `__post_init__` refuses it
when the typed config is built). So before the first batch, every job of the whole sweep is built
as typed values once (each defaults tree composed once, as the launcher composes), and a sweep
with a value out of range is refused before any job runs, naming the job and the key: `seed=0,-1`
ran seed 0 and then refused seed -1. Each override value is typed in the first job that has it (a
severity grid of 175 jobs types 31), so the check costs a few seconds, not one typing per job; a pair of
values that is refused only together is still refused when its job is built.
"""

from __future__ import annotations

from collections.abc import Sequence

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from omegaconf import OmegaConf, open_dict


class StudySweeper(BasicSweeper):
    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        if self.batch_index == 1:  # the first batch: check every job the sweep will run
            self._check_ranges([job for jobs in self.overrides or [] for job in jobs])
        if getattr(self.launcher, "composes_before_running", False):
            return  # the launcher's own composing is the validation
        super().validate_batch_is_legal(batch)

    def _check_ranges(self, jobs: Sequence[Sequence[str]]) -> None:
        """Build each job's typed config; the first refused one stops the sweep before any job runs."""
        from hydra_plugins.study_batched_launcher.compose import SweepComposer  # with the plugin's imports

        assert self.hydra_context is not None and self.config is not None
        composer = SweepComposer(self.hydra_context, self.config)
        seen: set[str] = set()
        for num, overrides in enumerate(jobs):
            if seen.issuperset(overrides):
                continue  # each of its values was typed in an earlier job: a value out of range is found once
            seen.update(overrides)
            task = composer.compose(overrides)
            with open_dict(task):
                del task["hydra"]
            try:
                OmegaConf.to_object(task)
            except Exception as err:  # the schema's own message names the key and what is allowed
                line = " ".join(overrides)
                raise SystemExit(f"config rejected before any job ran: job #{num} ({line}): {err}") from None
