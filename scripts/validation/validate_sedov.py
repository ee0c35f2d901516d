#!/usr/bin/env python3
"""Compare a Sedov-Taylor blast snapshot with the similarity solution.

The command line of :mod:`consph.validation.sedov` (see its doc, or --help); the code lives in
the consph package (python/consph, installed by scripts/setup).
"""

import sys

from consph.validation.sedov import main

if __name__ == "__main__":
    sys.exit(main())
