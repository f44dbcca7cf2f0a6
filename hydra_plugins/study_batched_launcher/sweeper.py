"""`hydra/sweeper=study`: Hydra's basic sweeper, less its second composing of every job.

The basic sweeper composes each job's config to validate it, and the launcher then
composes it again to run it. The batched launcher composes every job of a batch
before it runs any, so a config that does not compose still fails the sweep before
any work and before any job folder exists: with it, the sweeper's pass is skipped and
each config is composed once per sweep. Any other launcher keeps the validation.
"""

from __future__ import annotations

from collections.abc import Sequence

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper


class StudySweeper(BasicSweeper):
    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        if getattr(self.launcher, "composes_before_running", False):
            return  # the launcher's own composing is the validation
        super().validate_batch_is_legal(batch)
