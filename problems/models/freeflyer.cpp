// Model family "freeflyer": the Space CoBot configurations of the thesis with the
// prediction model of eqs. 4.1/4.22/4.34 (inputs: rotor forces in N).
//
//   model:
//     family: freeflyer
//     configuration: single | payload | formation | pair
//     clearance_radius: 0.5      # r_clear of eq. 6.12 [m] (default: per configuration)
#include <cmath>
#include <memory>

#include "core/validation.hpp"

#include "problems/freeflyer/assembly_report.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/freeflyer_model.hpp"
#include "problems/model_family.hpp"

namespace ocplab::problems {
namespace {

class FreeFlyerFamily : public ModelFamily {
 public:
  std::string name() const override { return "freeflyer"; }
  std::string description() const override {
    return "Space CoBot rigid assemblies (single, payload, formation with payload, pair without payload)";
  }

  ModelSetup build(const io::YamlReader& section) const override {
    const std::string config =
        section["configuration"].as_enum({"single", "payload", "formation", "pair"});
    const freeflyer::RigidAssembly assembly =
        config == "pair" ? freeflyer::pair_configuration() : freeflyer::configuration_by_name(config);
    auto model = std::make_shared<freeflyer::FreeFlyerModel>(freeflyer::FreeFlyerModel::for_assembly(assembly));
    ModelSetup setup;
    setup.parameters = model->parameters(assembly);
    setup.properties = freeflyer::assembly_json(assembly);
    setup.properties["configuration"] = config;
    setup.model = std::move(model);
    // Thesis Secs. 6.5-6.6: 0.5 m for a single vehicle (with or without its payload), 1 m for a formation.
    const double default_clearance = (config == "formation" || config == "pair") ? 1.0 : 0.5;
    setup.clearance_radius = section.get_double("clearance_radius", default_clearance);
    if (!(setup.clearance_radius >= 0.0) || !std::isfinite(setup.clearance_radius)) {
      section["clearance_radius"].fail("must be finite and non-negative (got " +
                                       core::format_number(setup.clearance_radius) + ")");
    }
    return setup;
  }

  double input_from_unit(double value, const std::string& unit, const io::YamlReader& where) const override {
    // Every vehicle of the family is a Space CoBot, so one lambda_rpm serves all.
    if (unit == "rpm") return freeflyer::rpm_to_force(value, freeflyer::space_cobot().lambda_rpm);
    if (unit.empty() || unit == "N") return value;
    where.fail("unknown input unit '" + unit + "' (expected N or rpm)");
  }

  std::string report_unit() const override { return "rpm"; }
  double input_to_report_unit(double value) const override {
    return freeflyer::force_to_rpm(value, freeflyer::space_cobot().lambda_rpm);
  }
};

}  // namespace

void register_model_family_freeflyer() { register_model_family(std::make_shared<FreeFlyerFamily>()); }

}  // namespace ocplab::problems
