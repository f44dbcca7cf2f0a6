"""An example curation metric from outside the study: the jerk of the end effector."""

from own_metric.jerk import Jerk

__all__ = ["Jerk"]
