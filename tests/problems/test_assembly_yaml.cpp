// model.assembly in scenario files: the named configurations are shorthands for
// the same bodies written out (bitwise the same models), and malformed assemblies
// are rejected at the field.
#include <gtest/gtest.h>

#include <string>

#include "core/validation.hpp"
#include "problems/freeflyer/assembly_spec.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/scenario.hpp"

namespace ocplab::problems {
namespace {

/// A one-knot-short scenario around a model section.
std::string scenario_with(const std::string& model_section) {
  return "name: assembly\nmodel:\n  family: freeflyer\n" + model_section +
         "horizon: {knots: 11, dt: 0.1}\n"
         "initial: {p: [0, 0, 5], q: [1, 0, 0, 0]}\n"
         "goal: {p: [0, 1, 5], v: [0, 0, 0]}\n"
         "cost:\n  weights: {p: 10, v: 10, q: 400, w: 400, u: 100}\n";
}

const std::string kVehiclesPair =
    "    vehicles:\n"
    "      - {name: cobot1, position: [0, -0.4, 0]}\n"
    "      - {name: cobot2, position: [0, 0.4, 0], orientation: [1, 0, 0, 0]}\n";

struct Shorthand {
  std::string configuration;
  std::string assembly;  // the same bodies written out
};

const std::vector<Shorthand> kShorthands = {
    {"single", "    vehicles: [{name: cobot1, position: [0, 0, 0]}]\n"},
    {"payload",
     "    vehicles: [{name: cobot1, position: [0, 0, 0]}]\n"
     "    payloads: [{name: sphere, shape: sphere, radius: 0.05, mass: 6, position: [0, 0, -0.2]}]\n"},
    {"formation", kVehiclesPair +
                      "    payloads:\n"
                      "      - {name: cuboid, shape: cuboid, size: [0.5, 0.8, 0.1], mass: 6, position: [0, 0, -0.2]}\n"},
    {"pair", kVehiclesPair},
};

TEST(AssemblyYaml, NamedConfigurationsAreShorthandsForTheSameModelBitwise) {
  for (const Shorthand& c : kShorthands) {
    SCOPED_TRACE(c.configuration);
    const Scenario named = load_scenario_from_string(scenario_with("  configuration: " + c.configuration + "\n"), "n.yaml");
    const Scenario written = load_scenario_from_string(scenario_with("  assembly:\n" + c.assembly), "w.yaml");
    const freeflyer::RigidAssembly a = freeflyer::assembly_of(named.model.properties);
    const freeflyer::RigidAssembly b = freeflyer::assembly_of(written.model.properties);
    // Bitwise: the same bodies go through the same compose().
    EXPECT_EQ(a.mass, b.mass);
    EXPECT_EQ(a.com, b.com);
    EXPECT_EQ(a.inertia, b.inertia);
    EXPECT_EQ(a.actuation, b.actuation);
    ASSERT_EQ(a.vehicles.size(), b.vehicles.size());
    for (std::size_t v = 0; v < a.vehicles.size(); ++v) {
      EXPECT_EQ(a.vehicles[v].name, b.vehicles[v].name);
      EXPECT_EQ(a.vehicles[v].offset, b.vehicles[v].offset);
      EXPECT_EQ(a.vehicles[v].actuation, b.vehicles[v].actuation);
      EXPECT_EQ(a.vehicles[v].first_input, b.vehicles[v].first_input);
    }
    // ... and today's models: the configuration functions' assemblies.
    const freeflyer::RigidAssembly today =
        c.configuration == "pair" ? freeflyer::pair_configuration() : freeflyer::configuration_by_name(c.configuration);
    EXPECT_EQ(today.mass, b.mass);
    EXPECT_EQ(today.com, b.com);
    EXPECT_EQ(today.inertia, b.inertia);
    EXPECT_EQ(today.actuation, b.actuation);
    // The model's parameter vector and sizes.
    EXPECT_EQ(named.model.parameters, written.model.parameters);
    EXPECT_EQ(named.model.model->nu(), written.model.model->nu());
    EXPECT_EQ(named.model.clearance_radius, written.model.clearance_radius);
    // The written-out assembly flies as its shorthand's case.
    EXPECT_EQ(written.model.properties["configuration"], c.configuration);
    EXPECT_EQ(named.model.properties["mass"], written.model.properties["mass"]);
    EXPECT_EQ(named.model.properties["vehicles"], written.model.properties["vehicles"]);
  }
}

TEST(AssemblyYaml, ResolvedYamlReadsBackToTheSameAssembly) {
  const Scenario s = load_scenario(resolve_scenario("three_vehicle_transport"));
  const Scenario back = load_scenario_from_string(scenario_yaml(s), "back.yaml");
  EXPECT_EQ(s.model.properties, back.model.properties);
  EXPECT_EQ(s.model.parameters, back.model.parameters);
  EXPECT_EQ(s.model.model->nu(), 18);
}

TEST(AssemblyYaml, EveryShapeAndOrientationBuilds) {
  const Scenario s = load_scenario_from_string(
      scenario_with("  assembly:\n"
                    "    vehicles:\n"
                    "      - {position: [0, -0.5, 0]}\n"
                    "      - {position: [0, 0.5, 0], orientation: [0.7071067811865476, 0, 0, 0.7071067811865476]}\n"
                    "    payloads:\n"
                    "      - {shape: point, mass: 1, position: [0, 0, -0.3]}\n"
                    "      - {shape: cylinder, radius: 0.1, length: 0.4, mass: 2, position: [0.3, 0, -0.2]}\n"
                    "      - {shape: custom, inertia: [[0.1, 0, 0], [0, 0.2, 0], [0, 0, 0.3]], mass: 1,\n"
                    "         position: [-0.3, 0, -0.2], orientation: [0, 1, 0, 0]}\n"),
      "shapes.yaml");
  const freeflyer::RigidAssembly a = freeflyer::assembly_of(s.model.properties);
  ASSERT_EQ(a.vehicles.size(), 2u);
  EXPECT_EQ(a.vehicles[0].name, "cobot1");  // default names
  EXPECT_EQ(a.bodies[2].name, "payload1");
  EXPECT_NEAR(a.mass, 2 * freeflyer::space_cobot().mass + 4.0, 1e-12);
  // The second vehicle turned 90 degrees about z: its x thrust is the first's y thrust.
  EXPECT_NEAR(a.vehicles[1].actuation(0, 0), -a.vehicles[0].actuation(1, 0), 1e-12);
  EXPECT_EQ(s.model.properties["configuration"], "formation");
  EXPECT_EQ(s.model.model->nu(), 12);
}

std::string load_error(const std::string& model_section) {
  try {
    (void)load_scenario_from_string(scenario_with(model_section), "bad.yaml");
  } catch (const core::ValidationError& e) {
    return e.what();
  }
  return "(loaded)";
}

TEST(AssemblyYaml, BadAssembliesNameTheField) {
  struct Bad {
    std::string what, section, expected;
  };
  const std::string v1 = "    vehicles: [{position: [0, 0, 0]}]\n";
  const std::vector<Bad> cases = {
      {"no vehicles", "  assembly:\n    vehicles: []\n",
       "bad.yaml:5: model.assembly.vehicles: an assembly needs at least one vehicle"},
      {"vehicles missing", "  assembly:\n    payloads: [{shape: point, mass: 1, position: [0, 0, 0]}]\n",
       "model.assembly: missing required key 'vehicles'"},
      {"two vehicles at one mount",
       "  assembly:\n    vehicles: [{name: a, position: [0, 0.4, 0]}, {name: b, position: [0, 0.4, 0]}]\n",
       "model.assembly.vehicles[1].position: the same mount as model.assembly.vehicles[0]"},
      {"negative payload mass", "  assembly:\n" + v1 + "    payloads: [{shape: point, mass: -6, position: [0, 0, -0.2]}]\n",
       "bad.yaml:6: model.assembly.payloads[0].mass: must be positive and finite (got -6)"},
      {"zero payload mass", "  assembly:\n" + v1 + "    payloads: [{shape: point, mass: 0, position: [0, 0, -0.2]}]\n",
       "model.assembly.payloads[0].mass: must be positive and finite (got 0)"},
      {"unknown shape", "  assembly:\n" + v1 + "    payloads: [{shape: cone, mass: 1, position: [0, 0, -0.2]}]\n",
       "model.assembly.payloads[0].shape: "},
      {"negative size",
       "  assembly:\n" + v1 + "    payloads: [{shape: cuboid, size: [0.5, -0.8, 0.1], mass: 1, position: [0, 0, -0.2]}]\n",
       "model.assembly.payloads[0].size: edge 1 must be positive and finite (got -0.8)"},
      {"negative radius", "  assembly:\n" + v1 + "    payloads: [{shape: sphere, radius: -1, mass: 1, position: [0, 0, 0]}]\n",
       "model.assembly.payloads[0].radius: must be positive and finite (got -1)"},
      {"a key of another shape",
       "  assembly:\n" + v1 + "    payloads: [{shape: sphere, radius: 1, size: [1, 1, 1], mass: 1, position: [0, 0, 0]}]\n",
       "model.assembly.payloads[0].size: not a parameter of shape sphere"},
      {"custom inertia not positive definite",
       "  assembly:\n" + v1 +
           "    payloads: [{shape: custom, inertia: [[1, 0, 0], [0, -1, 0], [0, 0, 1]], mass: 1, position: [0, 0, 0]}]\n",
       "model.assembly.payloads[0].inertia: must be symmetric positive definite"},
      {"non-unit orientation", "  assembly:\n    vehicles: [{position: [0, 0, 0], orientation: [1, 0.1, 0, 0]}]\n",
       "model.assembly.vehicles[0].orientation: must be a unit quaternion [w, x, y, z] (norm 1.004987562)"},
      {"unknown vehicle key", "  assembly:\n    vehicles: [{position: [0, 0, 0], colour: red}]\n",
       "model.assembly.vehicles[0].colour: unknown key"},
      {"unknown payload key", "  assembly:\n" + v1 + "    payloads: [{shape: point, mass: 1, position: [0, 0, 0], glue: 1}]\n",
       "model.assembly.payloads[0].glue: unknown key"},
      {"misspelt vehicles", "  assembly:\n    vehicle: [{position: [0, 0, 0]}]\n", "model.assembly.vehicle: unknown key"},
      {"misspelt assembly", "  assembyl:\n" + v1, "model.assembyl: unknown key"},
      {"unknown assembly key", "  assembly:\n" + v1 + "    tethers: []\n", "model.assembly.tethers: unknown key"},
      {"duplicate name",
       "  assembly:\n    vehicles: [{name: a, position: [0, 0, 0]}]\n    payloads: [{name: a, shape: point, mass: 1, "
       "position: [0, 0, 0]}]\n",
       "model.assembly.payloads[0].name: duplicate name 'a' (also model.assembly.vehicles[0])"},
      {"configuration and assembly", "  configuration: single\n  assembly:\n" + v1,
       "model.assembly: give either configuration or assembly, not both"},
      {"neither", "  clearance_radius: 1\n", "model: needs configuration (single | payload | formation | pair) or assembly"},
      {"non-finite position", "  assembly:\n    vehicles: [{position: [0, .nan, 0]}]\n",
       "model.assembly.vehicles[0].position[1]: must be a number"},
  };
  for (const Bad& c : cases) {
    SCOPED_TRACE(c.what);
    const std::string e = load_error(c.section);
    EXPECT_NE(e.find(c.expected), std::string::npos) << e;
  }
}

}  // namespace
}  // namespace ocplab::problems
