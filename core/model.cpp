#include "core/model.hpp"

#include "core/validation.hpp"

namespace ocplab::core {

std::vector<StateGroup> Model::state_groups() const { return {{"x", 0, nx(), GroupKind::vector}}; }

std::vector<std::string> Model::state_names() const {
  std::vector<std::string> names;
  for (int i = 0; i < nx(); ++i) names.push_back("x" + std::to_string(i));
  return names;
}

std::vector<std::string> Model::input_names() const {
  std::vector<std::string> names;
  for (int i = 0; i < nu(); ++i) names.push_back("u" + std::to_string(i));
  return names;
}

void Model::validate_parameters(std::span<const double> p) const {
  if (static_cast<int>(p.size()) != np()) {
    throw ValidationError("parameters", "expected " + std::to_string(np()) + " values for model " + name() +
                                            ", got " + std::to_string(p.size()));
  }
  for (std::size_t i = 0; i < p.size(); ++i) require_finite("parameters[" + std::to_string(i) + "]", p[i]);
}

std::vector<int> Model::quaternion_offsets() const {
  std::vector<int> out;
  for (const StateGroup& g : state_groups()) {
    if (g.kind == GroupKind::quaternion) out.push_back(g.offset);
  }
  return out;
}

StateGroup Model::group(const std::string& group_name) const {
  std::string known;
  for (const StateGroup& g : state_groups()) {
    if (g.name == group_name) return g;
    known += (known.empty() ? "" : ", ") + g.name;
  }
  throw ValidationError("state group", "model " + name() + " has no state group '" + group_name + "' (it has " +
                                           known + ")");
}

}  // namespace ocplab::core
