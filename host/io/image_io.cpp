#include "host/io/image_io.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <system_error>
#include <tuple>
#include <type_traits>
#include <vector>

#include "engine/core/input_limits.h"
#include "host/io/atomic_file.h"
#include "engine/core/names.h"

namespace vircam {
namespace {

[[noreturn]] void ReadFail(const std::filesystem::path& path, const std::string& why) {
  throw std::runtime_error(path.string() + ": cannot read image: " + why);
}
[[noreturn]] void WriteFail(const std::filesystem::path& path, const std::string& why) {
  throw std::runtime_error(path.string() + ": cannot write image: " + why);
}

// OIIO error strings can hold several lines and end in a newline; a log wants one line, and an
// empty message helps nobody. A damaged file can make a decoder log one line per row (a fuzzed
// TIFF: megabytes of them), so this is one linear pass that keeps the first lines up to ~512
// bytes and counts the rest.
std::string Tidy(const std::string& msg, const char* fallback) {
  constexpr size_t kKeep = 512;
  std::string out;
  size_t dropped = 0;
  for (size_t begin = 0; begin < msg.size();) {
    size_t end = msg.find('\n', begin);
    if (end == std::string::npos) end = msg.size();
    size_t last = end;
    while (last > begin && std::isspace(static_cast<unsigned char>(msg[last - 1]))) --last;
    if (last > begin) {
      if (out.size() >= kKeep) {
        ++dropped;
      } else {
        if (!out.empty()) out += "; ";
        out.append(msg, begin, std::min(last - begin, kKeep));
      }
    }
    begin = end + 1;
  }
  if (dropped) out += "; (" + std::to_string(dropped) + " more lines)";
  return out.empty() ? fallback : out;
}

std::optional<PixelType> PixelTypeOf(OIIO::TypeDesc t) {
  switch (t.basetype) {
    case OIIO::TypeDesc::UINT8: return PixelType::U8;
    case OIIO::TypeDesc::UINT16: return PixelType::U16;
    case OIIO::TypeDesc::HALF:
    case OIIO::TypeDesc::FLOAT:
    case OIIO::TypeDesc::DOUBLE: return PixelType::F32;
    default: return std::nullopt;
  }
}

OIIO::TypeDesc TypeDescOf(PixelType t) {
  switch (t) {
    case PixelType::U8: return OIIO::TypeDesc::UINT8;
    case PixelType::U16: return OIIO::TypeDesc::UINT16;
    case PixelType::F32: return OIIO::TypeDesc::FLOAT;
  }
  return OIIO::TypeDesc::UNKNOWN;
}

// True if the JPEG stream gets to its end-of-image marker (FF D9). libjpeg decodes a truncated
// file with only a warning and fills the missing rows grey, so this is the check that catches it.
// The marker structure is walked rather than the last two bytes tested: data after EOI is legal
// (phones append videos to "motion photos"), and an EXIF thumbnail carries its own FF D9 inside the
// APP1 segment, which must not count.
bool JpegReachesEnd(std::span<const uint8_t> b) {
  if (b.size() < 4 || b[0] != 0xFF || b[1] != 0xD8) return false;
  size_t i = 2;
  for (;;) {
    while (i < b.size() && b[i] != 0xFF) ++i;  // garbage between segments: libjpeg skips it too
    while (i < b.size() && b[i] == 0xFF) ++i;  // fill bytes
    if (i >= b.size()) return false;
    const uint8_t marker = b[i++];
    if (marker == 0xD9) return true;
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) continue;  // TEM, RSTn: no length
    if (i + 2 > b.size()) return false;
    const size_t length = size_t(b[i]) << 8 | b[i + 1];
    if (length < 2 || i + length > b.size()) return false;
    i += length;
    if (marker == 0xDA) {
      // Entropy-coded data runs to the next marker; FF 00 is a stuffed data byte, FF D0-D7 a restart.
      for (; i + 1 < b.size(); ++i) {
        const uint8_t next = b[i + 1];
        if (b[i] == 0xFF && next != 0x00 && !(next >= 0xD0 && next <= 0xD7)) break;
      }
      if (i + 1 >= b.size()) return false;
    }
  }
}

// The value sizes OpenEXR 3.1 reads for its fixed-size attribute types, whatever the size field
// says (Imf*Attribute::readValueFrom); nullopt for the others.
std::optional<int32_t> ExrFixedValueSize(const std::string& type) {
  static const std::pair<const char*, int32_t> kSizes[] = {
      {"box2i", 16},  {"box2f", 16},   {"compression", 1}, {"double", 8},         {"envmap", 1},
      {"float", 4},   {"int", 4},      {"keycode", 28},    {"lineOrder", 1},      {"m33f", 36},
      {"m33d", 72},   {"m44f", 64},    {"m44d", 128},      {"rational", 8},       {"tiledesc", 9},
      {"timecode", 8}, {"v2i", 8},     {"v2f", 8},         {"v2d", 16},           {"v3i", 12},
      {"v3f", 12},    {"v3d", 24},     {"chromaticities", 32}, {"deepImageState", 1}};
  for (const auto& [name, size] : kSizes)
    if (type == name) return size;
  return std::nullopt;
}

// OpenEXR allocates each header attribute at the size the file gives it (up to 2 GB for a few
// bytes of file; found by tests/fuzz/image_fuzz.cpp), so the headers are walked first and an
// attribute that claims more bytes than the file has left is refused. Layout: magic 76 2F 31 01,
// version and flags (bit 12: multi-part), then headers of name\0 type\0 int32 size, value, each
// header ended by an empty name (a multi-part file: the headers ended by an empty header).
// OpenEXR reads the values of its known types by their own layout, not by the size field, and
// goes on from where that ends: a chlist that ends early left it reading the channels' bytes as
// the next attribute, whose "size" then claimed 1.6 GB (found by the same fuzzer). So where the
// layout fixes the length, the size field must be that length: fixed-size types, a chlist's
// channels up to its empty name, a preview's 8 + 4 w h bytes, a stringvector's strings.
void CheckExrHeaders(const std::filesystem::path& path, uint64_t file_size) {
  std::ifstream f(path, std::ios::binary);
  uint8_t start[8] = {};
  if (!f.read(reinterpret_cast<char*>(start), 8) || start[0] != 0x76 || start[1] != 0x2F || start[2] != 0x31 || start[3] != 0x01)
    return;  // not EXR: left to OIIO
  const bool multipart = start[5] & 0x10;
  auto read_name = [&](std::string& out) {
    out.clear();
    for (char c; f.get(c) && c != '\0';)
      if (out.size() < 256) out += c;
      else ReadFail(path, "EXR header: a name longer than 255 characters");
    if (!f) ReadFail(path, "EXR header: cut short");
  };
  std::string name, type;
  for (int header = 0;; ++header) {
    read_name(name);
    if (name.empty()) {
      if (header == 0 || !multipart) ReadFail(path, "EXR header: no attributes");
      return;  // the empty header that ends a multi-part file's headers
    }
    for (; !name.empty(); read_name(name)) {
      read_name(type);
      uint8_t b[4] = {};
      if (!f.read(reinterpret_cast<char*>(b), 4)) ReadFail(path, "EXR header: cut short");
      const int32_t size = int32_t(uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24);
      const uint64_t at = uint64_t(f.tellg());
      if (size < 0 || uint64_t(size) > file_size - at)
        ReadFail(path, "EXR header: attribute " + name + " claims " + std::to_string(size) + " bytes, more than the file has");
      const auto mismatch = [&](uint64_t layout) {
        ReadFail(path, "EXR header: attribute " + name + " (" + type + ") has a size field of " + std::to_string(size) +
                           " bytes, but its value is " + std::to_string(layout) + " bytes long");
      };
      const auto read_u32 = [&] {
        uint8_t v[4] = {};
        if (!f.read(reinterpret_cast<char*>(v), 4)) ReadFail(path, "EXR header: cut short");
        return uint32_t(v[0]) | uint32_t(v[1]) << 8 | uint32_t(v[2]) << 16 | uint32_t(v[3]) << 24;
      };
      if (const std::optional<int32_t> fixed = ExrFixedValueSize(type); fixed && size != *fixed) mismatch(uint64_t(*fixed));
      if (type == "chlist") {  // channels of name\0 + 16 bytes, ended by an empty name
        uint64_t length = 0;
        for (std::string channel;; length += channel.size() + 1 + 16) {
          read_name(channel);
          if (channel.empty()) break;
          if (length + channel.size() + 1 + 16 > uint64_t(size)) mismatch(length + channel.size() + 1 + 16);
          f.seekg(16, std::ios::cur);
        }
        if (length + 1 != uint64_t(size)) mismatch(length + 1);
      } else if (type == "preview") {  // width, height, then 4 bytes per pixel
        if (size < 8) mismatch(8);
        const uint64_t w = read_u32(), h = read_u32(), pixels = w * h;  // both < 2^32: no overflow
        if (pixels > (uint64_t(size) - 8) / 4)
          ReadFail(path, "EXR header: attribute " + name + " (preview) claims " + std::to_string(w) + " x " +
                             std::to_string(h) + " pixels, more than its size field of " + std::to_string(size) + " bytes holds");
        if (8 + 4 * pixels != uint64_t(size)) mismatch(8 + 4 * pixels);
      } else if (type == "stringvector") {  // int32 length + bytes, to the size
        for (uint64_t length = 0; length < uint64_t(size);) {
          const uint32_t n = read_u32();
          if (n > 0x7FFFFFFFu || length + 4 + n > uint64_t(size)) mismatch(length + 4 + n);
          length += 4 + n;
          f.seekg(std::streamoff(n), std::ios::cur);
        }
      }
      f.clear();
      f.seekg(std::streamoff(at + uint64_t(size)));
    }
    if (!multipart) return;
  }
}

// libpng allocates each chunk's data as its length field claims before reading it (1.95 GB for
// a tEXt chunk in a 296-byte file, found by tests/fuzz/image_fuzz.cpp), so the chunks are walked
// first: 8-byte signature, then chunks of [length][type][data][CRC], each length at most 2^31 - 1
// (the PNG specification) and within the file; the walk stops at IEND. CRCs are left to libpng.
void CheckPngChunks(const std::filesystem::path& path, uint64_t file_size) {
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  std::ifstream f(path, std::ios::binary);
  uint8_t start[8] = {};
  if (!f.read(reinterpret_cast<char*>(start), 8) || !std::equal(start, start + 8, kSignature)) return;  // not PNG
  for (uint64_t at = 8; at + 12 <= file_size;) {
    uint8_t h[8] = {};
    f.seekg(std::streamoff(at));
    if (!f.read(reinterpret_cast<char*>(h), 8)) return;
    const uint64_t length = uint64_t(h[0]) << 24 | uint64_t(h[1]) << 16 | uint64_t(h[2]) << 8 | h[3];
    std::string type(reinterpret_cast<const char*>(h + 4), 4);
    for (char& c : type)
      if (!std::isalpha(static_cast<unsigned char>(c))) c = '?';
    if (length > 0x7FFFFFFFu || length > file_size - at - 12)
      ReadFail(path, "PNG chunk " + type + " at byte " + std::to_string(at) + " claims " + std::to_string(length) +
                         " bytes, more than the " + std::to_string(file_size - at - 12) + " the file has after it");
    if (type == "IEND") return;
    at += 12 + length;
  }
}

// OpenImageIO 2.4's BMP reader decodes RLE8 and RLE4 data whatever the bits per pixel, and for 16,
// 24 or 32 it reads far outside its buffer (a SEGV found by tests/fuzz/image_fuzz.cpp). The BMP
// format defines RLE8 for 8 bits per pixel and RLE4 for 4 only, so the info header (40 bytes or
// more, from byte 14: bits per pixel at 28, compression at 30) is checked for that first.
void CheckBmpHeader(const std::filesystem::path& path, uint64_t file_size) {
  if (file_size < 34) return;
  std::ifstream f(path, std::ios::binary);
  uint8_t h[34] = {};
  if (!f.read(reinterpret_cast<char*>(h), sizeof h) || h[0] != 'B' || h[1] != 'M') return;  // not BMP
  const auto u32 = [&](int at) { return uint32_t(h[at]) | uint32_t(h[at + 1]) << 8 | uint32_t(h[at + 2]) << 16 | uint32_t(h[at + 3]) << 24; };
  if (u32(14) < 40) return;  // the OS/2 core header has no compression field
  const unsigned bits = unsigned(h[28]) | unsigned(h[29]) << 8;
  const uint32_t compression = u32(30);
  for (const auto& [code, name, needs] : {std::tuple{1u, "RLE8", 8u}, std::tuple{2u, "RLE4", 4u}})
    if (compression == code && bits != needs)
      ReadFail(path, std::string("BMP compression ") + name + " needs " + std::to_string(needs) + " bits per pixel, not " +
                         std::to_string(bits));
}

std::vector<uint8_t> ReadBytes(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) ReadFail(path, "I/O error");
  return bytes;
}

