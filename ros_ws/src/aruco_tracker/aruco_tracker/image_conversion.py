"""sensor_msgs/Image and sensor_msgs/CompressedImage -> numpy, without ROS (cv_bridge is not available from
PyPI).

The Image functions take the message's fields (any object with ``encoding``, ``height``, ``width``, ``step``,
``is_bigendian`` and ``data`` works, so a real ``sensor_msgs.msg.Image`` does), honour the row padding given
by ``step`` and refuse anything they cannot interpret with an ``ImageFormatError`` naming the field and what
was expected. Only 8-bit encodings are supported, so ``is_bigendian`` changes nothing for the pixel values; it
is still validated (0 or 1) because a corrupt flag is a sign of a corrupt message.

``compressed_to_array`` decodes a CompressedImage's ``format`` and ``data`` (image_transport's ``compressed``
transport) with ``cv2.imdecode``: the bare formats camera drivers write ("jpeg", "png") and
compressed_image_transport's "<encoding>; <codec> compressed <encoding>" ("bgr8; jpeg compressed bgr8",
"mono8; png compressed "), 8-bit only. It refuses, with an ``ImageFormatError`` naming what is wrong and what
was expected, empty data, bytes of another codec than the format names, bytes that do not decode, formats it
does not support and a decoded image whose channels are not those the format names.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

#: channels per pixel of each supported encoding (all 8 bits per channel)
CHANNELS = {"mono8": 1, "8UC1": 1, "bgr8": 3, "rgb8": 3, "bgra8": 4, "rgba8": 4}
SUPPORTED_ENCODINGS = tuple(CHANNELS)
#: refuse absurd sizes before allocating anything (a 16k x 16k image is already far beyond any camera here)
MAX_SIDE = 16384


class ImageFormatError(ValueError):
    """An image message that cannot be converted: the message says which field is wrong and what was
    expected."""


@dataclass(frozen=True)
class ImageFields:
    """The fields of a sensor_msgs/Image, ROS-free (what ``array_to_image`` returns)."""

    height: int
    width: int
    encoding: str
    is_bigendian: int
    step: int
    data: bytes


def _byte_buffer(data) -> np.ndarray:
    """A message's ``data`` as a flat uint8 array."""
    try:  # bytes, bytearray and rclpy's array.array('B') share the buffer protocol: no copy
        return np.frombuffer(data, np.uint8)
    except TypeError:  # a list of ints
        return np.asarray(data, dtype=np.uint8).ravel()


def image_to_array(image) -> np.ndarray:
    """Pixel array of an Image message: (height, width) for mono8, (height, width, channels) otherwise, uint8.

    The array is a view into a copy of the message data with the row padding (``step - width * channels``
    bytes per row) dropped.
    """
    encoding = str(image.encoding)
    if encoding not in CHANNELS:
        raise ImageFormatError(
            f"image encoding '{encoding}' is not supported; expected one of {', '.join(SUPPORTED_ENCODINGS)}"
        )
    height, width, step = int(image.height), int(image.width), int(image.step)
    if not (0 < height <= MAX_SIDE and 0 < width <= MAX_SIDE):
        raise ImageFormatError(
            f"image size {width}x{height} is invalid; expected 1..{MAX_SIDE} pixels a side"
        )
    if int(image.is_bigendian) not in (0, 1):
        raise ImageFormatError(f"image is_bigendian={image.is_bigendian} is invalid; expected 0 or 1")
    channels = CHANNELS[encoding]
    row_bytes = width * channels
    if step < row_bytes:
        raise ImageFormatError(
            f"image step {step} is smaller than width*channels = {width}*{channels} = {row_bytes} bytes"
        )
    buffer = _byte_buffer(image.data)
    if buffer.size != step * height:
        raise ImageFormatError(
            f"image data has {buffer.size} bytes; expected step*height = {step}*{height} = {step * height}"
        )
    rows = buffer.reshape(height, step)[:, :row_bytes]
    pixels = rows.reshape(height, width) if channels == 1 else rows.reshape(height, width, channels)
    return np.ascontiguousarray(pixels)


