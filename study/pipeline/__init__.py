"""Stage 5, orchestration: the config schema, one job, the Hydra entry point, aggregation.

Import `study.pipeline.job` for `run_job` without Hydra; `study.pipeline.run` is the edge.
"""
