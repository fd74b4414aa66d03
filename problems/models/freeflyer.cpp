// Model family "freeflyer": the Space CoBot configurations of the thesis with the
// prediction model of eqs. 4.1/4.22/4.34 (inputs: rotor forces in N).
//
//   model:
//     family: freeflyer
//     configuration: single | payload | formation | pair   # or, instead, assembly:
//     assembly:                  # vehicles and payloads rigidly joined (docs/scenarios.md)
//       vehicles: [{name: cobot1, position: [0, -0.4, 0], orientation: [1, 0, 0, 0]}, ...]
//       payloads: [{name: box, shape: cuboid, mass: 6, size: [0.5, 0.8, 0.1], position: [0, 0, -0.2]}]
//     clearance_radius: 0.5      # r_clear of eq. 6.12 [m] (default: per configuration)
#include <Eigen/Geometry>
#include <cmath>
#include <algorithm>
#include <map>
#include <memory>

#include "core/validation.hpp"

#include "problems/freeflyer/assembly_report.hpp"
#include "problems/freeflyer/assembly_spec.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/freeflyer_model.hpp"
#include "problems/model_family.hpp"

namespace ocplab::problems {
namespace {

using io::YamlReader;

/// A 3-vector of finite numbers.
Eigen::Vector3d read_point(const YamlReader& r) {
  const Eigen::Vector3d v = r.as_vector(3);
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(v[k])) r.fail("must be finite (got " + core::format_number(v[k]) + ")");
  }
  return v;
}

/// `orientation`: a unit quaternion [w, x, y, z] (assembly frame <- body frame); identity if absent.
Eigen::Matrix3d read_orientation(const YamlReader& item) {
  const auto o = item.optional("orientation");
  if (!o) return Eigen::Matrix3d::Identity();
  const Eigen::Vector4d q = o->as_vector(4);
  if (!q.allFinite() || std::abs(q.norm() - 1.0) > 1e-6) {
    o->fail("must be a unit quaternion [w, x, y, z] (norm " + core::format_number(q.norm()) + ")");
  }
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

/// A strictly positive, finite number.
double read_positive(const YamlReader& r) {
  const double v = r.as_double();
  if (!(v > 0.0) || !std::isfinite(v)) r.fail("must be positive and finite (got " + core::format_number(v) + ")");
  return v;
}

/// The shape keys of a payload: sphere {radius}, cuboid {size}, cylinder {radius, length},
/// point {}, custom {inertia}; a key of another shape is named as such.
freeflyer::Shape read_shape(const YamlReader& item) {
  const std::string kind = item["shape"].as_enum({"point", "sphere", "cuboid", "cylinder", "custom"});
  const std::map<std::string, std::vector<std::string>> keys = {
      {"point", {}}, {"sphere", {"radius"}}, {"cuboid", {"size"}}, {"cylinder", {"radius", "length"}}, {"custom", {"inertia"}}};
  const std::vector<std::string>& mine = keys.at(kind);
  for (const char* key : {"radius", "length", "size", "inertia"}) {
    const bool used = std::find(mine.begin(), mine.end(), key) != mine.end();
    if (const auto v = item.optional(key); v && !used) v->fail("not a parameter of shape " + kind);
  }
  if (kind == "point") return freeflyer::Shape::point();
  if (kind == "sphere") return freeflyer::Shape::sphere(read_positive(item["radius"]));
  if (kind == "cylinder") return freeflyer::Shape::cylinder(read_positive(item["radius"]), read_positive(item["length"]));
  if (kind == "cuboid") {
    const YamlReader size = item["size"];
    const Eigen::Vector3d edges = size.as_vector(3);
    for (int k = 0; k < 3; ++k) {
      if (!(edges[k] > 0.0) || !std::isfinite(edges[k])) {
        size.fail("edge " + std::to_string(k) + " must be positive and finite (got " + core::format_number(edges[k]) + ")");
      }
    }
    return freeflyer::Shape::cuboid(edges);
  }
  const YamlReader inertia = item["inertia"];
  const Eigen::Matrix3d j = inertia.as_matrix(3, 3);
  try {
    core::require_spd(inertia.path(), j);
  } catch (const core::ValidationError& e) {
    inertia.fail(std::string("must be symmetric positive definite [kg m^2] (") + e.what() + ")");
  }
  return freeflyer::Shape::custom(j);
}

/// model.assembly: its bodies placed in the assembly frame, vehicles first (Space CoBots).
std::vector<freeflyer::Body> read_assembly(const YamlReader& a) {
  if (!a.is_map()) a.fail("must be a map with vehicles and payloads");
  (void)a.optional("vehicles");
  const auto payloads = a.optional("payloads");
  a.reject_unknown_keys();  // a misspelt key is named before a missing one
  const YamlReader vehicles = a["vehicles"];
  if (!vehicles.is_sequence() || vehicles.size() == 0) vehicles.fail("an assembly needs at least one vehicle");
  if (payloads && !payloads->is_sequence()) payloads->fail("must be a list of payloads");

  freeflyer::AssemblyBuilder builder;
  std::map<std::string, std::string> names;  // name -> field that gave it
  const auto take_name = [&](const YamlReader& item, const std::string& fallback) {
    std::string name = fallback;
    if (const auto n = item.optional("name")) {
      name = n->as_string();
      if (name.empty()) n->fail("must not be empty");
      if (const auto it = names.find(name); it != names.end()) n->fail("duplicate name '" + name + "' (also " + it->second + ")");
    } else if (names.count(name) != 0) {
      item.fail("needs a name (the default '" + name + "' is taken)");
    }
    names.emplace(name, item.path());
    return name;
  };

  std::vector<std::pair<Eigen::Vector3d, std::string>> mounts;
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    const YamlReader v = vehicles[i];
    if (!v.is_map()) v.fail("must be a map with name, position and orientation");
    const std::string name = take_name(v, "cobot" + std::to_string(i + 1));
    const YamlReader position = v["position"];
    const Eigen::Vector3d p = read_point(position);
    const Eigen::Matrix3d r = read_orientation(v);
    v.reject_unknown_keys();
    for (const auto& [other, who] : mounts) {
      if ((p - other).norm() < 1e-9) position.fail("the same mount as " + who + " (two vehicles cannot share a position)");
    }
    mounts.emplace_back(p, v.path());
    builder.add_vehicle(name, freeflyer::space_cobot(), p, r);
  }
  for (std::size_t i = 0; payloads && i < payloads->size(); ++i) {
    const YamlReader item = (*payloads)[i];
    if (!item.is_map()) item.fail("must be a map with shape, mass and position");
    const std::string name = take_name(item, "payload" + std::to_string(i + 1));
    const double mass = read_positive(item["mass"]);
    const freeflyer::Shape shape = read_shape(item);
    const Eigen::Vector3d p = read_point(item["position"]);
    const Eigen::Matrix3d r = read_orientation(item);
    item.reject_unknown_keys();
    builder.add_payload(name, shape, mass, p, r);
  }
  return builder.bodies();
}

