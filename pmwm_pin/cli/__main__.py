"""``python -m pmwm_pin.cli``: the ``pmwm`` command."""

import sys

from pmwm_pin.cli import main

sys.exit(main())
