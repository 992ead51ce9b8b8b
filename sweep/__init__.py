"""Sweeps: a table of cases (one configuration per row) run as headless YADE
processes on Dask distributed, resumable, with one results.csv per table.

    /usr/bin/python3.11 -m sweep TABLE --out DIR [--workers N] [--scheduler ADDRESS] [--force]
    /usr/bin/python3.11 -m sweep.studies [--quick] --out runs/sweeps      (the seed's parametric studies)

table.py reads tables, case.py runs one case on a worker, runner.py drives
Dask, trends.py judges the seed's trends, report.py draws them.
"""
