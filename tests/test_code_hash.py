"""The code hash of a job follows a user's metric into its own package (issue 45, B): an edit to a helper
the metric imports re-keys the job, so a resume never keeps the AUROC of the old code."""

from __future__ import annotations

import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from study.pipeline.fingerprint import job_code
from study.provenance import installed_distribution

PACKAGE = "issue45_own_pkg"


@pytest.fixture
def own_package(tmp_path: Path) -> Iterator[Path]:
    """A user's package outside `study`: a metric module that imports a helper module."""
    root = tmp_path / PACKAGE
    root.mkdir()
    (root / "__init__.py").write_text("")
    (root / "helper.py").write_text("def weight() -> float:\n    return 1.0\n")
    (root / "metric.py").write_text(
        textwrap.dedent(f"""
        import numpy as np

        from {PACKAGE}.helper import weight


        class Jerk:
            name = "jerk"

            def score(self, views):
                return np.full(len(views), weight())
        """)
    )
    sys.path.insert(0, str(tmp_path))
    yield root
    sys.path.remove(str(tmp_path))
    for name in [n for n in sys.modules if n.split(".")[0] == PACKAGE]:
        del sys.modules[name]


def test_an_edit_to_the_helper_of_a_users_metric_changes_the_hash(own_package: Path) -> None:
    values = {"metric": {"_target_": f"{PACKAGE}.metric.Jerk"}}
    before = job_code(values, fresh=True)
    (own_package / "helper.py").write_text("def weight() -> float:\n    return 2.0  # edited\n")
    after = job_code(values, fresh=True)
    assert after[f"{PACKAGE}.metric"] != before[f"{PACKAGE}.metric"], "the helper's edit counts"
    assert after["study.pipeline.job"] == before["study.pipeline.job"], "the study's code did not change"


def test_a_third_party_distribution_counts_by_name_and_version() -> None:
    assert installed_distribution("numpy") == f"numpy=={np.__version__}"
    assert installed_distribution("study") is None, "the study counts by its source"
