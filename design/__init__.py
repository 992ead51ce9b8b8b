"""Inverse design over the tunability chart (issue 44): from targets on the beam's figures to a cone angle and a
cord tension, ranked, with the interpolant's uncertainty, then run in YADE to show what was achieved.

    /usr/bin/python3.11 -m design --target E_app_MPa=150 --target loss_factor_min=0.08 [--fix bead.cone_angle_deg=40]

Floors: design reads the chart's results (sweep/chart.py) and runs a case as the sweeps do (sweep/case.py);
nothing below imports it.
"""
