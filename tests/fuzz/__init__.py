"""Fuzzing support shared by ``tests/test_fuzz_*.py`` and ``fuzz/run_atheris.py``.

- :mod:`fuzz.targets`: one target per reader — its seeds (real files from ``../shared/data``, big files
  cut to a head slice) and a ``check(data)`` that parses and accepts only a valid result or the reader's
  documented rejection error;
- :mod:`fuzz.harness`: the mutations (truncate, byte flips, swapped/duplicated/reversed lines, huge
  numbers, NaN, latin-1/UTF-16, CRLF, BOM, empty ...) and the bounded runner (time limit per input by
  SIGALRM, peak traced memory limit as a multiple of the input size).
"""
