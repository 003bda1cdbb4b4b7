"""cosim.outputs.png_file: PNG files that Pillow decodes to the pixels written, and the run's
plots with the pixels, resolution and text of matplotlib's savefig."""
import io
import struct
import zlib

import numpy as np
import pytest
from PIL import Image

from cosim.outputs import run_plots, run_summary
from cosim.outputs.png_file import png_bytes, write_png


def chunks(data):
    """[(type, data)] of a PNG file, each chunk's CRC-32 checked here."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    found, at = [], 8
    while at < len(data):
        (length,) = struct.unpack(">I", data[at:at + 4])
        kind, body = data[at + 4:at + 8], data[at + 8:at + 8 + length]
        (crc,) = struct.unpack(">I", data[at + 8 + length:at + 12 + length])
        assert crc == zlib.crc32(kind + body), kind
        found.append((kind, body))
        at += 12 + length
    return found


@pytest.fixture
def pixels():
    return np.random.default_rng(3).integers(0, 256, size=(7, 5, 4), dtype=np.uint8)


def test_translucent_rgba_is_decoded_to_the_same_pixels(pixels):
    image = Image.open(io.BytesIO(png_bytes(pixels)))
    assert image.mode == "RGBA"
    assert np.array_equal(np.asarray(image), pixels)


def test_opaque_rgba_is_written_as_rgb_with_the_same_pixels(pixels):
    pixels[..., 3] = 255
    data = png_bytes(pixels, level=1)
    image = Image.open(io.BytesIO(data))
    assert image.mode == "RGB"
    assert np.array_equal(np.asarray(image), pixels[..., :3])
    assert chunks(data)[0] == (b"IHDR", struct.pack(">IIBBBBB", 5, 7, 8, 2, 0, 0, 0))


def test_rgb_resolution_and_text(tmp_path, pixels):
    rgb = np.ascontiguousarray(pixels[..., :3])
    path = write_png(tmp_path / "x.png", rgb, dpi=110, text={"Software": "test"})
    image = Image.open(path)
    assert np.array_equal(np.asarray(image), rgb)
    assert image.info["Software"] == "test"
    # 110 dpi = 4330.7 pixels per metre, written as 4331 (Pillow reads it back as dpi)
    assert dict(chunks(path.read_bytes()))[b"pHYs"] == struct.pack(">IIB", 4331, 4331, 1)
    assert image.info["dpi"] == pytest.approx((110, 110), abs=0.01)
    assert [kind for kind, _ in chunks(path.read_bytes())] == [
        b"IHDR", b"pHYs", b"tEXt", b"IDAT", b"IEND"]


@pytest.mark.parametrize("bad", [np.zeros((4, 4, 3), np.float64), np.zeros((4, 4), np.uint8),
                                 np.zeros((4, 4, 2), np.uint8)])
def test_other_arrays_are_refused(bad):
    with pytest.raises(ValueError, match="expected uint8 of shape"):
        png_bytes(bad)


def test_the_run_plots_have_the_pixels_and_metadata_of_savefig(tmp_path, monkeypatch):
    """write_plots' PNGs against matplotlib's own savefig of the same figures."""
    from test_results_plots import synthetic_result

    result = synthetic_result()
    figures = run_summary.summary(result)
    ours = run_plots.write_plots(result, figures, tmp_path)
    saved = {}

    def savefig(fig, path):
        saved[path.name] = path.with_suffix(".savefig.png")
        fig.savefig(saved[path.name])
        return path

    monkeypatch.setattr(run_plots, "_save", savefig)
    run_plots.write_plots(result, figures, tmp_path)
    for path in ours:
        mine, theirs = Image.open(path), Image.open(saved[path.name])
        assert theirs.mode == "RGBA" and mine.mode == "RGB"  # opaque figures
        assert np.array_equal(np.asarray(mine), np.asarray(theirs)[..., :3]), path.name
        assert mine.info == theirs.info  # dpi and Software
