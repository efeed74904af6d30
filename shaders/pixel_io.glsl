// Pixel loads and stores of the kernels, for every storage format (PIXEL_U8 / PIXEL_U16 /
// PIXEL_F32, CHANNELS channels, tightly packed, interleaved). The includer defines
// in_words(i) (read 32-bit word i of the input) and out_word(i, v) (write word i of the output)
// before including it. With PIXEL_IO_RGBX defined, 8-bit RGB is also *written* as RGBx (one word
// per pixel), the device layout of 8-bit RGB inputs (the mip pyramid kernel writes inputs).
// One input pixel (channels in x, y, z, w) with as few 32-bit loads as its layout allows: the
// loads are gathers, the main cost of sampling. 8-bit RGB is uploaded as RGBx (one word per
// pixel, engine/ops/remap.cpp); 16-bit RGB has a spare word past the image, so the second word
// of the last pixel can be read.
#if defined(PIXEL_U8)
const float kMaxValue = 255.0;
vec4 load_pixel(uint i) {
  if (CHANNELS == 1) return vec4(float((in_words(i >> 2) >> ((i & 3u) * 8u)) & 0xffu), 0.0, 0.0, 0.0);
  if (CHANNELS == 4) return unpackUnorm4x8(in_words(i)) * 255.0;
  if (CHANNELS == 2) return vec4(unpackUnorm4x8(in_words(i >> 1) >> ((i & 1u) * 16u)).xy * 255.0, 0.0, 0.0);
  return vec4(unpackUnorm4x8(in_words(i)).xyz * 255.0, 0.0);  // RGB is stored as RGBx: one word
}
#elif defined(PIXEL_U16)
const float kMaxValue = 65535.0;
vec2 u16x2(uint w) { return vec2(float(w & 0xffffu), float(w >> 16)); }
vec4 load_pixel(uint i) {
  if (CHANNELS == 1) return vec4(float((in_words(i >> 1) >> ((i & 1u) * 16u)) & 0xffffu), 0.0, 0.0, 0.0);
  if (CHANNELS == 2) return vec4(u16x2(in_words(i)), 0.0, 0.0);
  if (CHANNELS == 4) return vec4(u16x2(in_words(2u * i)), u16x2(in_words(2u * i + 1u)));
  uint h = 3u * i;  // RGB: 3 half-words from half-word h
  uint w0 = in_words(h >> 1);
  uint w1 = in_words((h >> 1) + 1u);
  return (h & 1u) == 0u ? vec4(u16x2(w0), float(w1 & 0xffffu), 0.0) : vec4(float(w0 >> 16), u16x2(w1), 0.0);
}
#elif defined(PIXEL_F32)
vec4 load_pixel(uint i) {
  uint b = i * uint(CHANNELS);
  vec4 v = vec4(uintBitsToFloat(in_words(b)), 0.0, 0.0, 0.0);
  if (CHANNELS > 1) v.y = uintBitsToFloat(in_words(b + 1u));
  if (CHANNELS > 2) v.z = uintBitsToFloat(in_words(b + 2u));
  if (CHANNELS > 3) v.w = uintBitsToFloat(in_words(b + 3u));
  return v;
}
#else
#error "define PIXEL_U8, PIXEL_U16 or PIXEL_F32"
#endif

#if defined(PIXEL_U8)
uint q(float v) { return uint(clamp(round(v), 0.0, kMaxValue)); }
uint pack4(float a, float b, float c, float d) { return q(a) | (q(b) << 8u) | (q(c) << 16u) | (q(d) << 24u); }
#elif defined(PIXEL_U16)
uint q(float v) { return uint(clamp(round(v), 0.0, kMaxValue)); }
uint pack2(float a, float b) { return q(a) | (q(b) << 16u); }
#endif

// Writes the CHANNELS values of 4 consecutive pixels, starting at the word of pixel `first`
// (first is a multiple of 4, so that word boundary is exact for every channel count and type).
void store4(uint first, vec4 v0, vec4 v1, vec4 v2, vec4 v3) {
#if defined(PIXEL_U8)
  uint b = first * uint(CHANNELS) / 4u;
  if (CHANNELS == 1) {
    out_word(b, pack4(v0.x, v1.x, v2.x, v3.x));
  } else if (CHANNELS == 2) {
    out_word(b, pack4(v0.x, v0.y, v1.x, v1.y));
    out_word(b + 1u, pack4(v2.x, v2.y, v3.x, v3.y));
  } else if (CHANNELS == 3) {
#if defined(PIXEL_IO_RGBX)
    b = first;
    out_word(b, pack4(v0.x, v0.y, v0.z, 0.0));
    out_word(b + 1u, pack4(v1.x, v1.y, v1.z, 0.0));
    out_word(b + 2u, pack4(v2.x, v2.y, v2.z, 0.0));
    out_word(b + 3u, pack4(v3.x, v3.y, v3.z, 0.0));
    return;
#endif
    out_word(b, pack4(v0.x, v0.y, v0.z, v1.x));
    out_word(b + 1u, pack4(v1.y, v1.z, v2.x, v2.y));
    out_word(b + 2u, pack4(v2.z, v3.x, v3.y, v3.z));
  } else {
    out_word(b, pack4(v0.x, v0.y, v0.z, v0.w));
    out_word(b + 1u, pack4(v1.x, v1.y, v1.z, v1.w));
    out_word(b + 2u, pack4(v2.x, v2.y, v2.z, v2.w));
    out_word(b + 3u, pack4(v3.x, v3.y, v3.z, v3.w));
  }
#elif defined(PIXEL_U16)
  uint b = first * uint(CHANNELS) / 2u;
  if (CHANNELS == 1) {
    out_word(b, pack2(v0.x, v1.x));
    out_word(b + 1u, pack2(v2.x, v3.x));
  } else if (CHANNELS == 2) {
    out_word(b, pack2(v0.x, v0.y));
    out_word(b + 1u, pack2(v1.x, v1.y));
    out_word(b + 2u, pack2(v2.x, v2.y));
    out_word(b + 3u, pack2(v3.x, v3.y));
  } else if (CHANNELS == 3) {
    out_word(b, pack2(v0.x, v0.y));
    out_word(b + 1u, pack2(v0.z, v1.x));
    out_word(b + 2u, pack2(v1.y, v1.z));
    out_word(b + 3u, pack2(v2.x, v2.y));
    out_word(b + 4u, pack2(v2.z, v3.x));
    out_word(b + 5u, pack2(v3.y, v3.z));
  } else {
    out_word(b, pack2(v0.x, v0.y));
    out_word(b + 1u, pack2(v0.z, v0.w));
    out_word(b + 2u, pack2(v1.x, v1.y));
    out_word(b + 3u, pack2(v1.z, v1.w));
    out_word(b + 4u, pack2(v2.x, v2.y));
    out_word(b + 5u, pack2(v2.z, v2.w));
    out_word(b + 6u, pack2(v3.x, v3.y));
    out_word(b + 7u, pack2(v3.z, v3.w));
  }
#else
  uint b = first * uint(CHANNELS);
  uint c = uint(CHANNELS);
  for (uint k = 0u; k < c; ++k) {
    out_word(b + k, floatBitsToUint(v0[k]));
    out_word(b + c + k, floatBitsToUint(v1[k]));
    out_word(b + 2u * c + k, floatBitsToUint(v2[k]));
    out_word(b + 3u * c + k, floatBitsToUint(v3[k]));
  }
#endif
}

