"""The project's error hierarchy: every error a user can cause by a setting or an input file.

The stage CLI wrapper (:func:`pipeline.common.cli.cli`) reports any :class:`PipelineError` as one
line naming the file, key or option, and exits with status 2; anything else is a bug and keeps
its traceback.
"""


class PipelineError(ValueError):
    """A bad setting or input, reported in one line."""


class ConfigError(PipelineError):
    """A configuration value is missing or invalid; the message names the key."""


class InputError(PipelineError):
    """An input file breaks its contract; the message names the file and the field."""
