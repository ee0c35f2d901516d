"""The studies: :mod:`.accuracy_cost` (error against cost over kernels,
corrections and neighbour numbers), and :mod:`.pou_scaling` (the
partition of unity against n). Each has a ``main`` that the entry points under
scripts/studies/ call.
"""