struct FileFormat {
  const char* oiio_name;  // OIIO plugin name, so the writer does not depend on the temp file's name
  bool u8, u16, f32;      // pixel types stored exactly
  int channel_mask;       // bit c set: c channels allowed
  const char* channel_text;
};

std::optional<FileFormat> FormatForExtension(const std::string& ext) {
  constexpr int k1234 = 0b11110, k13 = 0b01010;
  if (ext == ".png") return FileFormat{"png", true, true, false, k1234, "1-4"};
  if (ext == ".jpg" || ext == ".jpeg") return FileFormat{"jpeg", true, false, false, k13, "1 or 3 (no alpha)"};
  if (ext == ".exr") return FileFormat{"openexr", false, false, true, k1234, "1-4"};
  if (ext == ".tif" || ext == ".tiff") return FileFormat{"tiff", true, true, true, k1234, "1-4"};
  // OIIO 2.4's PNM writer garbles 16-bit samples, so PNM is written as U8 only.
  if (ext == ".ppm") return FileFormat{"pnm", true, false, false, 1 << 3, "3"};
  if (ext == ".pgm") return FileFormat{"pnm", true, false, false, 1 << 1, "1"};
  if (ext == ".hdr") return FileFormat{"hdr", false, false, true, 1 << 3, "3"};
  return std::nullopt;
}

}  // namespace

