#!/usr/bin/env python3
"""The Poisson-summation error bound of Sigalotti et al. (2019) beside the
measured sigma(M0) and interpolation errors of glasses, lattices and random
sets (issue 19; docs/poisson_bound.md).

The command line of :mod:`consph.studies.convergence.poisson_bound` (see its doc, or --help).
"""

import sys

from consph.studies.convergence.poisson_bound import main

if __name__ == "__main__":
    sys.exit(main())
