"""Scene dumps in the AI2-THOR schema: contract, sources (thor, miniworld, grid) and encoders."""

from pipeline.scenes.contract import Scene, SceneError, read_scene, validate_scene, write_scene

__all__ = ["Scene", "SceneError", "read_scene", "validate_scene", "write_scene"]
