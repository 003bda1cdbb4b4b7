"""A run's record streamed to its files as the run goes (:class:`StreamedRecord`), so
that a run's memory does not grow with its length.

cosim.master.simulate hands the record over in chunks of RECORD_CHUNK rows; each goes
to the time series files and to the run's RunStats (cosim.outputs.stats), which keeps
what the summary and the plots need, and is then dropped. The files,
``timeseries.csv`` and ``timeseries.parquet``, are cosim.outputs.time_series's.
"""
from cosim.outputs import run_summary, time_series


class StreamedRecord:
    """The record of a run written to ``folder``'s time series files (``timeseries``: a
    key of TIMESERIES, or None for none) as it comes, and gathered into the run's
    RunStats (with the plotted traces where ``plots``), with ``mounts.csv`` (time, then
    NAME.az and NAME.ax of each mount point [m/s2]) where the case names mount points
    and a time series is written; a record for
    cosim.master.simulate (see cosim.master.KeptRecord): the Result gets ``stats`` and
    no ``data``."""

    data = None

    def __init__(self, folder, case, timeseries="csv", plots=True):
        self.folder = folder
        self.case = case
        self.plots = plots
        self.files = time_series.TIMESERIES[timeseries] if timeseries else ()
        self.stats = None
        self._writers = []
        self._mounts = None  # mounts.csv's writer, where the case has mount points

    def open(self, columns, n_max, start, end):
        self.stats = run_summary.new_stats(self.case, columns, n_max, start, self.plots)
        units = time_series.column_units(columns, self.case.rover) if self.files else None
        env = self.stats.environment
        if env is not None and self.files:  # mounts.csv: the points' accelerations
            columns_of = env.columns()
            self._mount_columns = [0] + [columns.index(c) for _, c in columns_of]
            header = ",".join(['"time [s]"'] + [f'"{name}.{axis} [m/s2]"'
                                                for (name, axis), _ in columns_of])
            self._mounts = time_series.TableWriter(self.folder / "mounts.csv", header)
        for name in self.files:
            path = self.folder / name
            if name.endswith(".csv"):
                header = time_series.csv_header(columns, units)
                self._writers.append(time_series.TableWriter(path, header))
            else:
                self._writers.append(time_series.ParquetWriter(path, columns, units))

    def write(self, block):
        for writer in self._writers:
            writer.write(block)
        if self._mounts is not None:
            self._mounts.write(block[:, self._mount_columns])
        self.stats.add(block)

    def close(self):
        writers, self._writers = self._writers, []
        if self._mounts is not None:
            writers.append(self._mounts)
            self._mounts = None
        for writer in writers:
            writer.close()
        if self.stats is not None:
            self.stats.finish()