void WriteOptions::Check() const {
  if (jpeg_quality < 1 || jpeg_quality > 100)
    throw std::invalid_argument("jpeg_quality " + std::to_string(jpeg_quality) + " is out of range 1..100");
}

namespace {

struct OpenedImage {
  std::unique_ptr<OIIO::ImageInput> in;
  ImageInfo info;
};

// Opens the file and checks its header: what ReadImage and ProbeImage share.
OpenedImage OpenImage(const std::filesystem::path& path) {
  // OIIO's messages for these cases are vague ("could not find a format reader"), so say it first.
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) ReadFail(path, "no such file");
  if (!std::filesystem::is_regular_file(status)) ReadFail(path, "not a regular file");
  const uint64_t file_size = std::filesystem::file_size(path, ec);
  if (file_size == 0) ReadFail(path, "file is empty");
  CheckExrHeaders(path, file_size);
  CheckPngChunks(path, file_size);
  CheckBmpHeader(path, file_size);

  // Keep alpha as stored: by default OIIO premultiplies PNG/TIFF colour by alpha on read.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path.string(), &config);
  if (!in) ReadFail(path, Tidy(OIIO::geterror(), "not an image file OIIO can read"));

  const OIIO::ImageSpec& spec = in->spec();
  if (spec.deep) ReadFail(path, "deep images are not supported");
  if (spec.depth > 1) ReadFail(path, "volume images are not supported");
  if (spec.nchannels < 1 || spec.nchannels > 4)
    ReadFail(path, "has " + std::to_string(spec.nchannels) + " channels; vircam images have 1-4");
  if (spec.width <= 0 || spec.height <= 0) ReadFail(path, "has no pixels");
  // The header's size, before anything is allocated for the pixels (engine/core/input_limits.h).
  InputLimits limits;
  try {
    limits = CurrentInputLimits();
  } catch (const std::invalid_argument& e) {
    ReadFail(path, e.what());
  }
  if (const std::string why = ImageSizeRefusal(spec.width, spec.height, limits); !why.empty())
    ReadFail(path, "the header " + why);

