"""Contact-dynamics engine: rigid disks, Moreau–Jean time stepping, NLGS contact solver.

Modules: ``space`` (periodic box), ``partition`` (cell and Verlet lists), ``solver`` (the numba
kernels and the contact law), ``scene`` (grains and the stepping object), ``packing``
(deposition), ``regime`` (no flow / steady / accelerating), ``run`` (recording, checkpoints).
SI units per unit depth throughout.
"""
from .scene import ContactDynamics, Scene  # noqa: F401
