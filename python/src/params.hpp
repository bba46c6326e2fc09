#pragma once
/// @file
/// Parameter structs as Python classes, generated from their tables (navmap/params/table.hpp):
/// every field is a property of the same name (a number, a bool, a choice as its text such as
/// "iepf", a nested struct, None for an empty optional), and every class takes its fields as
/// keyword arguments, nested ones as objects or dicts (a dict changes the fields it names and
/// keeps the others): `IepfParams(merge=False, distance={"base_m": 0.05})`. An unknown field is a TypeError; the
/// rules are checked where C++ checks them (the component's constructor, or validate()), so a
/// broken one raises ValueError with the C++ message.

#include <pybind11/pybind11.h>

#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "bindings.hpp"
#include "navmap/params/table.hpp"

namespace navmap::python {

/// The Python name of a parameter struct (its table's kName, or the class name given to
/// BindParams for one without).
template <typename S>
struct ParamsName {
  static inline std::string value;
};

/// Fields set by hand (not in the table) of a parameter struct, by name.
template <typename S>
struct ExtraFields {
  static inline std::vector<std::string> names;
};

/// Whether S has its own `std::vector<Violation> Validate() const`.
template <typename S, typename = void>
struct HasValidate : std::false_type {};
template <typename S>
struct HasValidate<S, std::void_t<decltype(std::declval<const S&>().Validate())>>
    : std::is_same<decltype(std::declval<const S&>().Validate()), std::vector<Violation>> {};

template <typename S>
std::vector<std::string> FieldNames() {
  std::vector<std::string> names;
  params::ForEachField<S>([&](const auto& f) { names.emplace_back(f.name); });
  for (const auto& n : ExtraFields<S>::names) names.push_back(n);
  return names;
}

/// Sets the fields of `s` named by the keys of `values` (a dict or kwargs). Unknown names are a
/// TypeError listing the fields; values are converted by the properties' setters.
template <typename S>
void Assign(S& s, const py::dict& values) {
  if (values.empty()) return;
  const std::vector<std::string> names = FieldNames<S>();
  py::object self = py::cast(&s, py::return_value_policy::reference);
  for (const auto& item : values) {
    const std::string key = py::str(item.first);
    bool known = false;
    for (const auto& n : names) known = known || n == key;
    if (!known) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw py::type_error(ParamsName<S>::value + " has no field '" + key + "' (fields: " + list +
                           ")");
    }
    py::setattr(self, key.c_str(), item.second);
  }
}

/// `params` (an S, a dict or None) with `overrides` (keyword arguments) applied on top.
template <typename S>
S ParamsFrom(const py::object& params, const py::dict& overrides) {
  S s;
  if (py::isinstance<S>(params)) {
    s = params.cast<S>();
  } else if (py::isinstance<py::dict>(params)) {
    Assign(s, params.cast<py::dict>());
  } else if (!params.is_none()) {
    throw py::type_error("expected " + ParamsName<S>::value + ", a dict or None, got " +
                         std::string(py::str(py::type::handle_of(params).attr("__name__"))));
  }
  Assign(s, overrides);
  return s;
}