def to_gray(pixels: np.ndarray, encoding: str) -> np.ndarray:
    """Single-channel uint8 image for detection (colour converted with OpenCV's luma weights)."""
    channels = CHANNELS.get(encoding)
    if channels is None:
        raise ImageFormatError(
            f"image encoding '{encoding}' is not supported; expected one of {SUPPORTED_ENCODINGS}"
        )
    if channels == 1:
        return pixels
    conversion = {
        "bgr8": cv2.COLOR_BGR2GRAY,
        "rgb8": cv2.COLOR_RGB2GRAY,
        "bgra8": cv2.COLOR_BGRA2GRAY,
        "rgba8": cv2.COLOR_RGBA2GRAY,
    }[encoding]
    return cv2.cvtColor(pixels, conversion)


def image_to_gray(image) -> np.ndarray:
    """Image message -> single-channel uint8 array (the tracker's input)."""
    return to_gray(image_to_array(image), str(image.encoding))


def array_to_image(pixels: np.ndarray, encoding: str, row_padding: int = 0) -> ImageFields:
    """Image fields of a uint8 pixel array in ``encoding``, optionally with ``row_padding`` bytes after
    each row."""
    if encoding not in CHANNELS:
        raise ImageFormatError(
            f"encoding '{encoding}' is not supported; expected one of {SUPPORTED_ENCODINGS}"
        )
    pixels = np.asarray(pixels)
    if pixels.dtype != np.uint8:
        raise ImageFormatError(f"pixel array has dtype {pixels.dtype}; expected uint8")
    channels = CHANNELS[encoding]
    expected_ndim = 2 if channels == 1 else 3
    if pixels.ndim != expected_ndim or (channels > 1 and pixels.shape[2] != channels):
        raise ImageFormatError(
            f"pixel array of shape {pixels.shape} does not match '{encoding}' ({channels} channel(s))"
        )
    if row_padding < 0:
        raise ImageFormatError(f"row_padding {row_padding} is negative; expected >= 0")
    height, width = pixels.shape[:2]
    rows = pixels.reshape(height, width * channels)
    if row_padding:
        rows = np.hstack([rows, np.zeros((height, row_padding), np.uint8)])
    return ImageFields(
        height=height,
        width=width,
        encoding=encoding,
        is_bigendian=0,
        step=width * channels + row_padding,
        data=np.ascontiguousarray(rows).tobytes(),
    )


#: the codecs a CompressedImage may carry: the names its format uses for them -> the codec
COMPRESSED_CODECS = {"jpeg": "jpeg", "jpg": "jpeg", "png": "png"}
#: the first bytes of each codec's stream (JPEG: SOI marker and the next marker's 0xff; PNG: its signature)
SIGNATURES = {"jpeg": b"\xff\xd8\xff", "png": b"\x89PNG\r\n\x1a\n"}
#: the channel orders compressed_image_transport stores (after "compressed"); colour comes out BGR
COMPRESSED_ENCODINGS = {"mono8": 1, "bgr8": 3, "rgb8": 3}
_EXPECTED_FORMATS = (
    "expected 'jpeg', 'png' or compressed_image_transport's '<encoding>; <jpeg|png> compressed <encoding>' "
    "(e.g. 'bgr8; jpeg compressed bgr8')"
)


@dataclass(frozen=True)
class CompressedFormat:
    """What a CompressedImage's ``format`` says: the codec, the publisher's encoding (None for a bare
    "jpeg"/"png") and the channel order of the compressed data (None: whatever the stream holds, 1 or 3
    channels, colour in OpenCV's BGR)."""

    codec: str
    source_encoding: str | None
    data_encoding: str | None


