# The software of every job of the workflow, for `snakemake --sdm conda` (each rule has
# `conda: "../envs/chuteflow.yaml"`). Python 3.11 from conda-forge; chuteflow's run-time
# dependencies from PyPI at the versions of ../../environment-lock.txt (the tested set;
# tests/test_workflow_slurm.py checks that the two agree). chuteflow itself is installed by
# chuteflow.post-deploy.sh, which Snakemake runs once after creating the environment.
#
# Why the pins are listed here instead of `-r ../../environment-lock.txt`: Snakemake copies this
# file to .snakemake/conda/<hash>.yaml before `conda env create`, so a relative path would point
# into .snakemake/conda/; the lock file also holds `-e .` and Snakemake itself; and the
# environment's hash is that of this file's content, so only pins written here rebuild the
# environment when they change.
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - pip:
      - attrs==26.1.0
      - contourpy==1.3.3
      - cycler==0.12.1
      - fonttools==4.69.1
      - h5py==3.16.0
      - jsonschema==4.26.0
      - jsonschema-specifications==2025.9.1
      - kiwisolver==1.5.1
      - llvmlite==0.50.0
      - matplotlib==3.11.2
      - numba==0.68.1
      - numpy==2.4.6
      - packaging==25.0
      - pandas==3.1.2
      - pillow==13.0.0
      - pyparsing==3.3.3
      - python-dateutil==4.0.0
      - PyYAML==6.0.4
      - referencing==0.37.0
      - rpds-py==2026.9.1
      - scipy==1.17.1
      - setuptools
      - tqdm==4.70.1
      - typing_extensions==4.16.0
      - tzdata==2026.6