  std::optional<PixelType> type = PixelTypeOf(spec.format);
  for (int c = 0; c < int(spec.channelformats.size()) && type; ++c) {
    const std::optional<PixelType> t = PixelTypeOf(spec.channelformats[c]);
    if (!t) type = std::nullopt;
    else if (*t != *type) type = PixelType::F32;  // mixed channel types: float holds them all
  }
  if (!type) {
    OIIO::TypeDesc bad = spec.format;
    for (const OIIO::TypeDesc& t : spec.channelformats)
      if (!PixelTypeOf(t)) bad = t;
    ReadFail(path, std::string("pixel type ") + bad.c_str() +
                       " is not supported (uint8, uint16, half, float, double are); convert it first");
  }
  ImageInfo info{spec.width, spec.height, spec.nchannels, *type};
  return {std::move(in), info};
}

}  // namespace

ImageInfo ProbeImage(const std::filesystem::path& path) { return OpenImage(path).info; }

bool HasImageExtension(const std::filesystem::path& path) {
  const std::string ext = Lower(path.extension().string());
  for (const char* e : {".jpg", ".jpeg", ".png", ".exr", ".tif", ".tiff", ".bmp"})
    if (ext == e) return true;
  return false;
}

namespace {
// The pixels of an opened image into `data` (strides as ReadImageInto's), then the checks a
// decoder's silence does not cover.
void ReadOpened(const std::filesystem::path& path, OpenedImage& opened, std::byte* data, size_t pixel_stride, size_t row_stride) {
  OIIO::ImageInput* in = opened.in.get();
  const ImageInfo& info = opened.info;
  const bool ok = in->read_image(0, 0, 0, info.channels, TypeDescOf(info.type), data, OIIO::stride_t(pixel_stride),
                                 OIIO::stride_t(row_stride));
  // A decoder warning (libjpeg's "premature end of data", "corrupt data") is also an error here:
  // the pixels it produced are not the file's.
  if (!ok || in->has_error()) ReadFail(path, Tidy(in->geterror(), "decoding failed"));
  const std::string format = in->format_name();
  in->close();
  if (format == "jpeg" && !JpegReachesEnd(ReadBytes(path))) ReadFail(path, "truncated JPEG (no end-of-image marker)");
}
}  // namespace

