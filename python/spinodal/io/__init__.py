"""NetCDF files: atomic writes, the variables' schema, run files and provenance.

Initial-condition files are :mod:`spinodal.ic.files`; they use the same schema
(:mod:`spinodal.io.schema`) and writer (:mod:`spinodal.io.atomic`).
"""
