"""Side channel: one Rerun recording per job (entities, default blueprint, viewer)."""

from study.recording.stream import RerunConfig, application_id, write_recording
from study.recording.viewer import open_viewer

__all__ = ["RerunConfig", "application_id", "open_viewer", "write_recording"]
