"""``report(DIR)``: one self-contained ``report.html`` of any output directory (run, compare, sweep, identify,
replay-log, tune, ablate), found by its files.

The page holds the scenario (its notes and the resolved TOML) and the run settings, the metrics as tables (a set
of runs as one sortable table), interactive plotly plots (zoom, hover, toggle traces) and the robot's animation
as an embedded GIF. plotly.js is inlined: the file opens offline, from disk, on a machine with no network.
"""

from neurotrack.workflows.report.write import report, write_report

__all__ = ["report", "write_report"]
