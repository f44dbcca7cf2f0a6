"""Jobs of one group that train on the same demos with the same seed train one policy between them."""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import torch

from study.pipeline import job as job_module
from study.pipeline.job import PreparedJob, prepare_job, train_jobs
from study.pipeline.run import build_spec


def _oracle_job(compose, tmp_path: Path) -> PreparedJob:  # noqa: ANN001
    cfg = compose("regime=structural", "metric=oracle", "scale=smoke", "seed=4", f"paths.outputs={tmp_path}")
    return prepare_job(build_spec(cfg, tmp_path / "oracle"))


def _renamed(job: PreparedJob, name: str, **spec_changes: object) -> PreparedJob:
    """The same prepared job under another metric's name (a detector that kept exactly its demos)."""
    spec = dataclasses.replace(job.spec, metric_name=name, **spec_changes)
    return dataclasses.replace(job, spec=spec)


def _weights(outcome) -> list[torch.Tensor]:  # noqa: ANN001
    return [p.detach().clone() for p in outcome.policy.net.parameters()]


def test_jobs_that_keep_the_same_demos_share_one_training_and_get_what_each_gets_alone(
    compose, tmp_path, monkeypatch
) -> None:  # noqa: ANN001
    oracle = _oracle_job(compose, tmp_path)
    twin = _renamed(oracle, "twin")
    other_seed = _renamed(oracle, "reseeded", seed=oracle.spec.seed + 1)
    other_pool = dataclasses.replace(  # the same ids in a pool of its own: not known to be the same demos
        _renamed(oracle, "copied_pool"),
        curated=dataclasses.replace(oracle.curated, dataset=copy.deepcopy(oracle.curated.dataset)),
    )
    stacks: list[int] = []
    real = job_module.train_policies

    def counting(demo_sets, config, seeds, on_progress=None):  # noqa: ANN001, ANN202
        stacks.append(len(demo_sets))
        return real(demo_sets, config, seeds, on_progress)

    monkeypatch.setattr(job_module, "train_policies", counting)
    done: list[int] = []
    together = train_jobs([oracle, twin, other_seed, other_pool], on_progress=done.append)
    assert stacks == [3]  # the twin rode on the oracle's policy; another seed or pool trains its own
    assert together[0] is together[1] and together[2] is not together[0] and together[3] is not together[0]
    assert sum(done) == 4 * oracle.spec.policy.steps  # the progress bar of the group still fills

    alone = train_jobs([twin])[0]
    assert np.array_equal(alone.losses, together[1].losses)
    for a, b in zip(_weights(alone), _weights(together[1]), strict=True):
        assert torch.equal(a, b)
    assert np.array_equal(
        together[3].losses, together[0].losses
    )  # the copied pool: same numbers, trained again
