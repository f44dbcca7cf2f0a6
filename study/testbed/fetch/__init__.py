"""MuJoCo's Fetch pick-and-place (gymnasium-robotics) as a testbed; MuJoCo loads on first use."""

from study.testbed.fetch.config import FetchConfig
from study.testbed.fetch.env import FetchBatch, FetchState
from study.testbed.fetch.expert import FetchExpert, Phase
from study.testbed.fetch.testbed import FetchTestbed

__all__ = ["FetchBatch", "FetchConfig", "FetchExpert", "FetchState", "FetchTestbed", "Phase"]
