"""PNG files of rendered images, written with zlib (:func:`write_png`).

The run's plots are drawn by matplotlib's Agg canvas; Pillow, which matplotlib's savefig
uses for PNG, picks one of the five PNG row filters for every row (its adaptive
filtering), and that took 36 to 65 ms of each of the run's four PNGs. Written here
without row filters (filter type 0 on every row) and as RGB where every pixel is opaque,
the same pixels take 7 to 18 ms, in files of about the same size (42 to 175 kB against
47 to 191 kB at zlib level 1; measured on the default run's figures).

Format: PNG specification (W3C, 2nd edition, ISO/IEC 15948): the signature, then the
IHDR, pHYs, tEXt, IDAT and IEND chunks, each as length, type, data and the CRC-32 of type
and data.
"""
import struct
import zlib

import numpy as np

SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: PNG colour types of 8-bit truecolour pixels, by channels per pixel.
COLOUR_TYPES = {3: 2, 4: 6}
#: Metres per inch: pHYs gives the resolution in pixels per metre.
INCH = 0.0254


def _chunk(kind, data):
    """One PNG chunk: length, type, data and the CRC-32 of type and data."""
    return (struct.pack(">I", len(data)) + kind + data
            + struct.pack(">I", zlib.crc32(kind + data)))


def png_bytes(pixels, dpi=None, text=None, level=6):
    """The PNG file of an image.

    Parameters
    ----------
    pixels : numpy.ndarray of uint8, shape (height, width, 4) or (height, width, 3)
        RGBA or RGB rows, top row first. RGBA pixels that are all opaque (alpha 255) are
        written as RGB: the same image, a quarter fewer bytes to compress.
    dpi : float, optional
        Resolution [dots per inch], written as the pHYs chunk [pixels per metre].
    text : dict of str to str, optional
        Latin-1 keywords and values, one tEXt chunk each (matplotlib writes "Software").
    level : int
        zlib compression level, 0 to 9.

    Returns
    -------
    bytes
    """
    pixels = np.asarray(pixels)
    if pixels.dtype != np.uint8 or pixels.ndim != 3 or pixels.shape[2] not in COLOUR_TYPES:
        raise ValueError(f"pixels of dtype {pixels.dtype} and shape {pixels.shape}: expected "
                         "uint8 of shape (height, width, 3 or 4)")
    if pixels.shape[2] == 4 and (pixels[..., 3] == 255).all():
        pixels = pixels[..., :3]
    height, width, channels = pixels.shape
    rows = np.zeros((height, 1 + width * channels), np.uint8)  # filter type 0 first
    rows[:, 1:] = pixels.reshape(height, width * channels)
    parts = [SIGNATURE, _chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8,
                                                    COLOUR_TYPES[channels], 0, 0, 0))]
    if dpi is not None:
        per_metre = round(dpi / INCH)
        parts.append(_chunk(b"pHYs", struct.pack(">IIB", per_metre, per_metre, 1)))
    for keyword, value in (text or {}).items():
        parts.append(_chunk(b"tEXt", keyword.encode("latin-1") + b"\0"
                            + value.encode("latin-1")))
    parts += [_chunk(b"IDAT", zlib.compress(rows.tobytes(), level)), _chunk(b"IEND", b"")]
    return b"".join(parts)


def write_png(path, pixels, dpi=None, text=None, level=6):
    """Write :func:`png_bytes` of ``pixels`` to ``path``; returns ``path``."""
    with open(path, "wb") as stream:
        stream.write(png_bytes(pixels, dpi, text, level))
    return path
