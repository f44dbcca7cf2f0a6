"""Audits of users' own datasets: per-episode scores, keep-lists and exports (`python -m study.audit`).

`run_audit` (in `study.audit.job`) takes plain typed values; Hydra lives in `study.audit.app`.
"""
