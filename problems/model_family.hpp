#pragma once
// Model families: how a scenario's `model:` section becomes a Model and its
// parameters.  Each family lives in one file problems/models/<stem>.cpp that
// defines `void register_model_family_<stem>()` calling register_model_family();
// CMake collects those files and generates the call list, so adding a family
// touches no other file.
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "problems/io/yaml_reader.hpp"

namespace ocplab::problems {

struct ModelSetup {
  std::shared_ptr<const core::Model> model;
  std::vector<double> parameters;
  /// Radius of the sphere enclosing the system around its reference point [m]
  /// (the r_clear of eq. 6.12), used by obstacle constraints.
  double clearance_radius = 0.0;
  /// The family's derived physical description for `ocplab model <scenario>`
  /// (e.g. mass, CoM, inertia and actuation matrices of a free-flyer assembly).
  nlohmann::json properties = nlohmann::json::object();
};

class ModelFamily {
 public:
  virtual ~ModelFamily() = default;
  [[nodiscard]] virtual std::string name() const = 0;
  [[nodiscard]] virtual std::string description() const = 0;
  /// Reads the family's keys of the `model` section (the `family` key is already
  /// consumed) and builds the model.  Errors go through section.fail(...).
  [[nodiscard]] virtual ModelSetup build(const io::YamlReader& section) const = 0;
  /// The name of the model's native input unit (e.g. "N"), accepted by the default
  /// input_from_unit besides ""; "" (the default) for none.
  [[nodiscard]] virtual std::string input_unit() const { return ""; }
  /// Converts an input value given in `unit` (e.g. "rpm") to the model's input
  /// units; the default knows only the native unit ("" or input_unit()) and fails otherwise.
  [[nodiscard]] virtual double input_from_unit(double value, const std::string& unit,
                                               const io::YamlReader& where) const;
  /// A second unit in which run files also report the inputs (the free-flyer's
  /// "rpm"); "" (the default) for none.
  [[nodiscard]] virtual std::string report_unit() const { return ""; }
  /// An input value (model units) in report_unit().
  [[nodiscard]] virtual double input_to_report_unit(double value) const { return value; }
};

/// A family's optional scalar key: its finite value when it passes `ok`, `fallback` when the
/// key is absent; otherwise fails at the key with "<requirement> (got <value>)".
double read_family_scalar(const io::YamlReader& section, const std::string& key, double fallback,
                          const std::function<bool(double)>& ok, const std::string& requirement);

/// Registers a family (throws std::logic_error on a duplicate name).
void register_model_family(std::shared_ptr<const ModelFamily> family);
/// The family of that name; ValidationError listing the known ones otherwise.
const ModelFamily& model_family(const std::string& name, const std::string& field = "model.family");
std::vector<std::string> model_family_names();

}  // namespace ocplab::problems
