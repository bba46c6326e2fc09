#pragma once
/// @file
/// What the binding files share: conversions between Python objects and navmap's small value
/// types, numpy arrays made and read through the buffer protocol, and one Bind function per
/// file. numpy's C API is not used (pybind11/numpy.h of pybind11 2.10 reads numpy 2's dtype
/// layout wrongly): arrays are made by numpy.empty and filled through their buffer.

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "navmap/geometry/pose2.hpp"

namespace navmap::python {

namespace py = pybind11;
using namespace pybind11::literals;  // "name"_a

/// A new C-contiguous numpy array of `shape` and numpy type `dtype` ("float64", "int32",
/// "uint8", "bool"), uninitialised; `data` points at its first element.
py::object NewArray(const std::vector<py::ssize_t>& shape, const char* dtype, void*& data);

/// A float64 array of shape (rows, cols) holding `values` (row-major, rows * cols of them).
py::object DoubleArray(const double* values, py::ssize_t rows, py::ssize_t cols);
/// A 1-D float64 array.
inline py::object DoubleArray(const std::vector<double>& values) {
  return DoubleArray(values.data(), static_cast<py::ssize_t>(values.size()), -1);
}

/// The values of a 1-D array-like of numbers (numpy array, list, tuple, ...) as doubles.
/// Throws ValueError naming `what` when it is not one-dimensional.
std::vector<double> Doubles(py::handle values, const char* what);
/// The rows of a 2-D array-like of `cols` columns, row-major; `rows` is set to their number.
std::vector<double> DoubleRows(py::handle values, py::ssize_t cols, const char* what,
                               py::ssize_t& rows);

/// A 2x2 or 3x3 matrix as a float64 numpy array.
template <int N>
py::object MatrixArray(const Eigen::Matrix<double, N, N>& m) {
  double v[N * N];
  for (int r = 0; r < N; ++r) {
    for (int c = 0; c < N; ++c) v[r * N + c] = m(r, c);
  }
  return DoubleArray(v, N, N);
}
/// A 3x3 matrix from an array-like of shape (3, 3).
Eigen::Matrix3d Matrix3From(py::handle values, const char* what);

void BindErrors(py::module_& m);
void BindGeometry(py::module_& m);
void BindSegmentation(py::module_& m);
void BindMap(py::module_& m);
void BindMapping(py::module_& m);
void BindLog(py::module_& m);
void BindEval(py::module_& m);

}  // namespace navmap::python

namespace pybind11::detail {

/// A point (Eigen::Vector2d) is a tuple (x, y) in Python; any sequence of two numbers (a list,
/// a numpy array) is accepted.
template <>
struct type_caster<Eigen::Vector2d> {
  PYBIND11_TYPE_CASTER(Eigen::Vector2d, _("tuple[float, float]"));

  bool load(handle src, bool convert) {
    if (!src || PyUnicode_Check(src.ptr()) || !PySequence_Check(src.ptr())) return false;
    const sequence seq = reinterpret_borrow<sequence>(src);
    if (seq.size() != 2) return false;
    make_caster<double> x, y;
    if (!x.load(seq[0], convert) || !y.load(seq[1], convert)) return false;
    value = Eigen::Vector2d(cast_op<double>(x), cast_op<double>(y));
    return true;
  }
  static handle cast(const Eigen::Vector2d& p, return_value_policy, handle) {
    return make_tuple(p.x(), p.y()).release();
  }
};

}  // namespace pybind11::detail
