"""The CSV writer (cosim.outputs.time_series.write_table): the compiled row formatter (cosim/csv_rows.c)
and its fallback, numpy.savetxt, write the same bytes."""
import numpy as np
import pytest

from cosim.outputs import time_series

HEADER = '"time [s]","a [m]","b [1]"'
#: Values each formatted on a path of its own: zeros, nan, inf, subnormals, the extremes,
#: the bounds of the fixed notation, ties at the 11th digit (to even), values that round
#: up to the next power of ten, short decimals.
SPECIAL = [0.0, -0.0, np.nan, -np.nan, np.inf, -np.inf, 5e-324, -5e-324,
           2.2250738585072014e-308, -1.234567891e-308, 1.7976931348623157e308,
           -1.7976931348623157e308, 1e-18, 9.99999999e-19, 1e37, 9.99999999e36,
           1e-5, 1e-4, -9.99999999995e-5, 1e10, 9999999999.5, 9999999998.5, 1234567890.5,
           1234567891.5, 123456789.25, 0.1, -0.5, 1.0, 123456789012.0, 99999.999995]


def table(seed):
    """Rows of three: SPECIAL and random values: random bit patterns (every exponent),
    normals scaled by 10^-25 .. 10^44 (the compiled exact path and around its ends) and
    ties (the last row filled up from the first values)."""
    rng = np.random.default_rng(seed)
    ties = rng.integers(10**9, 10**10, 2000) + 0.5
    values = np.concatenate([
        SPECIAL,
        rng.integers(0, 2**64, 5000, dtype=np.uint64).view(np.float64),
        rng.standard_normal(20000) * 10.0 ** rng.integers(-25, 45, 20000),
        ties, np.nextafter(ties, 0.0), ties * 2.0 ** -rng.integers(1, 40, ties.size)])
    return np.resize(values, (-(-values.size // 3), 3))


def write(tmp_path, data, compiled):
    path = tmp_path / f"{'compiled' if compiled else 'numpy'}.csv"
    if compiled:
        assert time_series.csv_formatter() is not None, "cosim/csv_rows.so is not built"
        time_series.write_table(path, HEADER, data)
    else:
        time_series.write_table_numpy(path, HEADER, data)
    return path.read_bytes()


def test_the_compiled_writer_writes_numpys_bytes(tmp_path):
    data = table(seed=1)
    compiled = write(tmp_path, data, compiled=True)
    assert compiled == write(tmp_path, data, compiled=False)
    lines = compiled.decode().split("\n")
    assert lines[0] == HEADER and lines[-1] == ""
    assert lines[1] == "0,-0,nan"
    # every value as Python's '%.10g' formats it
    assert lines[1:-1] == [",".join("%.10g" % v for v in row) for row in data.tolist()]


def test_chunks_of_the_longest_values(tmp_path):
    """More rows than one call formats (CSV_CHUNK), each value as long as a value gets:
    the buffer bound CSV_VALUE_BYTES holds."""
    longest = -1.234567891e-308
    assert len("%.10g" % longest) + 1 == time_series.CSV_VALUE_BYTES
    data = np.full((2 * time_series.CSV_CHUNK + 7, 5), longest)
    data[time_series.CSV_CHUNK, 2] = 3.0
    compiled = write(tmp_path, data, compiled=True)
    assert compiled == write(tmp_path, data, compiled=False)
    assert compiled.count(b"\n") == data.shape[0] + 1


@pytest.mark.parametrize("shape", [(0, 3), (4, 0)])
def test_empty_data(tmp_path, shape):
    """No rows: the header alone; no columns: empty lines, as numpy writes them."""
    data = np.empty(shape)
    compiled = write(tmp_path, data, compiled=True)
    assert compiled == write(tmp_path, data, compiled=False)
    assert compiled == (HEADER + "\n" + "\n" * shape[0]).encode()


def test_without_the_library_numpy_writes(tmp_path, monkeypatch):
    """Where the library cannot be loaded (not built, another platform), write_table
    falls back to numpy.savetxt: the same bytes."""
    data = table(seed=2)
    expected = write(tmp_path, data, compiled=True)
    monkeypatch.setattr(time_series, "CSV_LIBRARY", tmp_path / "missing.so")
    assert time_series.csv_formatter() is None
    path = tmp_path / "fallback.csv"
    time_series.write_table(path, HEADER, data)
    assert path.read_bytes() == expected
