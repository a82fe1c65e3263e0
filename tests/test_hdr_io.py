"""HDR files: the .exr writer round-trips exactly, the .exr reader takes half and float from OpenEXR, and the
own Radiance RGBE reader agrees with another writer (imagecodecs' rgbe_encode, Walter's rgbe.c convention)
and with hand-made files (flat, run-length, bottom-up); bad files are one line."""

from __future__ import annotations

import numpy as np
import pytest

from raytracer.core import hdr_io
from raytracer.core.hdr_io import HdrError, parse_hdr, read_environment


def _write_exr(path, pixels):
    import OpenEXR

    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}, {"RGB": pixels}).write(
        str(path)
    )


def test_exr_output_round_trips_bit_for_bit(tmp_path):
    import OpenEXR

    from raytracer.core.image_io import write_image

    rng = np.random.default_rng(1)
    img = (rng.standard_normal((7, 11, 3)) * 1e3).astype(np.float32)
    img[0, 0] = (1e-30, 65504.0 * 10, 0.0)
    write_image(tmp_path / "a.exr", img)
    with OpenEXR.File(str(tmp_path / "a.exr")) as f:  # read by the library, not by our reader
        back = f.channels()["RGB"].pixels
    assert back.dtype == np.float32 and np.array_equal(back, img)
    assert not list(tmp_path.glob(".*tmp"))


@pytest.mark.parametrize("dtype", [np.float32, np.float16])
def test_exr_maps_read_half_and_float(tmp_path, dtype):
    rng = np.random.default_rng(2)
    img = rng.uniform(0, 50, (5, 9, 3)).astype(dtype)
    _write_exr(tmp_path / "m.exr", img)
    got = read_environment(tmp_path / "m.exr")
    assert got.dtype == np.float32 and np.array_equal(got, img.astype(np.float32))


def _imagecodecs():
    return pytest.importorskip("imagecodecs")


@pytest.mark.parametrize("width", [5, 64])  # 5: flat scanlines (under 8 wide), 64: new run-length scanlines
def test_hdr_reader_matches_another_writer(tmp_path, width):
    ic = _imagecodecs()
    rng = np.random.default_rng(3)
    img = np.exp(rng.uniform(-8, 8, (6, width, 3))).astype(np.float32)
    img[:, : width // 2] = img[0, 0]  # long runs, so the run-length coder makes runs
    data = bytes(ic.rgbe_encode(img))
    got = parse_hdr(data)
    # the other tool's own decoder is the truth for the texels the file holds
    assert np.array_equal(got, np.asarray(ic.rgbe_decode(data), np.float32))
    # and the file holds the input to RGBE's 8-bit mantissa (floor, in [2^7, 2^8)): within 2^-7 of the largest channel
    err = np.abs(got - img) / img.max(axis=2, keepdims=True)
    assert err.max() <= 2.0**-7
    if width >= 8:
        assert data[data.index(b"+X") + 6 : data.index(b"+X") + 8] == b"\x02\x02", "the file is run-length coded"


def _rle_file(rgbe: np.ndarray, orientation: bytes = b"-Y") -> bytes:
    """A new-RLE .hdr made by hand: every channel of every row as one run per equal stretch."""
    h, w, _ = rgbe.shape
    out = bytearray(b"#?RADIANCE\n# made by hand\nFORMAT=32-bit_rle_rgbe\nEXPOSURE=1.0\n\n")
    out += orientation + f" {h} +X {w}\n".encode()
    for row in rgbe:
        out += bytes([2, 2, w >> 8, w & 255])
        for c in range(4):
            ch, i = row[:, c], 0
            while i < w:
                j = i
                while j < w and ch[j] == ch[i] and j - i < 127:
                    j += 1
                if j - i >= 2:
                    out += bytes([128 + j - i, ch[i]])
                else:
                    out += bytes([1, ch[i]])
                    j = i + 1
                i = j
    return bytes(out)


def test_hdr_reader_decodes_by_the_format_and_flips_bottom_up_files():
    rgbe = np.zeros((3, 10, 4), np.uint8)
    rgbe[0] = (128, 64, 32, 129)  # 0.5 * 2, 0.25 * 2, 0.125 * 2 = (1, 0.5, 0.25)
    rgbe[1, :4] = (255, 0, 10, 136)  # m * 2^0
    rgbe[2] = (200, 100, 50, 0)  # e = 0: black whatever m says
    got = parse_hdr(_rle_file(rgbe))
    np.testing.assert_array_equal(got[0], np.tile([1.0, 0.5, 0.25], (10, 1)))
    np.testing.assert_array_equal(got[1, :4], np.tile([255.0, 0.0, 10.0], (4, 1)))
    assert not got[1, 4:].any() and not got[2].any()
    np.testing.assert_array_equal(parse_hdr(_rle_file(rgbe, b"+Y")), got[::-1])


def test_written_hdr_reads_back_within_rgbe_precision(tmp_path):
    img = np.array([[[10.0, 1.0, 0.1], [0.0, 0.0, 0.0], [1e4, 2e4, 3e4]]], np.float32)
    got = parse_hdr(hdr_io.write_hdr_bytes(img))
    assert got[0, 0, 0] == 10.0 and not got[0, 1].any()
    assert np.all(np.abs(got - img) <= img.max(axis=2, keepdims=True) * 2.0**-8)


@pytest.mark.parametrize(
    "name,content,needle",
    [
        ("a.hdr", None, "no such file"),
        ("a.png", b"\x89PNG\r\n\x1a\n....", "is a PNG, not an HDR image"),
        ("b.hdr", b"\x89PNG\r\n\x1a\n....", "is a PNG"),
        ("c.hdr", b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 1\n\0\0\0\0", "xyze"),
        ("d.hdr", b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 3\n" + b"\x80" * 20, "truncated"),
        ("e.hdr", b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n", "truncated"),
        ("f.hdr", b"#?RADIANCE\n\n-Y 1 +X 20000\n", "map limit of 16384 texels a side"),
        ("g.exr", b"v/1\x01" + b"\0" * 30, "cannot read the OpenEXR file"),
        ("h.jpg", b"\xff\xd8\xff\xe0", "is a JPEG"),
        ("i.tga", b"xx", "unknown map type"),
    ],
)
def test_bad_maps_are_one_line(tmp_path, name, content, needle):
    if content is not None:
        (tmp_path / name).write_bytes(content)
    with pytest.raises(HdrError, match=needle) as e:
        read_environment(tmp_path / name)
    assert "\n" not in str(e.value)


def test_nonfinite_and_negative_texels_are_counted_and_refused(tmp_path):
    img = np.ones((4, 4, 3), np.float32)
    img[0, 0, 0], img[1, 1, 2], img[2, 2] = np.nan, -1.0, np.inf
    _write_exr(tmp_path / "bad.exr", img)
    with pytest.raises(HdrError, match="3 texels are NaN, infinite or negative"):
        read_environment(tmp_path / "bad.exr")


@pytest.mark.gl
def test_cli_exr_output_is_the_npy_radiance_without_exposure(tmp_path):
    import OpenEXR

    from tests.test_cli import SMALL, run

    exr, npy = tmp_path / "a.exr", tmp_path / "a.npy"
    assert run("--output", str(exr), *SMALL, "--exposure", "3", "--tone-map", "aces").returncode == 0
    assert run("--output", str(npy), *SMALL).returncode == 0
    with OpenEXR.File(str(exr)) as f:
        assert np.array_equal(f.channels()["RGB"].pixels, np.load(npy))
