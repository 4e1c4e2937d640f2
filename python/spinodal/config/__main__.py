"""``python -m spinodal.config``: the configuration reference (``docs/config.md``)."""

from spinodal.config.model import config_reference_markdown

print(config_reference_markdown(), end="")
