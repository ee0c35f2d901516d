#!/usr/bin/env python3
"""Tree-gravity force errors against direct summation, per opening setting.

The command line of :mod:`consph.validation.gravity_accuracy` (see its doc, or --help); the code lives in
the consph package (python/consph, installed by scripts/setup).
"""

import sys

from consph.validation.gravity_accuracy import main

if __name__ == "__main__":
    sys.exit(main())
