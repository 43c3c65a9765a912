"""``python -m htetran_opt``: the same as the ``htetran-opt`` command."""

import sys

from htetran_opt.cli.main import main

sys.exit(main())
