"""``python -m armature``."""

import sys

from armature.cli import main

sys.exit(main())
