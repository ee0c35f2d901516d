#!/usr/bin/env python3
"""The accuracy-cost study of the consistency corrections.

The command line of :mod:`consph.studies.accuracy_cost` (see its doc, or --help); the code lives in
the consph package (python/consph, installed by scripts/setup).
"""

import sys

from consph.studies.accuracy_cost import main

if __name__ == "__main__":
    sys.exit(main())
