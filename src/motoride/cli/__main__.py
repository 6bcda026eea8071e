"""``python -m motoride.cli`` is the ``motoride`` command."""

import sys

from motoride.cli import main

sys.exit(main())