Image ReadImage(const std::filesystem::path& path) {
  OpenedImage opened = OpenImage(path);
  const ImageInfo& info = opened.info;
  Image image(info.width, info.height, info.channels, info.type);
  ReadOpened(path, opened, image.data.data(), size_t(info.channels) * BytesPerChannel(info.type), image.row_bytes());
  return image;
}

void ReadImageInto(const std::filesystem::path& path, const ImageInfo& expected, std::byte* data, size_t pixel_stride,
                   size_t row_stride) {
  OpenedImage opened = OpenImage(path);
  const ImageInfo& info = opened.info;
  auto desc = [](const ImageInfo& i) {
    return std::to_string(i.width) + "x" + std::to_string(i.height) + "x" + std::to_string(i.channels) + " " + PixelTypeName(i.type);
  };
  if (info.width != expected.width || info.height != expected.height || info.channels != expected.channels || info.type != expected.type)
    ReadFail(path, "is " + desc(info) + " now, not the " + desc(expected) + " it was");
  if (pixel_stride < size_t(info.channels) * BytesPerChannel(info.type) || row_stride < pixel_stride * size_t(info.width))
    throw std::invalid_argument("ReadImageInto: strides " + std::to_string(pixel_stride) + ", " + std::to_string(row_stride) +
                                " are too small for " + desc(info));
  ReadOpened(path, opened, data, pixel_stride, row_stride);
}

