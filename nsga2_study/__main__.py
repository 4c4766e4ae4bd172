"""``python -m nsga2_study run --out DIR [options]`` (see :mod:`nsga2_study.run`)."""

from __future__ import annotations

import sys

from .run import main

if __name__ == "__main__":
    sys.exit(main())
