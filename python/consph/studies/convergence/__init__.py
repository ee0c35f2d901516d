"""The convergence study in the joint limit N -> inf, h -> 0, n -> inf (issue 19).

Smooth flows with known solutions (the Gresho-Chan vortex, a linear sound
wave) and the Sod tube, swept over N at fixed neighbour numbers and along
the Zhu, Hernquist & Li (2015) scaling n = n_ref (N / N_ref)^(1/2), with and
without the consistency corrections; the errors against N, H and wall time,
and the Poisson-summation error bound of Sigalotti et al. beside them.

Run it with ``scripts/studies/convergence.py`` (``--quick``: under two
minutes, the test suite's); it writes ``convergence.csv`` (one row per
case), ``summary.txt`` (the exponents, the issue's verdicts, the cheapest
series to a Gresho L1 of 0.02) and the plots ``convergence_n.png`` (error
against N) and ``convergence_cost.png`` (error against wall time). The
parts: :mod:`.cases` (problems, particle numbers, series), :mod:`.errors`
(the error measures against the exact solutions), :mod:`.measure` (one
run), :mod:`.fits` (exponents, cost to a target), :mod:`.report` (text and
plots), :mod:`.study` (the sweep and the command line) and
:mod:`.poisson_bound` (the Sigalotti et al. bound beside the measurements).
"""

from .study import main, study  # noqa: F401
