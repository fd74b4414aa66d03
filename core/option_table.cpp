#include "core/option_table.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace ocplab::core {

double parse_real(const std::string& field, std::string_view text) {
  const std::string s(text);
  if (s == ".inf" || s == "inf" || s == "+.inf" || s == "+inf") return std::numeric_limits<double>::infinity();
  if (s == "-.inf" || s == "-inf") return -std::numeric_limits<double>::infinity();
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != s.size()) throw ValidationError(field, "must be a number (got '" + s + "')");
  if (std::isnan(v)) throw ValidationError(field, "must not be NaN");
  return v;
}

int parse_integer(const std::string& field, std::string_view text) {
  const double v = parse_real(field, text);
  if (std::floor(v) != v || std::abs(v) > 1e9) {
    throw ValidationError(field, "must be an integer (got " + format_number(v) + ")");
  }
  return static_cast<int>(v);
}

bool parse_flag(const std::string& field, std::string_view text) {
  if (text == "true" || text == "yes") return true;
  if (text == "false" || text == "no") return false;
  throw ValidationError(field, "must be true or false (got '" + std::string(text) + "')");
}

std::string format_real(double v) {
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  if (std::isnan(v)) return ".nan";
  char buf[32];
  for (int digits = 15; digits <= 17; ++digits) {  // the shortest that reads back exactly
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::uint64_t fnv1a(std::string_view text) {
  std::uint64_t h = 14695981039346656037ULL;  // the FNV-1a 64 offset basis
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  return h;
}

std::string hex64(std::uint64_t value) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(value));
  return buf;
}

std::string join_names(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string RealRange::check(double v) const {
  const std::string got = " (got " + format_number(v) + ")";
  if (std::isnan(v)) return "must not be NaN";
  if (finite && !std::isfinite(v)) return "must be finite" + got;
  const bool low = lower_open ? !(v > lower) : !(v >= lower);
  const bool high = upper_open ? !(v < upper) : !(v <= upper);
  if (!low && !high) return "";
  const bool unbounded_above = upper >= 1e308;
  if (unbounded_above && lower == 0.0) return (lower_open ? "must be positive" : "must be non-negative") + got;
  if (unbounded_above) return std::string(lower_open ? "must be > " : "must be >= ") + format_number(lower) + got;
  return "must be in " + describe().substr(3) + got;
}

std::string RealRange::describe() const {
  const bool unbounded_above = upper >= 1e308, unbounded_below = lower <= -1e308;
  if (unbounded_above && unbounded_below) return finite ? "finite" : "any";
  if (unbounded_above) return std::string(lower_open ? "> " : ">= ") + format_number(lower);
  return std::string("in ") + (lower_open ? "(" : "[") + format_number(lower) + ", " + format_number(upper) +
         (upper_open ? ")" : "]");
}

}  // namespace ocplab::core
