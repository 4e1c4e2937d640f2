"""The ``spinodal`` command line (``python -m spinodal.cli``)."""
