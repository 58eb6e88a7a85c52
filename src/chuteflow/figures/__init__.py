"""Figures of Ma et al. (2026), one module ``figNN_<name>`` per paper figure, each with one
function ``plot(inputs, **options) -> matplotlib.figure.Figure``.

Figure code reads tables only (the per-run CSVs of chuteflow.analysis, tables/runs.csv,
tables/phase_diagram.csv and the fits of chuteflow.fits); it never re-derives a measurement. Model
curves are evaluated with chuteflow.model from fitted parameters. Missing data (e.g. no steady
Bo_g = 0 run in a small preset) gives a panel that says so. :mod:`.style` holds the journal sizes
and the common look; :func:`.style.save` writes the vector PDF and the PNG.
"""
