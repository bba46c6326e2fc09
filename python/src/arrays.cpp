/// @file
/// numpy arrays through the buffer protocol (bindings.hpp).

#include <cstring>
#include <string>

#include "bindings.hpp"

namespace navmap::python {
namespace {

/// A numpy function, looked up once. Never freed: the module's statics outlive the interpreter.
py::object& Numpy(const char* name) {
  static py::object* empty = new py::object(py::module_::import("numpy").attr("empty"));
  static py::object* contiguous =
      new py::object(py::module_::import("numpy").attr("ascontiguousarray"));
  return std::strcmp(name, "empty") == 0 ? *empty : *contiguous;
}

/// `values` as a C-contiguous float64 array's buffer (converted by numpy when it is not one).
py::buffer_info DoubleBuffer(py::handle values, const char* what) {
  if (PyObject_CheckBuffer(values.ptr()) != 0) {
    py::buffer_info info = py::reinterpret_borrow<py::buffer>(values).request();
    const bool contiguous =
        info.ndim == 0 || info.strides.back() == static_cast<py::ssize_t>(sizeof(double));
    if (info.format == "d" && contiguous &&
        (info.ndim < 2 || info.strides[0] == info.shape[1] * info.strides[1])) {
      return info;
    }
  }
  py::object converted;
  try {
    converted = Numpy("ascontiguousarray")(values, "dtype"_a = "float64");
  } catch (py::error_already_set& e) {
    throw py::type_error(std::string(what) + ": expected an array of numbers (" + e.what() + ")");
  }
  return py::reinterpret_borrow<py::buffer>(converted).request();
}

}  // namespace

py::object NewArray(const std::vector<py::ssize_t>& shape, const char* dtype, void*& data) {
  py::tuple dims(shape.size());
  for (std::size_t i = 0; i < shape.size(); ++i) dims[i] = shape[i];
  py::object array = Numpy("empty")(dims, dtype);
  data = py::reinterpret_borrow<py::buffer>(array).request(true).ptr;
  return array;
}

py::object DoubleArray(const double* values, py::ssize_t rows, py::ssize_t cols) {
  void* data = nullptr;
  py::object array =
      cols < 0 ? NewArray({rows}, "float64", data) : NewArray({rows, cols}, "float64", data);
  const py::ssize_t n = rows * (cols < 0 ? 1 : cols);
  if (n > 0) std::memcpy(data, values, static_cast<std::size_t>(n) * sizeof(double));
  return array;
}

std::vector<double> Doubles(py::handle values, const char* what) {
  const py::buffer_info info = DoubleBuffer(values, what);
  if (info.ndim != 1) {
    throw py::value_error(std::string(what) + ": expected a 1-D array, got " +
                          std::to_string(info.ndim) + " dimensions");
  }
  const auto* p = static_cast<const double*>(info.ptr);
  return std::vector<double>(p, p + info.shape[0]);
}

std::vector<double> DoubleRows(py::handle values, py::ssize_t cols, const char* what,
                               py::ssize_t& rows) {
  const py::buffer_info info = DoubleBuffer(values, what);
  if (info.ndim == 1 && info.shape[0] == 0) {
    rows = 0;
    return {};
  }
  if (info.ndim != 2 || info.shape[1] != cols) {
    throw py::value_error(std::string(what) + ": expected an array of shape (N, " +
                          std::to_string(cols) + ")");
  }
  rows = info.shape[0];
  const auto* p = static_cast<const double*>(info.ptr);
  return std::vector<double>(p, p + rows * cols);
}

Eigen::Matrix3d Matrix3From(py::handle values, const char* what) {
  py::ssize_t rows = 0;
  const std::vector<double> v = DoubleRows(values, 3, what, rows);
  if (rows != 3) throw py::value_error(std::string(what) + ": expected a 3x3 matrix");
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = v[static_cast<std::size_t>(r * 3 + c)];
  }
  return m;
}

}  // namespace navmap::python
