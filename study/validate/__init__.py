"""The instrument check (`python -m study.validate`, `make validate`): is the downstream judge
trustworthy? For each gripper model x learner option: clean-demo success over training seeds
(mean, between-seed sd, binomial sd), how the failures end, and the success at 40%
contamination of each injector alone."""

from study.validate.grid import CLEAN, CONDITIONS, Cell, cells, regime_of, run_cells
from study.validate.summary import expert_table, instrument_table

__all__ = [
    "CLEAN",
    "CONDITIONS",
    "Cell",
    "cells",
    "expert_table",
    "instrument_table",
    "regime_of",
    "run_cells",
]
