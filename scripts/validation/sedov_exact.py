#!/usr/bin/env python3
"""Print the Sedov-Taylor constant xi, shock radius and profile.

The command line of :mod:`consph.exact.sedov` (see its doc, or --help); the code lives in
the consph package (python/consph, installed by scripts/setup).
"""

import sys

from consph.exact.sedov import main

if __name__ == "__main__":
    sys.exit(main())
