"""Accuracy against cost of the consistency corrections (`[sph] correction`).

For each kernel, correction and neighbour number n, measures

1. the accuracy on a glass: ``consph interpolate`` on one relaxed glass of
   N particles (a periodic unit box, made once by ``consph ic`` with
   ``initial_conditions.generator = "glass"`` at n = 64 and read back as a
   file IC for every case): RMS relative errors err_f and err_grad of a
   linear, a quadratic and a sine function and of their gradients, and
   sigma(M0);
2. the Sod L1 density error: ``problems/sod.toml`` at reduced size to
   t = 0.2, the last snapshot compared with the exact solution by
   consph.validation.sod; a run that fails (non-zero exit: unstable, or
   rejected) or times out is recorded as an empty cell and a note;
3. the cost of a step: a few global steps of ``problems/uniform_box.toml``
   (every particle active every step): seconds_per_step and
   pair_interactions are the means of ``wall_step`` and
   ``pair_interactions`` of diagnostics.csv over the steps >= 2 (steps 0
   and 1 warm up);
4. the cost of resolution at Zhu scaling: ``uniform_box`` with correction
   none and wendland_c4 for N in a sweep and n = 64 (N / N_min)^(1/2), N_min
   the smallest N of the sweep (8192 by default, so n = 64 (N/8192)^(1/2);
   quick mode starts at N = 2048 with n = 64 because wendland_c4 rejects
   n < 62), and the log-log least-squares exponents of seconds_per_step and
   pair_interactions against N. The pair count is proportional to N times
   the actual neighbour count (neighbours_mean), which on the random
   (Poisson) box is about n - 16 for wendland_c4, not n: so the pair
   exponent is 1.5 plus a bias that shrinks with n (about 1.6 in quick
   mode, 1.58 at full size); the summary also gives the exponents of
   neighbours_mean and of pair_interactions / (N neighbours_mean).

Writes into OUT:

- ``accuracy_cost.csv``: one row per kernel x correction x n x function,
  columns :data:`COLUMNS` (n_particles = the glass N, distribution = glass,
  an empty cell where a figure does not apply or was not measured);
- ``interpolation.csv``: the rows of ``consph interpolate`` as the binary
  wrote them (its distribution column says "file": the glass);
- ``resolution_cost.csv``: n_particles, n, seconds_per_step, pair_interactions;
- ``accuracy_cost.png``: error against seconds per step (log-log), one panel
  per error measure (err_grad of the sine function, sod_l1 when measured,
  sigma_m0), colour = correction, marker = n, filled = first kernel, and
  the Pareto front (points no other point beats in both time and error)
  ringed and joined by a step line;
- ``resolution_cost.png``: seconds per step against N with the fit;
- ``summary.txt`` (also printed): each correction's cost relative to none
  per kernel and n (ratios of seconds_per_step and of pair_interactions),
  the Pareto fronts, the exponents, and notes on failed runs, correction
  fallbacks and consistent Shepard iterations.

The CSVs are rewritten (to a temporary name, then renamed) after every
case, so an interrupted study leaves the cases done so far. Run
directories are kept in OUT/runs (the uniform_box snapshots are deleted
unless --keep-snapshots).

Examples (1 rank, 2 threads per binary call by default)::

    .venv/bin/python scripts/studies/accuracy_cost.py --out output/accuracy_cost
    .venv/bin/python scripts/studies/accuracy_cost.py --out /tmp/ac --quick   # ~1 min
    .venv/bin/python scripts/studies/accuracy_cost.py --out /tmp/ac --quick --sod \\
        --corrections none cspm --neighbours 64

The full study (2 kernels x 9 corrections x 3 n, glass N = 16384, Sod
N = 9216, box N = 32768, resolution up to N = 131072) is dominated by the
54 Sod runs, about half a minute each at n = 64 on 2 cores and more at
larger n: expect an hour or more. Quick mode (wendland_c4; none, shepard,
consistent_shepard, cspm, fpm, iad0, msph; n = 64, 100; glass N = 2048, box
N = 4096, resolution N = 2048 ... 8192; no Sod unless --sod) takes well
under a minute.

The package: :mod:`.measure` (constants, runs, fits), :mod:`.report` (texts,
plots), :mod:`.study` (:func:`study`, :func:`main`); every public name is
re-exported here.
"""

from .measure import (BOX_SCENE, COLUMNS, CORRECTIONS, FIRST_TIMED_STEP,  # noqa: F401
                      FULL, FUNCTIONS, GLASS_NEIGHBOURS, POU_SCENE, QUICK,
                      RESOLUTION_COLUMNS, RESOLUTION_KERNEL, RESOLUTION_N,
                      SHEPARD_ITERATION_CAP, SOD_SCENE, THREADS, accuracy_rows, as_n, cell,
                      cost_from_rows, fit_exponent, fit_power_law, fresh_run, glass_sets,
                      interpolate, make_glass, number, pareto_front, read_csv,
                      resolution_exponents, resolution_n, resolution_sweep, run_case,
                      short_error, sod_end_time, sod_l1, step_cost, tag, write_csv,
                      write_text)
from .report import (cost_table, measures, pareto_text, plot_accuracy_cost,  # noqa: F401
                     plot_resolution, summary_text)
from .study import main, study  # noqa: F401
