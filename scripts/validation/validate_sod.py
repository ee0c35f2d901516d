#!/usr/bin/env python3
"""Compare a Sod shock-tube snapshot with the exact Riemann solution.

The command line of :mod:`consph.validation.sod` (see its doc, or --help); the code lives in
the consph package (python/consph, installed by scripts/setup).
"""

import sys

from consph.validation.sod import main

if __name__ == "__main__":
    sys.exit(main())
