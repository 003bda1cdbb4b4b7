"""What a run writes: its record as it streams (record, stats), the summary figures
(run_summary), the time series files (time_series), the plots (run_plots, drawn in the
processes of plot_process, written by png_file) and the folders and files written whole
or not at all (staging).

This module imports nothing but the standard library (cosim/run.py starts the plots'
process before its own imports, and plot_process takes the PNGs' names from here).
"""

#: The PNGs of a run, in the groups that cosim.outputs.plot_process.PlotProcess draws in
#: parallel (each group about 0.6 s on this machine).
PLOT_GROUPS = (("acceleration.png", "forces.png"), ("spectrum.png", "profile.png"))
PLOTS = tuple(name for group in PLOT_GROUPS for name in group)
