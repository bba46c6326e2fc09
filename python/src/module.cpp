/// @file
/// The module navmap._navmap, and navmap's exceptions as Python exceptions:
/// navmap.Error (RuntimeError), navmap.InvalidArgument (Error and ValueError, with
/// `violations`: (field, value, rule) tuples) and navmap.ParseError (Error and ValueError,
/// with `file` and `line`), each with the C++ message.

#include <exception>
#include <string>

#include "bindings.hpp"
#include "navmap/error.hpp"

namespace navmap::python {
namespace {

/// A new exception class `name` of module `m` deriving from `bases`.
py::object NewException(py::module_& m, const char* name, const py::tuple& bases, const char* doc) {
  const std::string full = std::string("navmap.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(full.c_str(), doc, bases.ptr(), nullptr);
  if (type == nullptr) throw py::error_already_set();
  py::object cls = py::reinterpret_steal<py::object>(type);
  m.attr(name) = cls;
  return cls;
}

/// Raises an instance of `cls` with `message`, after `set` has given it its attributes.
template <typename Set>
void Raise(const py::object& cls, const char* message, Set set) {
  py::object e = cls(message);
  set(e);
  PyErr_SetObject(cls.ptr(), e.ptr());
}

}  // namespace

void BindErrors(py::module_& m) {
  // Never freed: the translator may run until the interpreter ends.
  static py::object* error = nullptr;
  static py::object* invalid = nullptr;
  static py::object* parse = nullptr;
  const py::object runtime = py::reinterpret_borrow<py::object>(PyExc_RuntimeError);
  const py::object value = py::reinterpret_borrow<py::object>(PyExc_ValueError);
  error = new py::object(NewException(m, "Error", py::make_tuple(runtime),
                                      "Base of every exception navmap raises."));
  invalid = new py::object(NewException(
      m, "InvalidArgument", py::make_tuple(*error, value),
      "Invalid parameters: the message lists every broken rule, one a line; `violations` "
      "holds them as (field, value, rule) tuples."));
  parse = new py::object(NewException(
      m, "ParseError", py::make_tuple(*error, value),
      "A file that cannot be opened, read or parsed: the message is 'file:line: what'; "
      "`file` and `line` (0: the file as a whole) hold its parts."));
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ParseError& e) {
      Raise(*parse, e.what(), [&](py::object& o) {
        o.attr("file") = e.file();
        o.attr("line") = e.line();
      });
    } catch (const InvalidArgument& e) {
      Raise(*invalid, e.what(), [&](py::object& o) {
        py::list v;
        for (const Violation& x : e.violations()) v.append(py::make_tuple(x.field, x.value, x.rule));
        o.attr("violations") = v;
      });
    } catch (const Error& e) {
      Raise(*error, e.what(), [](py::object&) {});
    }
  });
}

}  // namespace navmap::python

PYBIND11_MODULE(_navmap, m) {
  namespace nb = navmap::python;
  m.doc() =
      "navmap: 2D laser scan segmentation (SEF, LT, IEPF) and incremental polygonal navigation "
      "maps. Import the package `navmap`, not this module.";
  nb::BindErrors(m);
  nb::BindGeometry(m);
  nb::BindSegmentation(m);
  nb::BindMap(m);
  nb::BindMapping(m);
  nb::BindLog(m);
  nb::BindEval(m);
}
