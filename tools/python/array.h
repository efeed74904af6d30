#pragma once
// NumPy <-> vircam conversions that several areas of the Python module take (tools/python/*.cpp):
// point arrays (..., D) and rows (N, D) as float64 / Eigen, images (HxW, HxWxC, NxHxWxC) as
// vircam::Image views or copies, and the texts of their errors (docs/api.md). A wrong type or
// dtype is a TypeError, a wrong shape a ValueError naming the argument and its shape.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/image.h"

namespace vircam::python {

namespace py = pybind11;

std::string ShapeText(const py::array& a);  // "(2, 3)", "(4,)"
std::string Number(double v);               // %.17g: round-trips a double

// (..., D) float64 points; the leading shape is kept for the results.
py::array_t<double, py::array::c_style> Points(const py::handle& obj, py::ssize_t dim, const char* what);
std::vector<py::ssize_t> LeadingShape(const py::array& a, py::ssize_t last);

// (N, 3) / (N, 2) float64 rows as Eigen vectors (one copy: the solvers take spans of vectors).
std::vector<Eigen::Vector3d> Vectors3(const py::handle& obj, const char* what);
std::vector<Eigen::Vector2d> Vectors2(const py::handle& obj, const char* what);
py::array_t<double> Rows3(const std::vector<Eigen::Vector3d>& v);

// A (N, 3) array of `T`, copied (meshes are set up once, not on the hot path).
template <typename T>
py::array_t<T, py::array::c_style> Rows(const py::handle& obj, py::ssize_t dim, const char* what) {
  auto a = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a) throw py::type_error(std::string(what) + " must be an array of numbers");
  if (a.ndim() != 2 || a.shape(1) != dim)
    throw py::value_error(std::string(what) + " must have shape (N, " + std::to_string(dim) + "), got " + ShapeText(a));
  return a;
}

// A read-only (N, dim) view of a vector of fixed-size Eigen vectors inside `owner` (no copy).
template <typename V>
py::array RowsView(const std::vector<V>& v, const py::handle& owner) {
  using S = typename V::Scalar;
  py::array a(py::dtype::of<S>(), std::vector<py::ssize_t>{py::ssize_t(v.size()), V::RowsAtCompileTime},
              std::vector<py::ssize_t>{py::ssize_t(sizeof(V)), py::ssize_t(sizeof(S))}, v.empty() ? nullptr : v.data(),
              owner);
  a.attr("flags").attr("writeable") = false;
  return a;
}

// ---- images ----------------------------------------------------------------------------------

std::optional<PixelType> PixelTypeOf(const py::array& a);
py::dtype DtypeOf(PixelType t);

// Images as the remap reads them: HxW (one channel), HxWxC or a batch NxHxWxC, C in 1..4,
// uint8 / uint16 / float32, viewed in place when in C order.
struct ImageArg {
  py::array array;  // C-contiguous: the caller's own, or a contiguous copy of it
  bool batch = false, has_channels = false;
  int n = 1, height = 0, width = 0, channels = 1;
  PixelType type = PixelType::U8;
  ImageView view(int i) const {
    const size_t bytes = size_t(width) * height * channels * BytesPerChannel(type);
    return ImageView(width, height, channels, type, static_cast<const std::byte*>(array.data()) + i * bytes);
  }
};

ImageArg ParseImages(const py::handle& obj, const char* what);

// Keeps an Image's pixels alive as a NumPy array's memory (no copy).
py::array ArrayFromImage(Image&& image, bool keep_channel_axis);

// One image (HxW or HxWxC), copied.
Image ImageFromArray(const py::handle& obj);

}  // namespace vircam::python