void WriteImage(const std::filesystem::path& path, const Image& image, const WriteOptions& options) {
  options.Check();
  const std::string ext = Lower(path.extension().string());
  const std::optional<FileFormat> format = FormatForExtension(ext);
  if (!format)
    WriteFail(path, "unknown extension \"" + path.extension().string() +
                        "\" (known: .png .jpg .jpeg .exr .tif .tiff .ppm .pgm .hdr)");
  if (image.channels < 1 || image.channels > 4 || image.width <= 0 || image.height <= 0 ||
      image.data.size() != size_t(image.height) * image.row_bytes())
    WriteFail(path, "image is empty or its size does not match its data");
  const bool type_ok = image.type == PixelType::U8    ? format->u8
                       : image.type == PixelType::U16 ? format->u16
                                                      : format->f32;
  if (!type_ok)
    WriteFail(path, std::string(ext) + " cannot store " + PixelTypeName(image.type) +
                        " pixels exactly; convert with ConvertPixelType first");
  if (!(format->channel_mask >> image.channels & 1))
    WriteFail(path, ext + " stores " + format->channel_text + " channels, not " + std::to_string(image.channels) +
                        "; convert with ConvertChannels first");

  OIIO::ImageSpec spec(image.width, image.height, image.channels, TypeDescOf(image.type));
  static const std::vector<std::string> kNames[5] = {
      {}, {"Y"}, {"Y", "A"}, {"R", "G", "B"}, {"R", "G", "B", "A"}};
  spec.channelnames = kNames[image.channels];
  spec.alpha_channel = image.channels == 2 || image.channels == 4 ? image.channels - 1 : -1;
  spec.attribute("oiio:UnassociatedAlpha", 1);  // our alpha is straight: write it as is
  // OIIO 2.4 with Debian's libtiff fails to write the (empty) TIFF Exif directory and reports it as
  // an error after a good write; there is no Exif to keep, so do not write it.
  spec.attribute("tiff:write_exif", 0);
  if (std::string(format->oiio_name) == "jpeg")
    spec.attribute("Compression", "jpeg:" + std::to_string(options.jpeg_quality));
  // OIIO stamps EXR (capDate) and TIFF (DateTime) files with the time of writing unless DateTime
  // is given: pin it, so the same pixels give the same bytes (reruns and resumes are
  // byte-identical: docs/conventions.md).
  if (std::string(format->oiio_name) == "openexr" || std::string(format->oiio_name) == "tiff")
    spec.attribute("DateTime", "1970:01:01 00:00:00");

  // Encoded into memory, then written by WriteFileAtomic: the encoders never see a file, so a full
  // disk or RLIMIT_FSIZE is our write's error (named, temp removed, old file kept). Written straight
  // to a file, libjpeg's default handler for a failed write calls exit(), which ends a whole batch
  // and leaves the temp file behind.
  std::vector<unsigned char> encoded;
  OIIO::Filesystem::IOVecOutput memory(encoded);
  auto writer = OIIO::ImageOutput::create(format->oiio_name);
  if (!writer) WriteFail(path, Tidy(OIIO::geterror(), "no OIIO writer for this format"));
  if (!writer->supports("ioproxy") || !writer->set_ioproxy(&memory))
    WriteFail(path, "the OIIO writer cannot encode into memory");
  if (!writer->open(path.filename().string(), spec)) WriteFail(path, Tidy(writer->geterror(), "cannot start encoding"));
  const bool wrote = writer->write_image(TypeDescOf(image.type), image.data.data());
  const bool closed = writer->close();
  if (!wrote || !closed || writer->has_error()) WriteFail(path, Tidy(writer->geterror(), "encoding failed"));
  writer.reset();
  try {
    WriteFileAtomic(path, std::as_bytes(std::span(encoded)));
  } catch (const std::exception& e) {
    std::string why = e.what();  // "<path>: cannot write: <strerror>"
    if (why.rfind(path.string() + ": ", 0) == 0) why.erase(0, path.string().size() + 2);
    WriteFail(path, why);
  }
}

