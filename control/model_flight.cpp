// The generic flight (control/flight.hpp) of every model family without a plant
// of its own: the family's dynamics on the generic CVODE plant (sim/model_plant.hpp),
// one NMPC measuring and driving the whole system.  The perturbations of a Monte
// Carlo run act through the same hooks as on the free-flyer: the initial error
// on the model's tangent space, noise by state group, faults in the loop; the
// constant disturbance becomes an input bias (Perturbation::input_bias).
#include <memory>

#include "control/flight.hpp"
#include "core/validation.hpp"
#include "sim/model_plant.hpp"

namespace ocplab::control {
namespace {

using problems::Scenario;

class ModelFlight final : public Flight {
 public:
  std::string configuration(const Scenario& /*s*/) const override { return ""; }

  std::vector<Scenario> following_phases(const Scenario& s) const override {
    if (!s.simulation.then.empty()) {
      throw core::ValidationError(field_of(s, "simulation.then"),
                                  "a second phase needs a family with phase changes (model family " +
                                      s.model_family + " has none)");
    }
    if (!s.simulation.plant_configuration.empty()) {
      throw core::ValidationError(field_of(s, "simulation.plant"),
                                  "model family " + s.model_family + " flies on the plant of its own dynamics");
    }
    return {};
  }

  std::unique_ptr<sim::System> make_plant(const Scenario& s, const Perturbation& pert) const override {
    sim::ModelPlantOptions options;
    options.input_lower = s.bounds.input_lower;
    options.input_upper = s.bounds.input_upper;
    auto plant = std::make_unique<sim::ModelPlant>(s.model.model, s.model.parameters,
                                                   perturbed_state(*s.model.model, s.initial_state, pert.initial_error),
                                                   options);
    if (pert.input_bias.size() != 0) plant->set_input_bias(pert.input_bias);
    return plant;
  }

  void make_controllers(Phase& ph, const sim::System& /*plant*/) const override {
    const Scenario& s = ph.scenario;
    ph.mpcs.push_back(std::make_unique<MpcController>(problems::build_nmpc_ocp(s), mpc_options(s)));
    ph.mpcs.back()->set_reference(ph.reference);
    ph.controllers.push_back({s.model_family, ph.mpcs.back().get(), sim::ModelPlant::kPoint, true,
                              {sim::ModelPlant::kPoint}, 0});
  }

  FaultTarget fault_target(const Scenario& s) const override { return {sim::ModelPlant::kPoint, s.model.model->nu()}; }
};

}  // namespace

const Flight& model_flight() {
  static const ModelFlight flight;
  return flight;
}

}  // namespace ocplab::control
