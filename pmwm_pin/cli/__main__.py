"""``python -m pmwm_pin.cli``: the ``pmwm`` command."""

import sys

from . import main

sys.exit(main())
