#pragma once
// Image files <-> vircam::Image, through OpenImageIO.
//
// Reading keeps what the file stores:
//   - channels: the file's count, 1..4, in the file's order (OIIO puts EXR channels in R,G,B,A order).
//     1 = gray, 2 = gray+alpha, 3 = RGB, 4 = RGBA. More than 4 channels is an error.
//   - pixel type: uint8 -> U8, uint16 -> U16, half/float/double -> F32 (values as stored, e.g. EXR
//     depth in metres). Any other stored type (signed or 32-bit integers, mostly id or label maps)
//     is an error rather than a silent lossy conversion. Channels of mixed types (EXR) -> F32,
//     with integer channels normalized as ConvertPixelType does.
//   - alpha: as stored, never premultiplied or un-premultiplied (OIIO would by default for PNG
//     and TIFF; vircam turns that off so pixels round-trip exactly).
//   - pixels: as stored; the first subimage, full resolution; EXIF orientation is not applied.
//   - no colour management: values are not linearized.
// Reading fails (std::runtime_error, message "<path>: cannot read image: <reason>") for a missing,
// empty, non-image or corrupt file, including a truncated JPEG (which libjpeg decodes with only a
// warning, filling the rest grey), and for a header claiming more pixels than VIRCAM_MAX_IMAGE_PIXELS
// allows (engine/core/input_limits.h; default 2^28), before the pixels are allocated. With at most
// 4 channels of at most 4 bytes, the limit also bounds the bytes (4 GiB at the default).
//
// Writing picks the format from the extension (case-insensitive) and stores exactly the pixel type
// given; nothing is converted silently (use ConvertPixelType / ConvertChannels first):
//   .png            U8, U16          1-4 channels
//   .jpg .jpeg      U8               1 or 3 channels (JPEG has no alpha), lossy (WriteOptions)
//   .exr            F32 (as float)   1-4 channels (named Y | Y,A | R,G,B | R,G,B,A), zip compression
//   .tif .tiff      U8, U16, F32     1-4 channels
//   .ppm / .pgm     U8               3 / 1 channels (binary P6 / P5); OIIO 2.4 garbles 16-bit PNM
//                                    on write and may be off by one on read
//   .hdr            F32              3 channels, RGBE (error < 1/128 of the pixel's largest channel)
// Writes are atomic (host/io/atomic_file.h): on any error the destination is unchanged and no file or
// temp file is left behind.
#include <filesystem>

#include "engine/core/image.h"

namespace vircam {

struct WriteOptions {
  int jpeg_quality = 95;  // 1..100
  void Check() const;     // throws std::invalid_argument saying what is wrong
};

Image ReadImage(const std::filesystem::path& path);

// What ReadImage would return, from the file's header alone (no pixels are decoded): to check an
// image against a device's limits before spending the time and memory to read it. Throws as
// ReadImage does for a missing file or an unsupported header.
struct ImageInfo {
  int width = 0;
  int height = 0;
  int channels = 0;
  PixelType type = PixelType::U8;
};
ImageInfo ProbeImage(const std::filesystem::path& path);

// ReadImage into memory the caller owns, e.g. a device buffer (Remapper::UploadWith): pixel i of
// row y starts at data + y * row_stride + i * pixel_stride, with pixel_stride >= channels x bytes
// per channel (bytes between a pixel's channels and the next pixel are left as they were). The
// file must be `expected` (ProbeImage's answer); a file that changed since is an error. Throws
// as ReadImage does.
void ReadImageInto(const std::filesystem::path& path, const ImageInfo& expected, std::byte* data, size_t pixel_stride,
                   size_t row_stride);

// Whether a file name has one of the image extensions vircam treats as images in dataset folders
// (.jpg .jpeg .png .exr .tif .tiff .bmp, any case).
bool HasImageExtension(const std::filesystem::path& path);
void WriteImage(const std::filesystem::path& path, const Image& image, const WriteOptions& options = {});

// Pixel type conversion. The rule: integer types are fixed-point fractions of their maximum, and
// F32 converted from or to an integer type is normalized, 0..1 <-> 0..255 / 0..65535.
//   U8 -> U16: v * 257 (exact: 255 -> 65535);  U16 -> U8: round(v / 257)
//   U8/U16 -> F32: v / 255 or v / 65535
//   F32 -> U8/U16: round(clamp(v, 0, 1) * max); NaN -> 0
// Image::get() still returns each type's natural scale, so after U8 -> F32, get() is in 0..1.
Image ConvertPixelType(const Image& image, PixelType type);

// Channel count conversion, by the meaning of the count (1 gray, 2 gray+alpha, 3 RGB, 4 RGBA):
// gray -> RGB replicates; RGB -> gray is Rec.709 luma 0.2126 R + 0.7152 G + 0.0722 B on the stored
// values (no linearization), rounded for integer types; alpha is kept when both sides have it,
// dropped when the target has none, and set to the type's maximum (255, 65535, 1.0) when added.
Image ConvertChannels(const Image& image, int channels);

}  // namespace vircam