class FreeFlyerFamily : public ModelFamily {
 public:
  std::string name() const override { return "freeflyer"; }
  std::string description() const override {
    return "Space CoBot rigid assemblies (single, payload, formation with payload, pair without payload)";
  }

  ModelSetup build(const io::YamlReader& section) const override {
    const bool named = section.has("configuration");
    const bool written = section.has("assembly");
    if (named && written) section["assembly"].fail("give either configuration or assembly, not both");
    if (!named && !written) {
      (void)section.optional("clearance_radius");
      section.reject_unknown_keys();  // a misspelt `assembly` is named as such
      section.fail("needs configuration (single | payload | formation | pair) or assembly");
    }
    std::string config;
    std::vector<freeflyer::Body> bodies;
    if (named) {
      config = section["configuration"].as_enum({"single", "payload", "formation", "pair"});
      bodies = freeflyer::configuration_bodies(config);
    } else {
      bodies = read_assembly(section["assembly"]);
      config = freeflyer::assembly_role(bodies);
    }
    freeflyer::RigidAssembly assembly;
    try {
      assembly = freeflyer::compose(bodies);
    } catch (const core::ValidationError& e) {
      section[named ? "configuration" : "assembly"].fail(e.what());
    }
    auto model = std::make_shared<freeflyer::FreeFlyerModel>(freeflyer::FreeFlyerModel::for_assembly(assembly));
    ModelSetup setup;
    setup.parameters = model->parameters(assembly);
    setup.properties = freeflyer::assembly_json(assembly);
    setup.properties["configuration"] = config;  // an assembly's: its case (freeflyer::assembly_role)
    if (written) setup.properties["assembly"] = freeflyer::bodies_json(bodies);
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
