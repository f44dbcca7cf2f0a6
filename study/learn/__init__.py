"""Stage 4, the downstream judge's learning: curation (keep, sample N) and the policy (behaviour
cloning, or the flow-matching `policy=diffusion`), its training loop and schedules. Running the
trained policy is the next stage, `study.evaluate`."""

from study.learn import flow  # noqa: F401  (registers the flow policy class beside the MLP)
from study.learn.policy import PolicyConfig

__all__ = ["PolicyConfig"]
