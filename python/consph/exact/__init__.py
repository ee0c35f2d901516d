"""Exact solutions the hydrodynamics is validated against:
:mod:`.riemann` (the Riemann problem, e.g. Sod's shock tube; Toro 2009) and
:mod:`.sedov` (the Sedov-Taylor blast wave; Sedov 1959, Kamm & Timmes 2007).
"""
