"""sensor_msgs/Image and CompressedImage -> numpy: encodings, row padding, the endianness flag, JPEG and PNG
decoding, and refusals."""

from __future__ import annotations

import array
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from aruco_tracker.image_conversion import (
    CompressedFormat,
    ImageFormatError,
    array_to_image,
    compressed_to_array,
    decoded_encoding,
    image_to_array,
    image_to_gray,
    parse_compressed_format,
)


def message(**fields):
    return SimpleNamespace(**fields)


def fields_message(pixels, encoding, row_padding=0):
    fields = array_to_image(pixels, encoding, row_padding)
    return message(
        height=fields.height,
        width=fields.width,
        encoding=fields.encoding,
        is_bigendian=fields.is_bigendian,
        step=fields.step,
        data=fields.data,
    )


@pytest.mark.parametrize(("encoding", "channels"), [("mono8", 1), ("bgr8", 3), ("rgb8", 3), ("bgra8", 4)])
def test_padded_rows_round_trip_for_every_supported_encoding(encoding, channels):
    rng = np.random.default_rng(3)
    shape = (5, 7) if channels == 1 else (5, 7, channels)
    pixels = rng.integers(0, 256, shape, dtype=np.uint8)
    converted = image_to_array(fields_message(pixels, encoding, row_padding=3))
    np.testing.assert_array_equal(converted, pixels)


def test_rclpy_style_array_data_is_accepted():
    pixels = np.arange(12, dtype=np.uint8).reshape(3, 4)
    image = message(
        height=3, width=4, encoding="mono8", is_bigendian=0, step=4, data=array.array("B", pixels.ravel())
    )
    np.testing.assert_array_equal(image_to_array(image), pixels)


def test_big_endian_flag_does_not_change_eight_bit_pixels():
    pixels = np.arange(24, dtype=np.uint8).reshape(2, 4, 3)
    image = fields_message(pixels, "bgr8")
    image.is_bigendian = 1
    np.testing.assert_array_equal(image_to_array(image), pixels)


def test_colour_is_converted_to_grey_with_the_channel_order_honoured():
    red = np.zeros((2, 2, 3), np.uint8)
    red[..., 0] = 255  # red in rgb8, blue in bgr8
    as_rgb = image_to_gray(fields_message(red, "rgb8"))
    as_bgr = image_to_gray(fields_message(red, "bgr8"))
    assert as_rgb[0, 0] > as_bgr[0, 0]  # luma weighs red (0.299) above blue (0.114)


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"encoding": "16UC1"}, "not supported"),
        ({"encoding": "yuv422"}, "not supported"),
        ({"step": 3}, "step"),
        ({"data": b"\x00" * 5}, "data has 5 bytes"),
        ({"height": 0}, "size"),
        ({"is_bigendian": 7}, "is_bigendian"),
    ],
)
def test_malformed_images_are_refused_with_the_field_named(change, words):
    image = fields_message(np.zeros((4, 4), np.uint8), "mono8")
    for key, value in change.items():
        setattr(image, key, value)
    with pytest.raises(ImageFormatError, match=words):
        image_to_array(image)


def test_array_of_the_wrong_shape_is_refused_for_an_encoding():
    with pytest.raises(ImageFormatError, match="does not match 'bgr8'"):
        array_to_image(np.zeros((4, 4), np.uint8), "bgr8")


# -- sensor_msgs/CompressedImage ----------------------------------------------------------------------------


def encoded(pixels: np.ndarray, extension: str, *params: int) -> bytes:
    ok, buffer = cv2.imencode(extension, pixels, list(params))
    assert ok
    return buffer.tobytes()


def noise(shape, seed=5) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, shape, dtype=np.uint8)


@pytest.mark.parametrize(
    ("format", "shape"),
    [
        ("png", (31, 47)),
        ("png", (31, 47, 3)),
        ("mono8; png compressed ", (31, 47)),  # compressed_image_transport's mono PNG: no data encoding
        ("8UC1; png compressed mono8", (31, 47)),
        ("bgr8; png compressed bgr8", (31, 47, 3)),
        ("rgb8; png compressed bgr8", (31, 47, 3)),  # the publisher converted rgb8 to bgr8 before encoding
        ("bgra8; png compressed bgr8", (31, 47, 3)),
    ],
)
def test_png_round_trip_is_bit_exact(format, shape):
    pixels = noise(shape)
    decoded = compressed_to_array(format, encoded(pixels, ".png"))
    assert decoded.dtype == np.uint8 and decoded.flags.c_contiguous
    np.testing.assert_array_equal(decoded, pixels)
    assert decoded_encoding(decoded) == ("mono8" if len(shape) == 2 else "bgr8")


def test_rgb_ordered_compressed_data_comes_out_bgr():
    """'... compressed rgb8': the stream holds R, G, B where OpenCV expects B, G, R; the decoder swaps."""
    rgb = noise((8, 9, 3))
    decoded = compressed_to_array("rgb8; png compressed rgb8", encoded(rgb, ".png"))
    np.testing.assert_array_equal(decoded, rgb[:, :, ::-1])


def test_rclpy_style_array_data_is_decoded():
    pixels = noise((6, 5))
    data = array.array("B", encoded(pixels, ".png"))
    np.testing.assert_array_equal(compressed_to_array("png", data), pixels)


