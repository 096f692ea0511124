# conda alternative to `make` (kept in sync with pyproject.toml by tests/test_packaging.py)
name: sewnb
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - torch==2.13.0
      - -e .[notebooks,test]
