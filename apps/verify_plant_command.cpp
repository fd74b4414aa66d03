#include <cstdio>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "sim/plant_verification.hpp"

namespace ocplab::apps {

int run_verify_plant(const VerifyPlantArgs& args) {
  return run_guarded([&] {
    const auto assembly = problems::freeflyer::configuration_by_name(args.configuration);
    sim::VerifyOptions options;
    options.drag = args.drag;
    const auto checks = sim::verify_plant(assembly, options);
    std::printf("plant verification, configuration %s, drag %s, %zu rotor-input cases\n", args.configuration.c_str(),
                args.drag ? "on" : "off", checks.size());
    std::printf("evaluated at v = (%.2f, %.2f, %.2f) m/s, w = (%.2f, %.2f, %.2f) rad/s\n", options.velocity.x(),
                options.velocity.y(), options.velocity.z(), options.angular_velocity.x(),
                options.angular_velocity.y(), options.angular_velocity.z());
    std::printf("%4s  %-34s  %-34s  %10s  %10s\n", "case", "linear plant [m/s^2]", "angular plant [rad/s^2]",
                "|dlin|", "|dang|");
    for (std::size_t i = 0; i < checks.size(); ++i) {
      const auto& c = checks[i];
      std::printf("%4zu  (%10.6f %10.6f %10.6f)  (%10.6f %10.6f %10.6f)  %10.3e  %10.3e\n", i, c.linear_plant.x(),
                  c.linear_plant.y(), c.linear_plant.z(), c.angular_plant.x(), c.angular_plant.y(),
                  c.angular_plant.z(), c.linear_difference().norm(), c.angular_difference().norm());
    }
    std::printf("max |plant - model|: linear %.3e m/s^2, angular %.3e rad/s^2\n", sim::max_linear_difference(checks),
                sim::max_angular_difference(checks));
    if (!args.csv.empty()) {
      sim::write_csv(args.csv, checks);
      std::printf("wrote %s\n", args.csv.c_str());
    }
    return 0;
  });
}

void register_verify_plant_command(CLI::App& app) {
  add_command(app, "verify-plant", "Plant vs prediction-model accelerations for a set of rotor inputs (thesis Sec. 6.1)",
              run_verify_plant, [](CLI::App& cmd, VerifyPlantArgs& args) {
                cmd.add_option("--config", args.configuration, "single | payload | formation")->capture_default_str();
                cmd.add_flag("--drag", args.drag,
                             "Include rotor drag force and rolling moment in the plant (motion as in --help)");
                cmd.add_option("--csv", args.csv, "Write every case (rpm, accelerations, differences) to this CSV file");
              });
}

}  // namespace ocplab::apps
