"""One run from a configuration and initial conditions.

:mod:`~spinodal.run.simulation` (the engine built from a configuration), the
:mod:`~spinodal.run.driver` (the run loop), its :mod:`~spinodal.run.checkpoint` and
:mod:`~spinodal.run.record`, the output-path guard (:mod:`~spinodal.run.outputs`) and the
study's grid of runs (:mod:`~spinodal.run.grid`).

``spinodal.run`` is also the public function that runs one scene: once any module of this
package is imported, Python binds the name ``spinodal.run`` to this package, so the
package itself is callable (``spinodal.run(config, ic, out)`` is
:func:`spinodal.run.driver.run`) rather than a function that the import would hide.
"""

from __future__ import annotations

import sys
import types
from pathlib import Path
from typing import Any


class _RunPackage(types.ModuleType):
    def __call__(self, *args: Any, **kwargs: Any) -> Path:
        """Run one scene to t_max and write its run file (:func:`spinodal.run.driver.run`)."""
        from spinodal.run.driver import run

        return run(*args, **kwargs)


sys.modules[__name__].__class__ = _RunPackage
