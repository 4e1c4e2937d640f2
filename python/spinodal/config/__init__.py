"""Run configuration: the pydantic models (:mod:`spinodal.config.model`) and their
texts (:mod:`spinodal.config.text`); ``python -m spinodal.config`` prints ``docs/config.md``.
"""
