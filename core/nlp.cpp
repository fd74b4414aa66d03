#include "core/nlp.hpp"

namespace ocplab::core {

const SparsityPattern& Nlp::hessian_structure() const {
  static const SparsityPattern kEmpty;
  return kEmpty;
}

bool Nlp::hessian(std::span<const double> /*z*/, double /*sigma*/, std::span<const double> /*lambda*/,
                  std::span<double> /*values*/) {
  return false;
}

}  // namespace ocplab::core
