#!/usr/bin/env python3
"""The partition-of-unity scaling: sigma(M0) against the neighbour number n.

The command line of :mod:`consph.studies.pou_scaling` (see its doc, or --help); the code lives in
the consph package (python/consph, installed by scripts/setup).
"""

import sys

from consph.studies.pou_scaling import main

if __name__ == "__main__":
    sys.exit(main())