Image ConvertPixelType(const Image& src, PixelType type) {
  if (src.type == type) return src;
  Image dst(src.width, src.height, src.channels, type);
  const size_t n = size_t(src.width) * src.height * src.channels;
  auto to_float = [&](size_t i) -> float {  // normalized 0..1 for integer sources
    switch (src.type) {
      case PixelType::U8: return src.ptr<uint8_t>()[i] / 255.f;
      case PixelType::U16: return src.ptr<uint16_t>()[i] / 65535.f;
      case PixelType::F32: return src.ptr<float>()[i];
    }
    return 0.f;
  };
  // NaN fails both comparisons and maps to 0, as promised in the header.
  auto quantize = [](float v, float max) { return v > 0.f ? std::round(std::min(v, 1.f) * max) : 0.f; };
  for (size_t i = 0; i < n; ++i) {
    if (src.type == PixelType::U8 && type == PixelType::U16) {
      dst.ptr<uint16_t>()[i] = uint16_t(src.ptr<uint8_t>()[i] * 257);
    } else if (src.type == PixelType::U16 && type == PixelType::U8) {
      dst.ptr<uint8_t>()[i] = uint8_t((src.ptr<uint16_t>()[i] + 128) / 257);  // == round(v / 257)
    } else if (type == PixelType::F32) {
      dst.ptr<float>()[i] = to_float(i);
    } else if (type == PixelType::U8) {
      dst.ptr<uint8_t>()[i] = uint8_t(quantize(to_float(i), 255.f));
    } else {
      dst.ptr<uint16_t>()[i] = uint16_t(quantize(to_float(i), 65535.f));
    }
  }
  return dst;
}

namespace {

template <class T>
void ConvertChannelsTyped(const Image& src, Image& dst, float max) {
  const bool src_alpha = src.channels == 2 || src.channels == 4;
  const bool dst_alpha = dst.channels == 2 || dst.channels == 4;
  const bool src_rgb = src.channels >= 3, dst_rgb = dst.channels >= 3;
  const size_t pixels = size_t(src.width) * src.height;
  const T* s = src.ptr<T>();
  T* d = dst.ptr<T>();
  for (size_t p = 0; p < pixels; ++p, s += src.channels, d += dst.channels) {
    if (src_rgb == dst_rgb) {
      for (int c = 0; c < (dst_rgb ? 3 : 1); ++c) d[c] = s[c];
    } else if (dst_rgb) {
      d[0] = d[1] = d[2] = s[0];
    } else {
      const float y = 0.2126f * float(s[0]) + 0.7152f * float(s[1]) + 0.0722f * float(s[2]);
      // The weights sum to 1, so integer luma stays within range; rounding is all it needs.
      if constexpr (std::is_floating_point_v<T>) d[0] = y;
      else d[0] = T(std::min(std::round(y), max));
    }
    if (dst_alpha) d[dst.channels - 1] = src_alpha ? s[src.channels - 1] : T(max);
  }
}

}  // namespace

Image ConvertChannels(const Image& src, int channels) {
  if (channels < 1 || channels > 4)
    throw std::invalid_argument("ConvertChannels: " + std::to_string(channels) + " channels requested; need 1-4");
  if (src.channels == channels) return src;
  Image dst(src.width, src.height, channels, src.type);
  switch (src.type) {
    case PixelType::U8: ConvertChannelsTyped<uint8_t>(src, dst, 255.f); break;
    case PixelType::U16: ConvertChannelsTyped<uint16_t>(src, dst, 65535.f); break;
    case PixelType::F32: ConvertChannelsTyped<float>(src, dst, 1.f); break;
  }
  return dst;
}

}  // namespace vircam
