"""What makes a finished job "done": its hash must change with every input that can change its numbers."""

from __future__ import annotations

import importlib
import inspect
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from study import provenance
from study.learn import precision
from study.pipeline.fingerprint import job_code, job_hash


@pytest.fixture
def composed(compose):
    """A smoke-scale job's config."""
    return lambda *overrides: compose("scale=smoke", *overrides)


@pytest.fixture
def fresh_digests():
    """Code digests are cached per process; a test that edits source must see its edit."""
    provenance.code_digest.cache_clear()
    yield
    provenance.code_digest.cache_clear()


def test_the_hash_of_a_knn_job_follows_the_knn_module(monkeypatch, fresh_digests, composed) -> None:
    cfg = composed("metric=knn")
    assert "study.metrics.knn" in job_code(OmegaConf.to_container(cfg, resolve=True))
    before = job_hash(cfg)
    source = inspect.getsource

    def edited(obj):  # study/metrics/knn.py as if someone changed a line of it
        return source(obj) + ("\n# edited" if getattr(obj, "__name__", "") == "study.metrics.knn" else "")

    monkeypatch.setattr(inspect, "getsource", edited)
    provenance.code_digest.cache_clear()
    assert job_hash(cfg) != before
    assert job_hash(composed("metric=iforest")) == job_hash(composed("metric=iforest"))


def test_a_job_hash_follows_a_target_module_outside_the_package(
    tmp_path: Path, monkeypatch, fresh_digests, composed
) -> None:
    module = tmp_path / "my_scorer.py"
    module.write_text("class Scorer:\n    scale = 1.0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.import_module("my_scorer")
    cfg = composed("metric=length", "metric._target_=my_scorer.Scorer")
    before = job_hash(cfg)
    module.write_text("class Scorer:\n    scale = 2.0\n")
    importlib.reload(sys.modules["my_scorer"])
    provenance.code_digest.cache_clear()
    assert job_hash(cfg) != before
    monkeypatch.delitem(sys.modules, "my_scorer")


def test_a_target_that_does_not_import_is_named(fresh_digests, composed) -> None:
    with pytest.raises(ImportError, match="no_such_module.Scorer"):
        job_hash(composed("metric=length", "metric._target_=no_such_module.Scorer"))


def test_the_hash_keeps_the_precision_auto_resolves_to(monkeypatch, composed) -> None:
    cfg = composed("policy.precision=auto")
    monkeypatch.setattr(precision, "auto_precision", lambda: "bf16")
    fast_bf16 = job_hash(cfg)
    assert fast_bf16 == job_hash(composed("policy.precision=bf16"))
    monkeypatch.setattr(precision, "auto_precision", lambda: "fp32")
    slow_bf16 = job_hash(cfg)
    assert slow_bf16 == job_hash(composed("policy.precision=fp32")) != fast_bf16