@pytest.mark.parametrize(
    ("format", "colour"),
    [
        ("jpeg", False),
        ("JPEG", False),
        ("jpg", True),
        ("mono8; jpeg compressed mono8", False),
        ("mono8; jpeg compressed ", False),  # older compressed_image_transport
        ("bgr8; jpeg compressed bgr8", True),
        ("rgb8; jpeg compressed bgr8", True),
    ],
)
def test_jpeg_decodes_to_the_size_and_channels_of_the_image(renderer, format, colour):
    grey = renderer.render(0.2, -0.1)
    pixels = np.dstack([grey, grey // 2, 255 - grey]) if colour else grey
    decoded = compressed_to_array(format, encoded(pixels, ".jpg", cv2.IMWRITE_JPEG_QUALITY, 95))
    assert decoded.shape == pixels.shape and decoded.dtype == np.uint8
    # lossy, but close at quality 95 (measured: mean error 1.2 grey levels mono, 2.3 colour, where chroma
    # subsampling blurs the saturated marker edges), and in the stream's channel order: a B/R swap would move
    # the first channel's mean by ~100 levels
    assert np.abs(decoded.astype(int) - pixels).mean() < 3.0
    channels = 3 if colour else 1
    np.testing.assert_allclose(
        decoded.reshape(-1, channels).mean(axis=0), pixels.reshape(-1, channels).mean(axis=0), atol=0.5
    )


@pytest.mark.parametrize(
    ("format", "expected"),
    [
        ("jpeg", CompressedFormat("jpeg", None, None)),
        (" png ", CompressedFormat("png", None, None)),
        ("bgr8; jpeg compressed bgr8", CompressedFormat("jpeg", "bgr8", "bgr8")),
        ("rgba8; png compressed bgr8", CompressedFormat("png", "rgba8", "bgr8")),
        ("mono8; png compressed ", CompressedFormat("png", "mono8", "mono8")),
        ("rgb8; png compressed rgb8", CompressedFormat("png", "rgb8", "rgb8")),
    ],
)
def test_formats_name_the_codec_and_encodings(format, expected):
    assert parse_compressed_format(format) == expected


@pytest.mark.parametrize(
    ("format", "words"),
    [
        ("", "format '' is not supported; expected 'jpeg', 'png'"),
        ("tiff", "format 'tiff' is not supported"),
        ("bgr8; tiff compressed bgr8", "format 'bgr8; tiff compressed bgr8' is not supported"),
        ("bgr8; jpeg", "is not supported; expected"),
        ("16UC1; compressedDepth png", "compressedDepth"),
        ("mono16; png compressed ", "names the encoding 'mono16', which is not supported"),
        ("yuv422; jpeg compressed bgr8", "names the encoding 'yuv422'"),
        ("bgr8; jpeg compressed yuv422", "compressed data's encoding 'yuv422', which is not supported"),
        ("bgr8; jpeg compressed ", "names no encoding for the compressed data of 'bgr8'"),
        ("mono8; jpeg compressed bgr8", "inconsistent: 'mono8' has 1 channel"),
        ("rgb8; png compressed mono8", "inconsistent: 'rgb8' has 3 channel"),
    ],
)
def test_unsupported_formats_are_refused_with_what_was_expected(format, words):
    data = encoded(np.zeros((4, 4), np.uint8), ".png")
    with pytest.raises(ImageFormatError, match=words):
        compressed_to_array(format, data)


def test_empty_data_is_refused():
    with pytest.raises(ImageFormatError, match="compressed image data is empty; expected a JPEG stream"):
        compressed_to_array("bgr8; jpeg compressed bgr8", b"")


@pytest.mark.parametrize(("format", "extension"), [("png", ".png"), ("jpeg", ".jpg")])
def test_truncated_streams_are_refused_as_undecodable(format, extension):
    data = encoded(noise((64, 64)), extension)
    with pytest.raises(ImageFormatError, match=r"did not decode as (PNG|JPEG): truncated or corrupt"):
        compressed_to_array(format, data[: len(data) // 2])


def test_bytes_of_no_image_are_refused_with_their_first_bytes():
    with pytest.raises(ImageFormatError, match="names JPEG but the data is bytes starting 67 61 72"):
        compressed_to_array("jpeg", b"garbage, not an image")


def test_a_stream_of_another_codec_than_the_format_names_is_refused():
    data = encoded(np.zeros((4, 4), np.uint8), ".png")
    with pytest.raises(ImageFormatError, match="names JPEG but the data is a PNG stream"):
        compressed_to_array("mono8; jpeg compressed mono8", data)


@pytest.mark.parametrize(
    ("format", "shape", "words"),
    [
        (
            "bgr8; png compressed bgr8",
            (4, 4),
            r"names bgr8 data \(3 channel\(s\)\) but the decoded PNG image has 1",
        ),
        (
            "mono8; png compressed mono8",
            (4, 4, 3),
            r"names mono8 data \(1 channel\(s\)\) but the decoded PNG",
        ),
        ("mono8; png compressed ", (4, 4, 3), "names mono8 data"),
        ("png", (4, 4, 4), r"has 4 channels; expected 1 \(mono8\) or 3 \(bgr8\)"),
    ],
)
def test_a_decoded_image_with_other_channels_than_the_format_names_is_refused(format, shape, words):
    with pytest.raises(ImageFormatError, match=words):
        compressed_to_array(format, encoded(noise(shape), ".png"))


def test_sixteen_bit_streams_are_refused():
    deep = np.full((4, 4), 1000, np.uint16)
    with pytest.raises(ImageFormatError, match="uint16 pixels; expected 8 bits per channel"):
        compressed_to_array("png", encoded(deep, ".png"))
