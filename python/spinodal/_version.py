"""The package version (one place; ``spinodal.__version__`` and the provenance read it)."""

__version__ = "0.1.0"
