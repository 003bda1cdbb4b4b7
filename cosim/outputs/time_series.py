"""A run's time series files: ``timeseries.csv`` (:class:`TableWriter`: time first,
quoted names with units, '%.10g', by a compiled row formatter) and
``timeseries.parquet`` (:class:`ParquetWriter`), each written a block of rows at a time
as the run goes (cosim.outputs.record), and the check that they fit on the disk.

- ``timeseries.parquet`` (Apache Parquet; byte stream split and zstd): a float64
  column per recorded variable, named as in the CSV without the unit, which is the
  field's metadata ``unit``; row groups of PARQUET_ROW_GROUP rows. pandas
  (``pandas.read_parquet``), polars (``polars.read_parquet``), MATLAB (``parquetread``)
  and Arrow read it. Needs pyarrow (the ``parquet`` extra: ``pip install -e ".[parquet]"``).
"""
import ctypes
import shutil
from pathlib import Path

import numpy as np


def column_units(columns, rover="planar"):
    """{column: unit} of recorded columns (``time`` and ``<instance>.<variable>``) of a run
    of ``rover`` (cosim.master.ROVERS): the unit of each variable in its FMU's model
    description (the built FMUs); a column the record numbers beyond the FMU's variables
    (the spatial record's ground under wheel i, ``terrain.height[i]``) has the unit of
    the FMU's first of them."""
    import re

    from fmpy import read_model_description

    from cosim import systems
    from cosim.build import ensure_fmu
    instances = systems.SYSTEMS[rover].instances
    units = {}
    for fmu in sorted(set(instances.values())):
        md = read_model_description(str(ensure_fmu(fmu)))
        units[fmu] = {v.name: v.unit for v in md.modelVariables}
    out = {"time": "s"}
    for column in columns[1:]:
        instance, _, variable = column.partition(".")
        known = units[instances[instance]]
        if variable not in known:
            variable = re.sub(r"\[\d+\]", "[1]", variable)
        out[column] = known[variable] or "1"
    return out


def csv_header(columns, units=None):
    """The CSV header: quoted names with their units in brackets, e.g.
    ``"rover.chassis.az [m/s2]"``; ``units``: column_units(columns), found when not
    given."""
    units = column_units(columns) if units is None else units
    return ",".join(f'"{c} [{units[c]}]"' for c in columns)


#: The compiled row formatter of write_table (cosim/csv_rows.c), built in place by
#: cosim.build.build_master.
CSV_LIBRARY = Path(__file__).with_name("csv_rows.so")
#: Rows formatted per call of the compiled formatter (a buffer of 1.8 MB at 99 columns).
CSV_CHUNK = 1024
#: Buffer bytes per value: the longest '%.10g' text of a double, "-1.234567891e-308"
#: (17 characters), and its separator.
CSV_VALUE_BYTES = 18


def csv_formatter():
    """``csv_rows`` of CSV_LIBRARY, loaded through ctypes.PyDLL (it calls the Python C
    API, so it runs holding the GIL, and an exception it sets is raised), or None where
    the library cannot be loaded (not built, another platform)."""
    try:
        function = ctypes.PyDLL(str(CSV_LIBRARY)).csv_rows
    except (OSError, AttributeError):
        return None
    function.restype = ctypes.c_ssize_t
    function.argtypes = (ctypes.c_void_p, ctypes.c_ssize_t, ctypes.c_ssize_t, ctypes.c_char_p)
    return function


def write_table_numpy(path, header, data):
    """The CSV of write_table by numpy.savetxt: ``header``, then the rows of ``data``
    with each value as Python's ``'%.10g' % value``, joined by commas."""
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.10g")


class TableWriter:
    """The CSV of write_table_numpy written a block of rows at a time (:meth:`write`),
    byte for byte, several times faster (benchmarks/bench_outputs.py).

    The compiled ``csv_rows`` (csv_formatter) formats CSV_CHUNK rows of a float64 array
    per call. numpy.savetxt formats each row with Python's ``%``, which formats a float
    by CPython's ``PyOS_double_to_string(value, 'g', 10, 0, NULL)`` (David Gay's
    correctly rounded dtoa); csv_rows computes the same correctly rounded digits (ties to
    even) with exact 128-bit integers and lays them out the same way, and passes the
    values outside that path's range (nan, inf, subnormals, below 1e-18, from 1e37) to
    PyOS_double_to_string itself. The file is opened as numpy opens it (text, the
    locale's encoding). Without the library, numpy.savetxt formats each block.

    Parameters
    ----------
    path : path-like
        The CSV file, created (replaced) with ``header`` as its first line.
    header : str
        The header line (without its newline).
    """

    def __init__(self, path, header):
        self._formatter = csv_formatter()
        self._buffer = None
        self._out = open(path, "w")
        self._out.write(header + "\n")

    def write(self, block):
        """Append the rows of ``block`` (2-D)."""
        if self._formatter is None:
            np.savetxt(self._out, block, delimiter=",", fmt="%.10g")
            return
        block = np.ascontiguousarray(block, dtype=np.float64)
        rows, cols = block.shape
        size = min(rows, CSV_CHUNK) * (cols * CSV_VALUE_BYTES + 1)
        if self._buffer is None or len(self._buffer) < size:
            self._buffer = ctypes.create_string_buffer(size)
        for start in range(0, rows, CSV_CHUNK):
            chunk = block[start:start + CSV_CHUNK]
            written = self._formatter(chunk.ctypes.data, len(chunk), cols, self._buffer)
            self._out.write(str(memoryview(self._buffer)[:written], "ascii"))

    def close(self):
        self._out.close()


def write_table(path, header, data):
    """The CSV of write_table_numpy, byte for byte, several times faster: a TableWriter
    of the whole of ``data``."""
    writer = TableWriter(path, header)
    try:
        writer.write(data)
    finally:
        writer.close()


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
    need = rows * sum(ROW_BYTES[name] for name in TIMESERIES.get(timeseries, ()))
    if not need:
        return
    place = folder
    while not place.exists():
        place = place.parent
    free = shutil.disk_usage(place).free
    if need > free:
        smaller = "" if timeseries == "parquet" else "--timeseries parquet, or "
        raise ValueError(f"the run's time series ({', '.join(TIMESERIES[timeseries])}) "
                         f"needs about {need / 2**30:.3g} GiB, more than the "
                         f"{free / 2**30:.3g} GiB free in {place}: write less "
                         f"({smaller}--outputs summary) or raise --step")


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