namespace detail {

inline std::string Doc(const char* help, const char* unit, const std::string& range) {
  std::string doc = help;
  if (unit != nullptr && *unit != '\0') doc += std::string(" [") + unit + "]";
  if (!range.empty()) doc += ", " + range;
  return doc;
}

template <typename S, typename C, typename F>
void DefField(C& cls, const F& f) {
  using params::IsNested;
  using params::IsNumber;
  using params::IsOptionalNumber;
  const auto member = f.member;
  if constexpr (IsNumber<F>::value) {
    using T = std::decay_t<decltype(std::declval<S&>().*member)>;
    cls.def_property(
        f.name, [member](const S& s) { return s.*member; },
        [member](S& s, T v) { s.*member = v; }, Doc(f.help, f.unit, f.range.Text()).c_str());
  } else if constexpr (IsOptionalNumber<F>::value) {
    cls.def_property(
        f.name, [member](const S& s) { return s.*member; },
        [member](S& s, std::optional<double> v) { s.*member = v; },
        (Doc(f.help, f.unit, f.range.Text()) + "; None: not given").c_str());
  } else if constexpr (IsNested<F>::value) {
    using T = std::decay_t<decltype(std::declval<S&>().*member)>;
    cls.def_property(
        f.name, [member](S& s) -> T& { return s.*member; },
        [member](S& s, const py::object& v) {
          // A dict changes the fields it names and keeps the others (the owner's defaults).
          if (!py::isinstance<py::dict>(v)) {
            s.*member = ParamsFrom<T>(v, py::dict());
            return;
          }
          T t = s.*member;
          Assign(t, v.cast<py::dict>());
          s.*member = t;
        },
        (std::string(f.help) + " (" + ParamsName<T>::value + ")").c_str());
  } else if constexpr (std::is_same_v<F, params::FlagField<S>>) {
    cls.def_property(
        f.name, [member](const S& s) { return s.*member; },
        [member](S& s, bool v) { s.*member = v; }, f.help);
  } else {
    const std::string field = ParamsName<S>::value + "." + f.name;
    const auto to_text = f.to_text;
    const auto from_text = f.from_text;
    const std::string names = f.names;
    cls.def_property(
        f.name, [member, to_text](const S& s) { return std::string(to_text(s.*member)); },
        [member, from_text, field, names](S& s, const std::string& text) {
          const auto parsed = from_text(text);
          if (!parsed) throw py::value_error(field + " = " + text + ": expected " + names);
          s.*member = *parsed;
        },
        (std::string(f.help) + ": " + f.names).c_str());
  }
}

/// The fields as a dict, nested structs as dicts.
template <typename S>
py::dict ToDict(const S& s) {
  py::dict out;
  py::object self = py::cast(&s, py::return_value_policy::reference);
  for (const auto& name : FieldNames<S>()) {
    py::object v = self.attr(name.c_str());
    if (py::hasattr(v, "to_dict")) v = v.attr("to_dict")();
    out[name.c_str()] = v;
  }
  return out;
}

}  // namespace detail

/// Binds S as the class `name` of `scope`, one property per table field (plus those the caller
/// adds and lists in ExtraFields<S>), with a keyword-argument constructor, to_dict(), repr,
/// equality and copy. A struct with a Validate() also gets validate(): the list of its broken
/// rules as (field, value, rule) tuples.
template <typename S>
py::class_<S> BindParams(py::handle scope, const char* name, const char* doc) {
  if (ParamsName<S>::value.empty()) ParamsName<S>::value = name;
  py::class_<S> cls(scope, name, doc);
  cls.def(py::init([](const py::kwargs& kwargs) {
            S s;
            Assign(s, kwargs);
            return s;
          }),
          "Every field has its default; keyword arguments set fields by name (nested ones from "
          "an object or a dict).");
  params::ForEachField<S>([&](const auto& f) { detail::DefField<S>(cls, f); });
  cls.def("to_dict", &detail::ToDict<S>, "The fields as a dict (nested structs as dicts).");
  cls.def("__repr__", [](const S& s) {
    std::string out = ParamsName<S>::value + "(";
    py::object self = py::cast(&s, py::return_value_policy::reference);
    bool first = true;
    for (const auto& n : FieldNames<S>()) {
      out += (first ? "" : ", ") + n + "=" + std::string(py::repr(self.attr(n.c_str())));
      first = false;
    }
    return out + ")";
  });
  cls.def("__eq__", [](const S& a, const py::object& b) {
    return py::isinstance<S>(b) && detail::ToDict(a).equal(detail::ToDict(b.cast<const S&>()));
  });
  cls.attr("__hash__") = py::none();
  cls.def("__copy__", [](const S& s) { return S(s); });
  cls.def("__deepcopy__", [](const S& s, const py::object&) { return S(s); });
  cls.def_property_readonly_static(
      "fields", [](const py::object&) { return FieldNames<S>(); }, "The field names, in order.");
  if constexpr (HasValidate<S>::value) {
    cls.def(
        "validate",
        [](const S& s) {
          py::list out;
          for (const Violation& v : s.Validate()) out.append(py::make_tuple(v.field, v.value, v.rule));
          return out;
        },
        "Every broken rule as (field, value, rule); empty when the parameters are valid.");
  }
  return cls;
}

}  // namespace navmap::python
