#!/usr/bin/env python3
"""Validate self-gravity: Plummer sphere, polytrope, Evrard collapse.

The command line of :mod:`consph.validation.gravity` (see its doc, or --help); the code lives in
the consph package (python/consph, installed by scripts/setup).
"""

import sys

from consph.validation.gravity import main

if __name__ == "__main__":
    sys.exit(main())
