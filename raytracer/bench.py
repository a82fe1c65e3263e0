"""`python -m raytracer.bench`: the benchmark (raytracer/tools/bench.py)."""

import sys

from .tools.bench import main

if __name__ == "__main__":
    sys.exit(main())
