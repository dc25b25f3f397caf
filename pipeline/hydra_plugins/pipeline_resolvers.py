"""Registers the project's OmegaConf resolvers (:data:`pipeline.config.RESOLVERS`) when Hydra
scans its plugins: DVC's Hydra composition (``dvc exp run -S``) puts ``.dvc/config``'s
``hydra.plugins_path`` (this folder's parent) on ``sys.path`` and scans the ``hydra_plugins``
namespace package, so conf/'s ``${nav_train_plan:}`` resolves there as it does in
``python -m pipeline.config``. Holds no Hydra plugin class; importing it is all it does."""

from pipeline.config import register_resolvers

register_resolvers()
