"""Stage 2, the demonstrations: the data model (views vs labels), defect injectors, the pool cache."""

from study.data.cache import cached_dataset
from study.data.defects import INJECTORS, PAPER_REGIMES, DefectParams, RegimeConfig, make_dataset
from study.data.demos import CLEAN, Dataset, DefectLabel, Demo, DemoView, LabelTable

__all__ = [
    "CLEAN",
    "INJECTORS",
    "PAPER_REGIMES",
    "Dataset",
    "DefectLabel",
    "DefectParams",
    "Demo",
    "DemoView",
    "LabelTable",
    "RegimeConfig",
    "cached_dataset",
    "make_dataset",
]
