"""``python -m smclab report|refresh``: see :mod:`smclab.cli`."""

from .cli import main

raise SystemExit(main())
