"""`python -m rdlnav.cli`: the `rdlnav` command."""

import sys

from rdlnav.cli import main

sys.exit(main())
