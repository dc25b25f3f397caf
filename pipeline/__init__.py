"""Imitation vs. reinforcement learning for navigation: a reproducible DVC pipeline.

Layers: library code (``pipeline.common``, ``pipeline.scenes``, ``pipeline.nav``,
``pipeline.usv``) knows nothing of DVC or Hydra; the paths that several stages share are named
once, in ``pipeline.common.layout``. ``pipeline.stages`` holds one thin shell per stage that reads
``params.yaml``, calls the library and writes outputs atomically; no stage imports another.
"""

__version__ = "0.1.0"
