// gltf::Load (engine/core/gltf_walk.h): tinygltf with the checks that make a stranger's glTF safe
// to open (docs/formats.md, "Untrusted files"). Before tinygltf parses the file, its JSON text is
// scanned (no allocation) for "uri" strings: a data: URI longer than the limit, an absolute path, a
// path that leaves the scene's folder or a link inside it that leads out is refused, naming the
// file and the URI. tinygltf's file callbacks refuse the same paths again (it url-decodes URIs and
// also looks in the working folder), and decoded textures are checked against the pixel limit from
// their header before stb_image allocates anything.
#include <stb/stb_image.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <optional>
#include <utility>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "engine/core/gltf_walk.h"
#include "engine/core/input_limits.h"
#include "engine/core/names.h"

namespace vircam::gltf {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void Fail(const fs::path& path, const std::string& why) { throw std::runtime_error(path.string() + ": " + why); }

// Geometry only: images are not decoded (rendering reads textures itself).
bool SkipImage(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
  return true;
}

bool Inside(const fs::path& p, const fs::path& root) {
  const fs::path rel = p.lexically_relative(root);
  return !rel.empty() && *rel.begin() != "..";
}

// A JSON string's text as written (between the quotes) -> its value; text that is not valid JSON
// stays as written (tinygltf will then refuse the file itself).
std::string Unescape(std::string_view raw) {
  if (raw.find('\\') == std::string_view::npos) return std::string(raw);
  std::string quoted(1, '"');
  quoted.append(raw).push_back('"');
  try {
    return nlohmann::json::parse(quoted).get<std::string>();
  } catch (const std::exception&) {
    return std::string(raw);
  }
}

// tinygltf's URI decoding (its dlib::urldecode): %XX -> byte, '+' -> space.
std::string UrlDecode(const std::string& s) {
  auto hex = [](char c) { return std::isdigit(uint8_t(c)) ? c - '0' : (std::tolower(uint8_t(c)) - 'a' + 10) & 0xf; };
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '+') out += ' ';
    else if (s[i] == '%' && s.size() > i + 2) out += char((hex(s[i + 1]) << 4) | hex(s[i + 2])), i += 2;
    else out += s[i];
  }
  return out;
}

std::string Shown(std::string_view uri) {
  return uri.size() <= 80 ? std::string(uri) : std::string(uri.substr(0, 60)) + "... (" + std::to_string(uri.size()) + " bytes)";
}

struct Guard {
  fs::path scene;  // as the caller named it (for messages and for tinygltf's read of it)
  fs::path root;   // the scene's folder, canonical
  bool binary = false;
  InputLimits limits;
  std::string refusal;  // the first reason a read was refused

  void Refuse(const std::string& why) {
    if (refusal.empty()) refusal = why;
  }

  // Empty if a file URI (decoded) may be read, else why not.
  std::string PathRefusal(const std::string& decoded) const {
    const fs::path rel(decoded);
    if (rel.has_root_directory() || rel.has_root_name()) return "is an absolute path";
    const fs::path full = (root / rel).lexically_normal();
    if (!Inside(full, root)) return "leaves the scene's folder " + root.string();
    std::error_code ec;
    const fs::path real = fs::weakly_canonical(full, ec);
    if (!ec && !Inside(real, root)) return "leads through a link to " + real.string() + ", outside the scene's folder " + root.string();
    return {};
  }

  void CheckUri(std::string_view raw, const std::string& section) {
    const std::string what = section == "buffers" ? "buffer URI" : section == "images" ? "image URI" : "URI";
    if (raw.size() > limits.max_data_uri_bytes)
      return Refuse(what + " '" + Shown(raw) + "' is " + std::to_string(raw.size()) + " bytes, over the limit of " +
                    std::to_string(limits.max_data_uri_bytes) + " (VIRCAM_MAX_DATA_URI_BYTES raises it)");
    const std::string uri = Unescape(raw);
    if (uri.rfind("data:", 0) == 0) return;
    if (const std::string why = PathRefusal(UrlDecode(uri)); !why.empty()) Refuse(what + " '" + Shown(uri) + "' " + why);
  }

