"""Initial conditions: the particles (:mod:`~spinodal.ic.conditions`), their files and
checks, relaxed glasses and the initial density noise.
"""
