"""The discrepancy workflow: where simulation and measurement disagree, which
missing effect explains it, and how much adding it closes the gap.

    /usr/bin/python3.11 -m discrepancy --measured DIR --out OUT [--config BASE.toml] [--effects a,b,...]
                                       [--max-runs N] [--resolution fast|default|fine]

measured.py reads the measured folders, features.py compares, effects/ is the
library of candidates (one file each), model.py runs the model (cached, on
Dask), workflow.py calibrates, ranks and names, report.py shows it.
"""
