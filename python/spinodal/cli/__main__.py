"""``python -m spinodal.cli``: the command line."""

import sys

from spinodal.cli.main import main

sys.exit(main())
