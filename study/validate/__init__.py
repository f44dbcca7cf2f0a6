"""The instrument check (`python -m study.validate`, `make validate`): is the downstream judge
trustworthy? For each gripper model x learner option: clean-demo success over training seeds
(mean, between-seed sd, binomial sd), how the failures end, and the success at 40%
contamination of each injector alone."""

from study.validate.grid import CHECK_CONDITIONS, cells, regime_of
from study.validate.summary import instrument_table

__all__ = ["CHECK_CONDITIONS", "cells", "instrument_table", "regime_of"]
