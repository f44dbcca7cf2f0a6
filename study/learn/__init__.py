"""Stage 4, the downstream judge's learning: curation (keep, sample N) and behaviour cloning (the
policy, its training loop and schedules). Running the trained policy is the next stage,
`study.evaluate`."""

from study.learn.policy import PolicyConfig

__all__ = ["PolicyConfig"]
