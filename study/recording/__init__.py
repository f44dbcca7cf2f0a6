"""Side channel: one Rerun recording per job (entities, default blueprint, viewer)."""

from study.recording.stream import RerunConfig, write_recording

__all__ = ["RerunConfig", "write_recording"]
