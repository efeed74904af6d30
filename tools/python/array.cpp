#include "tools/python/array.h"

#include <cmath>
#include <cstdio>
#include <cstring>

namespace vircam::python {

std::string ShapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

py::array_t<double, py::array::c_style> Points(const py::handle& obj, py::ssize_t dim, const char* what) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a) throw py::type_error(std::string(what) + " must be an array of numbers");
  if (a.ndim() < 1 || a.shape(a.ndim() - 1) != dim)
    throw py::value_error(std::string(what) + " must have shape (..., " + std::to_string(dim) + "), got " + ShapeText(a));
  return a;
}

std::vector<py::ssize_t> LeadingShape(const py::array& a, py::ssize_t last) {
  std::vector<py::ssize_t> s(a.shape(), a.shape() + a.ndim() - 1);
  if (last > 0) s.push_back(last);
  return s;
}

std::vector<Eigen::Vector3d> Vectors3(const py::handle& obj, const char* what) {
  auto a = Points(obj, 3, what);
  if (a.ndim() != 2) throw py::value_error(std::string(what) + " must have shape (N, 3), got " + ShapeText(a));
  std::vector<Eigen::Vector3d> v(size_t(a.shape(0)));
  for (size_t i = 0; i < v.size(); ++i) v[i] = Eigen::Vector3d(a.data()[3 * i], a.data()[3 * i + 1], a.data()[3 * i + 2]);
  return v;
}

std::vector<Eigen::Vector2d> Vectors2(const py::handle& obj, const char* what) {
  auto a = Points(obj, 2, what);
  if (a.ndim() != 2) throw py::value_error(std::string(what) + " must have shape (N, 2), got " + ShapeText(a));
  std::vector<Eigen::Vector2d> v(size_t(a.shape(0)));
  for (size_t i = 0; i < v.size(); ++i) v[i] = Eigen::Vector2d(a.data()[2 * i], a.data()[2 * i + 1]);
  return v;
}

py::array_t<double> Rows3(const std::vector<Eigen::Vector3d>& v) {
  py::array_t<double> a(std::vector<py::ssize_t>{py::ssize_t(v.size()), 3});
  for (size_t i = 0; i < v.size(); ++i)
    for (int k = 0; k < 3; ++k) a.mutable_data()[3 * i + k] = v[i][k];
  return a;
}

// ---- images ----------------------------------------------------------------------------------

std::optional<PixelType> PixelTypeOf(const py::array& a) {
  if (py::isinstance<py::array_t<uint8_t>>(a)) return PixelType::U8;
  if (py::isinstance<py::array_t<uint16_t>>(a)) return PixelType::U16;
  if (py::isinstance<py::array_t<float>>(a)) return PixelType::F32;
  return std::nullopt;
}

py::dtype DtypeOf(PixelType t) {
  switch (t) {
    case PixelType::U8: return py::dtype::of<uint8_t>();
    case PixelType::U16: return py::dtype::of<uint16_t>();
    case PixelType::F32: return py::dtype::of<float>();
  }
  return py::dtype::of<uint8_t>();
}

ImageArg ParseImages(const py::handle& obj, const char* what) {
  if (!py::isinstance<py::array>(obj))
    throw py::type_error(std::string(what) + " must be a NumPy array (HxW, HxWxC or NxHxWxC), got " +
                         py::str(obj.get_type().attr("__name__")).cast<std::string>());
  ImageArg a;
  a.array = py::reinterpret_borrow<py::array>(obj);
  const auto type = PixelTypeOf(a.array);
  if (!type)
    throw py::type_error(std::string(what) + " has dtype " + py::str(a.array.dtype()).cast<std::string>() +
                         ": use uint8, uint16 or float32");
  a.type = *type;
  const py::ssize_t nd = a.array.ndim();
  if (nd < 2 || nd > 4)
    throw py::value_error(std::string(what) + " has shape " + ShapeText(a.array) +
                          ": expected HxW, HxWxC or a batch NxHxWxC");
  a.batch = nd == 4;
  a.has_channels = nd >= 3;
  const py::ssize_t o = a.batch ? 1 : 0;
  a.n = a.batch ? int(a.array.shape(0)) : 1;
  a.height = int(a.array.shape(o));
  a.width = int(a.array.shape(o + 1));
  a.channels = a.has_channels ? int(a.array.shape(o + 2)) : 1;
  if (a.channels < 1 || a.channels > 4 || a.height < 1 || a.width < 1 || a.n < 1)
    throw py::value_error(std::string(what) + " has shape " + ShapeText(a.array) +
                          ": need a positive size and 1 to 4 channels (the last axis)");
  if (!(a.array.flags() & py::array::c_style)) a.array = py::array::ensure(a.array, py::array::c_style);
  return a;
}

py::array ArrayFromImage(Image&& image, bool keep_channel_axis) {
  auto* owned = new Image(std::move(image));
  py::capsule base(owned, [](void* p) { delete static_cast<Image*>(p); });
  std::vector<py::ssize_t> shape{owned->height, owned->width};
  if (keep_channel_axis) shape.push_back(owned->channels);
  return py::array(DtypeOf(owned->type), shape, owned->data.data(), base);
}

Image ImageFromArray(const py::handle& obj) {
  ImageArg a = ParseImages(obj, "image");
  if (a.batch) throw py::value_error("image has shape " + ShapeText(a.array) + ": expected one image, HxW or HxWxC");
  Image im(a.width, a.height, a.channels, a.type);
  std::memcpy(im.data.data(), a.array.data(), im.byte_size());
  return im;
}

}  // namespace vircam::python