  // Every "uri" string value of the JSON text, with the top-level section it is in ("buffers",
  // "images", ...). A plain scan over the bytes: JSON strings cannot hold an unescaped quote, so
  // quotes and brackets outside strings give the structure without parsing (or allocating) it.
  void ScanJson(std::string_view text) {
    int depth = 0;
    std::string key, section;
    for (size_t i = 0; i < text.size(); ++i) {
      const char c = text[i];
      if (c == '{' || c == '[') ++depth;
      else if (c == '}' || c == ']') --depth;
      if (c != '"') continue;
      size_t j = i + 1;
      while (j < text.size() && text[j] != '"') j += text[j] == '\\' ? 2 : 1;
      if (j >= text.size()) return;  // unterminated: tinygltf's parser reports it
      const std::string_view raw = text.substr(i + 1, j - i - 1);
      size_t k = j + 1;
      while (k < text.size() && std::isspace(uint8_t(text[k]))) ++k;
      if (k < text.size() && text[k] == ':') {
        key = raw.size() < 64 ? Unescape(raw) : std::string();
        if (depth == 1) section = key;
      } else {
        if (key == "uri") CheckUri(raw, section);
        key.clear();
      }
      i = j;
    }
  }

  // The JSON of a .gltf, or of a .glb's first chunk (a malformed container is left to tinygltf).
  void ScanFile(const std::vector<unsigned char>& bytes) {
    const std::string_view all(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    if (!binary) return ScanJson(all);
    auto u32 = [&](size_t at) {
      uint32_t v;
      std::memcpy(&v, bytes.data() + at, 4);
      return v;
    };
    if (bytes.size() < 20 || all.substr(0, 4) != "glTF" || u32(16) != 0x4E4F534Au) return;
    const uint64_t length = u32(12);
    if (20 + length > bytes.size()) return;
    ScanJson(all.substr(20, size_t(length)));
  }
};

bool Readable(const std::string& path, Guard& g, bool refuse) {
  std::error_code ec;
  const fs::path real = fs::weakly_canonical(fs::absolute(fs::path(path), ec), ec);
  if (ec || !Inside(real, g.root)) {
    if (refuse) g.Refuse("'" + path + "' is outside the scene's folder " + g.root.string());
    return false;
  }
  return fs::is_regular_file(real, ec);  // not a folder, device or pipe, which could never end
}

bool FileExists(const std::string& path, void* user) { return Readable(path, *static_cast<Guard*>(user), false); }

std::string ExpandFilePath(const std::string& path, void*) { return path; }

bool ReadWholeFile(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  Guard& g = *static_cast<Guard*>(user);
  if (path == g.scene.string()) {
    if (!tinygltf::ReadWholeFile(out, err, path, nullptr)) return false;
    g.ScanFile(*out);
  } else if (!Readable(path, g, true) || !tinygltf::ReadWholeFile(out, err, path, nullptr)) {
    return false;
  }
  if (g.refusal.empty()) return true;
  if (err) *err += g.refusal;
  out->clear();
  return false;
}

bool WriteWholeFile(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "vircam reads glTF files, it never writes through the loader";
  return false;
}

// Width and height from a PNG's IHDR or a JPEG's SOF marker (glTF's two image formats): stb_image's
// header check refuses sizes past 2^30 bytes with only "unknown image type", so the claim is read
// here to say what the file claims.
std::optional<std::pair<uint32_t, uint32_t>> ClaimedSize(const unsigned char* b, size_t n) {
  auto be16 = [&](size_t at) { return uint32_t(b[at]) << 8 | b[at + 1]; };
  auto be32 = [&](size_t at) { return be16(at) << 16 | be16(at + 2); };
  if (n >= 24 && std::memcmp(b, "\x89PNG\r\n\x1a\n", 8) == 0 && std::memcmp(b + 12, "IHDR", 4) == 0)
    return std::pair{be32(16), be32(20)};
  if (n < 4 || b[0] != 0xFF || b[1] != 0xD8) return std::nullopt;
  for (size_t at = 2; at + 9 <= n;) {  // JPEG segments: FF xx, 2-byte length (SOI/EOI have none)
    if (b[at] != 0xFF) return std::nullopt;
    const unsigned char marker = b[at + 1];
    if (marker == 0xFF) { ++at; continue; }  // fill byte
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) return std::pair{be16(at + 7), be16(at + 5)};
    at += 2 + be16(at + 2);
  }
  return std::nullopt;
}

