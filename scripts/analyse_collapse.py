#!/usr/bin/env python3
"""Analyse a protostellar collapse run: maps, dense gas, report (scripts/main_job runs it).

The command line of :mod:`consph.collapse` (see its doc, or --help); the code lives in
the consph package (python/consph, installed by scripts/setup).
"""

import sys

from consph.collapse import main

if __name__ == "__main__":
    sys.exit(main())
