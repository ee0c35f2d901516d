#!/usr/bin/env python3
"""What a pair costs in a thin periodic slab against a cube, per stage.

The command line of :mod:`consph.studies.thin_slab` (see its doc, or --help); the code lives in
the consph package (python/consph, installed by scripts/setup).
"""

import sys

from consph.studies.thin_slab import main

if __name__ == "__main__":
    sys.exit(main())
