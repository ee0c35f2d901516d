"""The convergence study in the joint limit N -> inf, h -> 0, n -> inf (issue 19).

Smooth flows with known solutions (the Gresho-Chan vortex, a linear sound
wave) and the Sod tube, swept over N at fixed neighbour numbers and along
the Zhu, Hernquist & Li (2015) scaling n = n_ref (N / N_ref)^(1/2), with and
without the consistency corrections; the errors against N, H and wall time,
and the Poisson-summation error bound of Sigalotti et al. beside them.
"""
