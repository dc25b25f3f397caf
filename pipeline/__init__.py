"""Imitation vs. reinforcement learning for navigation: a reproducible DVC pipeline.

Layers: pure library code (``pipeline.scenes``, ``pipeline.graph``, ``pipeline.nav``,
``pipeline.usv``) knows nothing of DVC, Hydra or file layout; ``pipeline.stages`` holds thin
shells that read ``params.yaml``, call the library and write outputs atomically.
"""

__version__ = "0.1.0"
