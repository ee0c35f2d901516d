#!/usr/bin/env python3
"""What the decomposition sends and holds, by count, against ranks and N per rank.

The command line of :mod:`consph.studies.scaling_counts` (see its doc, or --help); the code lives in
the consph package (python/consph, installed by scripts/setup).
"""

import sys

from consph.studies.scaling_counts import main

if __name__ == "__main__":
    sys.exit(main())
