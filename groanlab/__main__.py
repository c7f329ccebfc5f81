"""``python -m groanlab`` runs the command line."""

import sys

from groanlab.cli import main

sys.exit(main())
