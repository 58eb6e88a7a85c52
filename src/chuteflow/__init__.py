"""chuteflow: contact dynamics of cohesive disks on a rough incline.

Subpackages
-----------
engine    contact-dynamics engine (SI units, numba kernels)
analysis  per-run measurements (the paper's normalisations)
model     the paper's continuum equations (dimensionless)
fits      global fits across runs
"""
from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("chuteflow")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"
