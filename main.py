"""Entry point: `python main.py` opens the window, `python main.py --output out.png` renders headless."""

import sys

from raytracer.cli import main

if __name__ == "__main__":
    sys.exit(main())
