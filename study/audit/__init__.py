"""Audits of users' own datasets: per-episode scores, keep-lists and exports (`python -m study.audit`).

`run_audit` (in `study.audit.job`) takes plain typed values; Hydra lives in `study.audit.app`.
The Python API (`from study import audit; audit.score(...)`) is `study.audit.api`, over the same code.
"""

from study.audit.api import keep, score, write_keep_lists, write_report

__all__ = ["keep", "score", "write_keep_lists", "write_report"]