// tinygltf's stb_image decode (channels as stored, 16 bits where the file has them), after the
// header's size is checked against the pixel limit.
bool DecodeImage(tinygltf::Image* image, const int index, std::string* err, std::string*, int req_width, int req_height,
                 const unsigned char* bytes, int size, void* user) {
  Guard& g = *static_cast<Guard*>(user);
  const std::string name = "image " + std::to_string(index) + (image->uri.empty() ? "" : " ('" + Shown(image->uri) + "')");
  auto fail = [&](const std::string& why) {
    if (err) *err += name + " " + why + "\n";
    return false;
  };
  int w = 0, h = 0, comp = 0;
  if (const auto claim = ClaimedSize(bytes, size_t(std::max(size, 0)))) {
    w = int(std::min<uint32_t>(claim->first, INT32_MAX));
    h = int(std::min<uint32_t>(claim->second, INT32_MAX));
  } else if (!stbi_info_from_memory(bytes, size, &w, &h, &comp)) {
    return fail(std::string("is not an image stb_image can decode (") + stbi_failure_reason() + ")");
  }
  if (const std::string why = ImageSizeRefusal(w, h, g.limits); !why.empty()) {
    g.Refuse(name + "'s header " + why);
    return fail(why);
  }
  bool wide = stbi_is_16_bit_from_memory(bytes, size);
  void* data = wide ? stbi_load_16_from_memory(bytes, size, &w, &h, &comp, 0) : nullptr;
  if (data == nullptr) {  // as tinygltf: 8 bits where 16 do not decode
    wide = false;
    data = stbi_load_from_memory(bytes, size, &w, &h, &comp, 0);
  }
  if (data == nullptr) return fail(std::string("does not decode: ") + stbi_failure_reason());
  if (w < 1 || h < 1 || (req_width > 0 && req_width != w) || (req_height > 0 && req_height != h)) {
    stbi_image_free(data);
    return fail("has a size that does not match its declared width and height");
  }
  image->width = w;
  image->height = h;
  image->component = comp;
  image->bits = wide ? 16 : 8;
  image->pixel_type = wide ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT : TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
  const size_t n = size_t(w) * size_t(h) * size_t(comp) * size_t(wide ? 2 : 1);
  image->image.assign(static_cast<const unsigned char*>(data), static_cast<const unsigned char*>(data) + n);
  stbi_image_free(data);
  return true;
}

}  // namespace

tinygltf::Model Load(const std::filesystem::path& path, bool decode_images) {
  Guard g;
  g.scene = path;
  g.binary = Lower(path.extension().string()) == ".glb";
  try {
    g.limits = CurrentInputLimits();
  } catch (const std::invalid_argument& e) {
    Fail(path, e.what());
  }
  std::error_code ec;
  g.root = fs::weakly_canonical(fs::absolute(path.parent_path().empty() ? fs::path(".") : path.parent_path(), ec), ec);
  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks({&FileExists, &ExpandFilePath, &ReadWholeFile, &WriteWholeFile, &g});
  if (decode_images) loader.SetImageLoader(&DecodeImage, &g);
  else loader.SetImageLoader(&SkipImage, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const bool ok = g.binary ? loader.LoadBinaryFromFile(&model, &err, &warn, path.string())
                           : loader.LoadASCIIFromFile(&model, &err, &warn, path.string());
  // A refused URI or image is the reason, whatever tinygltf made of the failed read (for an
  // image it only warns and goes on).
  if (!g.refusal.empty()) Fail(path, "refused: " + g.refusal + " (docs/formats.md, \"Untrusted files\")");
  if (!ok) Fail(path, "cannot read glTF: " + (err.empty() ? std::string("unknown error") : err));
  return model;
}

}  // namespace vircam::gltf
