"""``python -m armature.cli``."""

import sys

from armature.cli import main

sys.exit(main())
