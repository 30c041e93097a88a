"""``python -m potcal``: the same as the ``potcal`` command (:mod:`potcal.cli`)."""
import sys

from .cli import main

sys.exit(main())
