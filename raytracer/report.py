"""`python -m raytracer.report`: the error-against-time report (raytracer/tools/report.py)."""

import sys

from .tools.report import main

if __name__ == "__main__":
    sys.exit(main())
