#!/usr/bin/env python3
"""The convergence study in the joint limit (issue 19): error against N and
against wall time on the Gresho vortex, a sound wave and Sod.

The command line of :mod:`consph.studies.convergence` (see its doc, or --help); the code lives in
the consph package (python/consph, installed by scripts/setup).
"""

import sys

from consph.studies.convergence import main

if __name__ == "__main__":
    sys.exit(main())
