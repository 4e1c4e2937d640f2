"""The bridge to the compiled engine: parameters, state, identity and MPI ranks.

Nothing here imports :mod:`spinodal._engine` at package import, so that
``python -m spinodal.engine.identity`` answers even before the engine is built.
"""
