"""`python -m dmflab` — the same as the `dmflab` command."""

import sys

from .cli import main

sys.exit(main())
