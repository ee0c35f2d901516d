#!/usr/bin/env python3
"""Print the exact star state and wave positions of the Sod tube.

The command line of :mod:`consph.exact.riemann` (see its doc, or --help); the code lives in
the consph package (python/consph, installed by scripts/setup).
"""

import sys

from consph.exact.riemann import main

if __name__ == "__main__":
    sys.exit(main())
