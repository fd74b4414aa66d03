// ocplab.Scenario: problems::Scenario with the strict loader behind every change.
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <limits>
#include <sstream>

#include "bindings.hpp"
#include "control/run_files.hpp"
#include "control/sweep.hpp"
#include "core/validation.hpp"
#include "problems/data_directory.hpp"
#include "problems/scenario.hpp"

namespace ocplab::python {
namespace {

using problems::Scenario;

py::object scalar_to_python(const YAML::Node& n) {
  const std::string& text = n.Scalar();
  if (n.Tag() == "!") return py::str(text);  // quoted: a string whatever it looks like
  if (text.empty() || text == "~" || text == "null" || text == "Null" || text == "NULL") return py::none();
  if (text == "true" || text == "True" || text == "TRUE") return py::bool_(true);
  if (text == "false" || text == "False" || text == "FALSE") return py::bool_(false);
  try {
    std::size_t used = 0;
    const long long v = std::stoll(text, &used);
    if (used == text.size()) return py::int_(v);
  } catch (const std::exception&) {
  }
  if (text == ".inf" || text == "+.inf" || text == ".Inf") return py::float_(std::numeric_limits<double>::infinity());
  if (text == "-.inf" || text == "-.Inf") return py::float_(-std::numeric_limits<double>::infinity());
  if (text == ".nan" || text == ".NaN") return py::float_(std::numeric_limits<double>::quiet_NaN());
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return py::float_(v);
  } catch (const std::exception&) {
  }
  return py::str(text);
}

py::object node_to_python(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined: return py::none();
    case YAML::NodeType::Scalar: return scalar_to_python(n);
    case YAML::NodeType::Sequence: {
      py::list out;
      for (const YAML::Node& e : n) out.append(node_to_python(e));
      return out;
    }
    case YAML::NodeType::Map: {
      py::dict out;
      for (const auto& kv : n) out[py::str(kv.first.Scalar())] = node_to_python(kv.second);
      return out;
    }
  }
  return py::none();
}

std::vector<std::string> split_key(const std::string& key) {
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string part; std::getline(ss, part, '.');) parts.push_back(part);
  return parts;
}

/// The resolved value at `key` ("controller.N", "obstacles.0.center"); nullopt if none.
std::optional<py::object> lookup(const Scenario& s, const std::string& key) {
  YAML::Node node = YAML::Load(problems::scenario_yaml(s));
  for (const std::string& part : split_key(key)) {
    if (node.IsMap()) {
      if (!node[part]) return std::nullopt;
      node.reset(node[part]);
    } else if (node.IsSequence()) {
      std::size_t used = 0;
      std::size_t index = 0;
      try {
        index = std::stoul(part, &used);
      } catch (const std::exception&) {
        return std::nullopt;
      }
      if (used != part.size() || index >= node.size()) return std::nullopt;
      node.reset(node[index]);
    } else {
      return std::nullopt;
    }
  }
  return node_to_python(node);
}

/// The scenario with key = value (the value as YAML: JSON is YAML), validated.
Scenario with_values(const Scenario& s, const py::dict& values) {
  control::Overrides overrides;
  for (const auto& [k, v] : values) {
    const std::string key = py::str(k).cast<std::string>();
    overrides.emplace_back(key, to_json(v, key).dump());
  }
  return control::apply_overrides(s, overrides, "");
}

/// s[key] = value, assigned only once the whole scenario is valid.
void set_key(Scenario& s, const std::string& key, const py::object& value) {
  py::dict d;
  d[py::str(key)] = value;
  s = with_values(s, d);
}

}  // namespace

problems::Scenario scenario_of(const py::handle& scenario) {
  if (py::isinstance<Scenario>(scenario)) return scenario.cast<Scenario>();
  if (py::isinstance<py::str>(scenario)) {
    return problems::load_scenario(problems::resolve_scenario(scenario.cast<std::string>()));
  }
  if (py::hasattr(scenario, "__fspath__")) {
    return problems::load_scenario(py::str(scenario.attr("__fspath__")()).cast<std::string>());
  }
  throw py::type_error("scenario: expected an ocplab.Scenario, a shipped scenario's name or a file path");
}

void bind_scenario(py::module_& m) {
  py::class_<Scenario>(m, "Scenario",
                       "A scenario: loaded by name or path, read and changed by key path (every change goes "
                       "through the strict loader; a bad key or value raises ValidationError naming it).")
      .def_static(
          "load",
          [](const std::string& name_or_path) {
            return problems::load_scenario(problems::resolve_scenario(name_or_path));
          },
          py::arg("name_or_path"), "A shipped scenario by name ('step', 'formation_transport') or a YAML file")
      .def_static(
          "from_yaml", [](const std::string& text, const std::string& name) {
            return problems::load_scenario_from_string(text, name);
          },
          py::arg("text"), py::arg("name") = "scenario", "A scenario from YAML text")
      .def_property_readonly("name", [](const Scenario& s) { return s.name; })
      .def_property_readonly("description", [](const Scenario& s) { return s.description; })
      .def_property_readonly("file", [](const Scenario& s) { return s.file; },
                             "The file it was loaded from ('' for text); phases resolve next to it")
      .def_property_readonly("source_yaml", [](const Scenario& s) { return s.source_yaml; },
                             "The text as written, with the changes made so far")
      .def_property_readonly("model_family", [](const Scenario& s) { return s.model_family; })
      .def(
          "get",
          [](const Scenario& s, const std::string& key, py::object default_value) {
            return lookup(s, key).value_or(std::move(default_value));
          },
          py::arg("key"), py::arg("default") = py::none(),
          "The resolved value at a key path (defaults included), or `default`")
      .def("__getitem__",
           [](const Scenario& s, const std::string& key) {
             if (auto v = lookup(s, key)) return *v;
             throw py::key_error(key);
           })
      .def("__contains__", [](const Scenario& s, const std::string& key) { return lookup(s, key).has_value(); })
      .def("set", &set_key, py::arg("key"), py::arg("value"), "Sets one key path (validated; unchanged on error)")
      .def("__setitem__", &set_key)
      .def(
          "update", [](Scenario& s, const py::dict& values) { s = with_values(s, values); }, py::arg("values"),
          "Sets several key paths at once (validated together; unchanged on error)")
      .def(
          "with_values", [](const Scenario& s, const py::dict& values) { return with_values(s, values); },
          py::arg("values"), "A changed copy (this one unchanged)")
      .def("copy", [](const Scenario& s) { return s; })
      .def("yaml", [](const Scenario& s) { return problems::scenario_yaml(s); },
           "The resolved scenario as YAML (every default written out; loads back to the same values)")
      .def(
          "write", [](const Scenario& s, const std::string& path) {
            control::write_file_atomically(path, problems::scenario_yaml(s));
          },
          py::arg("path"), "Writes yaml() to a file (atomically)")
      .def("__repr__", [](const Scenario& s) {
        return "<ocplab.Scenario '" + s.name + "' (" + s.model_family + ")" + (s.file.empty() ? "" : " from " + s.file) +
               ">";
      });
  m.def("shipped_scenarios", &problems::shipped_scenarios, "The names of the shipped scenarios");
  m.def("data_directory", &problems::data_directory, "Where the shipped scenarios and report scripts are");
}

}  // namespace ocplab::python
