"""python -m raytracer.farm: see raytracer/farm/cli.py."""

import sys

from .cli import main

sys.exit(main())
