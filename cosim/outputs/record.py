"""A run's record streamed to its files as the run goes (:class:`StreamedRecord`), so
that a run's memory does not grow with its length.

cosim.master.simulate hands the record over in chunks of RECORD_CHUNK rows; each goes
to the time series files and to the run's RunStats (cosim.outputs.stats), which keeps
what the summary and the plots need, and is then dropped. The files:

- ``timeseries.csv``: time first, quoted names with units, '%.10g' (cosim.results);
- ``timeseries.parquet`` (Apache Parquet; byte stream split and zstd): a float64 column per recorded variable,
  named as in the CSV without the unit, which is the field's metadata ``unit``; row
  groups of PARQUET_ROW_GROUP rows. pandas (``pandas.read_parquet``), polars
  (``polars.read_parquet``), MATLAB (``parquetread``) and Arrow read it. Needs pyarrow
  (the ``parquet`` extra: ``pip install -e ".[parquet]"``).
"""
import numpy as np

from cosim import results

#: The time series formats a run can write (run.py --timeseries): {name: files}.
TIMESERIES = {"csv": ("timeseries.csv",), "parquet": ("timeseries.parquet",),
              "both": ("timeseries.csv", "timeseries.parquet")}
#: Rows per row group of timeseries.parquet (8 chunks of the master: 55 MB of values
#: held at most; fewer, larger groups keep the file's footer small).
PARQUET_ROW_GROUP = 2 ** 16


def check_timeseries(name):
    """ValueError unless ``name`` is a format of TIMESERIES that can be written here
    (parquet: pyarrow importable)."""
    if name not in TIMESERIES:
        raise ValueError(f"time series format {name!r} is not one of {', '.join(TIMESERIES)}")
    if "timeseries.parquet" in TIMESERIES[name]:
        try:
            import pyarrow.parquet  # noqa: F401
        except ImportError:
            raise ValueError(f"--timeseries {name} needs pyarrow: pip install -e \".[parquet]\"")\
                from None


#: Bytes of each time series file per row of the record, about (the default run's files,
#: 105 columns: 1253 and 610 bytes a row), for check_space.
ROW_BYTES = {"timeseries.csv": 1260, "timeseries.parquet": 620}


def check_space(folder, rows, timeseries):
    """ValueError if the time series files of ``timeseries`` (a key of TIMESERIES, or
    None) for about ``rows`` rows would not fit in the free space of the file system of
    ``folder`` (or of its nearest existing parent)."""
    import shutil

    need = rows * sum(ROW_BYTES[name] for name in TIMESERIES.get(timeseries, ()))
    if not need:
        return
    place = folder
    while not place.exists():
        place = place.parent
    free = shutil.disk_usage(place).free
    if need > free:
        raise ValueError(f"the run's time series ({', '.join(TIMESERIES[timeseries])}) "
                         f"needs about {need / 2**30:.3g} GiB, more than the "
                         f"{free / 2**30:.3g} GiB free in {place}: write less "
                         "(--timeseries parquet, or --outputs summary) or raise --step")


class ParquetWriter:
    """timeseries.parquet written a block of rows at a time.

    Parameters
    ----------
    path : path-like
        The file, created (replaced).
    columns : list of str
        Column names.
    units : dict
        {column: unit}, stored as each field's metadata ``unit``.
    """

    def __init__(self, path, columns, units):
        import pyarrow as pa
        import pyarrow.parquet as pq

        self._pa = pa
        self._schema = pa.schema([pa.field(c, pa.float64(), metadata={"unit": units[c]})
                                  for c in columns])
        # float columns: byte stream split, no dictionary, then zstd (the default run:
        # 52.7 MB against 76.9 MB with the dictionary, 108 MB of CSV, in a third of the time)
        self._writer = pq.ParquetWriter(str(path), self._schema, compression="zstd",
                                        use_dictionary=False, use_byte_stream_split=True)
        self._held = []
        self._rows = 0

    def write(self, block):
        """Append the rows of ``block`` (2-D, columns in order)."""
        self._held.append(np.array(block))
        self._rows += len(block)
        if self._rows >= PARQUET_ROW_GROUP:
            self._flush()

    def _flush(self):
        if self._rows:
            data = np.concatenate(self._held)
            table = self._pa.Table.from_arrays(
                [self._pa.array(data[:, j]) for j in range(data.shape[1])], schema=self._schema)
            self._writer.write_table(table)
        self._held, self._rows = [], 0

    def close(self):
        self._flush()
        self._writer.close()


class StreamedRecord:
    """The record of a run written to ``folder``'s time series files (``timeseries``: a
    key of TIMESERIES, or None for none) as it comes, and gathered into the run's
    RunStats; a record for cosim.master.simulate (see cosim.master.KeptRecord): the
    Result gets ``stats`` and no ``data``."""

    data = None

    def __init__(self, folder, case, timeseries="csv"):
        self.folder = folder
        self.case = case
        self.files = TIMESERIES[timeseries] if timeseries else ()
        self.stats = None
        self._writers = []

    def open(self, columns, n_max, start, end):
        self.stats = results.new_stats(self.case, columns, n_max, start)
        units = results.column_units(columns) if self.files else None
        for name in self.files:
            path = self.folder / name
            if name.endswith(".csv"):
                self._writers.append(results.TableWriter(path, results.csv_header(columns,
                                                                                  units)))
            else:
                self._writers.append(ParquetWriter(path, columns, units))

    def write(self, block):
        for writer in self._writers:
            writer.write(block)
        self.stats.add(block)

    def close(self):
        writers, self._writers = self._writers, []
        for writer in writers:
            writer.close()
        if self.stats is not None:
            self.stats.finish()
