#include "control/shard.hpp"

#include <stdexcept>

#include "core/validation.hpp"

namespace ocplab::control {

std::pair<int, int> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  int k = 0, m = 0;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    std::size_t used = 0;
    k = std::stoi(text.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("K");
    m = std::stoi(text.substr(slash + 1), &used);
    if (used != text.size() - slash - 1) throw std::invalid_argument("M");
  } catch (const std::exception&) {
    throw core::ValidationError("--shard", "expected K/M with integers (got '" + text + "')");
  }
  if (m < 1 || k < 1 || k > m) throw core::ValidationError("--shard", "needs 1 <= K <= M (got '" + text + "')");
  return {k, m};
}

std::string format_indices(const std::vector<int>& indices, std::size_t at_most) {
  std::string out;
  for (std::size_t i = 0; i < indices.size() && i < at_most; ++i) {
    out += (i == 0 ? "" : ", ") + std::to_string(indices[i]);
  }
  if (indices.size() > at_most) out += ", ...";
  return out;
}

}  // namespace ocplab::control
