# Conda route for classrooms: `conda env create -f environment.yml && conda activate irb140`,
# then `pip install --no-deps -e .` in the repository. Versions match requirements.txt.
name: irb140
channels:
  - conda-forge
dependencies:
  - python=3.11
  - sympy=1.14.0
  - python-flint=0.9.0
  - numpy=2.4.6
  - scipy=1.17.1
  - matplotlib=3.11.2
  - ipyparallel=9.2.0
  - mpi4py=4.1.2
  - mpich=5.0.2
  - jupyterlab=4.6.7
  - ipywidgets=8.1.9
  - ipykernel=7.4.0
  - pytest=9.2.0
  - nbval=0.11.0
  - playwright=1.63.0
  - nbgrader=0.9.6
  - tqdm=4.70.1
  - defusedxml=0.7.1
  - pip
  - pip:
      - meshcat==0.3.2
