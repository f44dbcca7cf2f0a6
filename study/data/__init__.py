"""Stage 2, the demonstrations: the data model (views vs labels), defect injectors, the pool cache."""

from study.data.defects import PAPER_REGIMES
from study.data.demos import CLEAN

__all__ = ["CLEAN", "PAPER_REGIMES"]