def parse_compressed_format(format: str) -> CompressedFormat:
    """The codec and encodings a CompressedImage's ``format`` names; ``ImageFormatError`` if unsupported."""
    text = str(format).strip()
    source, separator, rest = text.partition(";")
    if not separator:  # a bare codec name, as camera drivers and older compressed_image_transport write
        codec = COMPRESSED_CODECS.get(text.lower())
        if codec is None:
            raise ImageFormatError(
                f"compressed image format '{format}' is not supported; {_EXPECTED_FORMATS}"
            )
        return CompressedFormat(codec, None, None)
    source, words = source.strip(), rest.split()
    if words and words[0].startswith("compressedDepth"):
        raise ImageFormatError(
            f"compressed image format '{format}' is compressedDepth (a depth image), which is not supported; "
            f"{_EXPECTED_FORMATS}"
        )
    if len(words) not in (2, 3) or words[1] != "compressed" or words[0].lower() not in COMPRESSED_CODECS:
        raise ImageFormatError(f"compressed image format '{format}' is not supported; {_EXPECTED_FORMATS}")
    codec = COMPRESSED_CODECS[words[0].lower()]
    if source not in CHANNELS:
        raise ImageFormatError(
            f"compressed image format '{format}' names the encoding '{source}', which is not supported; "
            f"expected one of {', '.join(SUPPORTED_ENCODINGS)} (8 bits per channel)"
        )
    mono_source = CHANNELS[source] == 1
    if len(words) == 2 and not mono_source:
        raise ImageFormatError(
            f"compressed image format '{format}' names no encoding for the compressed data of '{source}'; "
            f"expected one after 'compressed' (e.g. '{source}; {words[0]} compressed bgr8')"
        )
    # compressed_image_transport leaves the data's encoding out for mono images ("mono8; png compressed ")
    data_encoding = words[2] if len(words) == 3 else "mono8"
    if data_encoding not in COMPRESSED_ENCODINGS:
        raise ImageFormatError(
            f"compressed image format '{format}' names the compressed data's encoding '{data_encoding}', which "
            f"is not supported; expected one of {', '.join(COMPRESSED_ENCODINGS)}"
        )
    if (COMPRESSED_ENCODINGS[data_encoding] == 1) != mono_source:
        raise ImageFormatError(
            f"compressed image format '{format}' is inconsistent: '{source}' has {CHANNELS[source]} "
            f"channel(s) but the compressed data is said to be '{data_encoding}' "
            f"({COMPRESSED_ENCODINGS[data_encoding]})"
        )
    return CompressedFormat(codec, source, data_encoding)


def compressed_to_array(format: str, data) -> np.ndarray:
    """Pixels of a CompressedImage (its ``format`` and ``data``): (height, width) uint8 for mono, (height,
    width, 3) uint8 in BGR order for colour (rgb-ordered data is converted)."""
    expected = parse_compressed_format(format)
    buffer = _byte_buffer(data)
    codec = expected.codec.upper()
    if buffer.size == 0:
        raise ImageFormatError(f"compressed image data is empty; expected a {codec} stream ('{format}')")
    head = buffer[:8].tobytes()
    if not head.startswith(SIGNATURES[expected.codec]):
        other = next((name for name, sig in SIGNATURES.items() if head.startswith(sig)), None)
        found = f"a {other.upper()} stream" if other else f"bytes starting {head.hex(' ')}"
        raise ImageFormatError(
            f"compressed image format '{format}' names {codec} but the data is {found}; expected a {codec} "
            f"stream (starting {SIGNATURES[expected.codec].hex(' ')})"
        )
    try:
        # UNCHANGED: the stream's own channels and depth, to check them against the format (and no EXIF
        # rotation: the camera's intrinsics are for the sensor's orientation)
        pixels = cv2.imdecode(buffer, cv2.IMREAD_UNCHANGED)
    except cv2.error as error:
        raise ImageFormatError(
            f"compressed image data ({buffer.size} bytes) did not decode as {codec}: {error}"
        ) from error
    if pixels is None or pixels.size == 0:
        raise ImageFormatError(
            f"compressed image data ({buffer.size} bytes) did not decode as {codec}: truncated or corrupt"
        )
    if pixels.dtype != np.uint8:
        raise ImageFormatError(
            f"decoded {codec} image has {pixels.dtype} pixels; expected 8 bits per channel"
        )
    channels = 1 if pixels.ndim == 2 else pixels.shape[2]
    if expected.data_encoding is None:
        if channels not in (1, 3):
            raise ImageFormatError(
                f"decoded {codec} image has {channels} channels; expected 1 (mono8) or 3 (bgr8) for format "
                f"'{format}'"
            )
    elif channels != COMPRESSED_ENCODINGS[expected.data_encoding]:
        raise ImageFormatError(
            f"compressed image format '{format}' names {expected.data_encoding} data "
            f"({COMPRESSED_ENCODINGS[expected.data_encoding]} channel(s)) but the decoded {codec} image has "
            f"{channels} channel(s)"
        )
    if channels == 1 and pixels.ndim == 3:
        pixels = pixels[:, :, 0]
    if expected.data_encoding == "rgb8":
        pixels = cv2.cvtColor(pixels, cv2.COLOR_RGB2BGR)
    return np.ascontiguousarray(pixels)


def decoded_encoding(pixels: np.ndarray) -> str:
    """The encoding of what ``compressed_to_array`` returns: mono8 or bgr8."""
    return "mono8" if pixels.ndim == 2 else "bgr8"
