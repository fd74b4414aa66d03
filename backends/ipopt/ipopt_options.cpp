#include "backends/ipopt/ipopt_options.hpp"

#include <IpIpoptApplication.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <string_view>
#include <variant>

#include "core/validation.hpp"

namespace ocplab::backends {

namespace detail {

namespace {

// Ipopt options the typed fields of IpoptOptions own; `extra` may not name them.
constexpr std::array<std::string_view, 12> kTypedOptionNames{
    "tol",         "constr_viol_tol", "acceptable_tol",        "acceptable_constr_viol_tol",
    "max_iter",    "max_cpu_time",    "linear_solver",         "hessian_approximation",
    "print_level", "derivative_test", "warm_start_init_point", "sb"};

// Linear solvers Ipopt knows but the Debian build cannot use (no HSL, Pardiso or WSMP).
constexpr std::array<std::string_view, 8> kUnavailableLinearSolvers{
    "ma27", "ma57", "ma77", "ma86", "ma97", "pardiso", "wsmp", "custom"};

std::string quoted(std::string_view s) {
  std::string out = "\"";
  out += s;
  out += "\"";
  return out;
}

std::string value_text(const std::variant<int, double, std::string>& value) {
  if (const int* i = std::get_if<int>(&value)) return std::to_string(*i);
  if (const double* d = std::get_if<double>(&value)) return core::format_number(*d);
  return quoted(std::get<std::string>(value));
}

// Text the journal received since `mark`, first line, trimmed.
std::string explanation(const CaptureJournal& journal, std::size_t mark) {
  const std::string& text = journal.text();
  if (mark >= text.size()) return "rejected by Ipopt";
  std::string tail = text.substr(mark);
  const std::size_t begin = tail.find_first_not_of(" \n\t");
  if (begin == std::string::npos) return "rejected by Ipopt";
  const std::size_t end = tail.find('\n', begin);
  return "rejected by Ipopt: " +
         tail.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
}

// Sets one option; on failure *error = "<field>: <name> = <value> rejected by Ipopt: ...".
bool set_option(Ipopt::OptionsList& list, const std::string& field, const std::string& name,
                const std::variant<int, double, std::string>& value, const CaptureJournal& journal,
                std::string* error) {
  const std::size_t mark = journal.text().size();
  bool ok = false;
  if (const int* i = std::get_if<int>(&value)) {
    ok = list.SetIntegerValue(name, *i);
  } else if (const double* d = std::get_if<double>(&value)) {
    ok = list.SetNumericValue(name, *d);
  } else {
    ok = list.SetStringValue(name, std::get<std::string>(value));
  }
  if (!ok && error != nullptr) {
    *error =
        field + ": " + quoted(name) + " = " + value_text(value) + " " + explanation(journal, mark);
  }
  return ok;
}

}  // namespace

bool apply_extra_options(Ipopt::OptionsList& list, const IpoptOptions& options,
                         const CaptureJournal& journal, std::string* error) {
  for (std::size_t k = 0; k < options.extra.size(); ++k) {
    const auto& [name, value] = options.extra[k];
    const std::string field = "extra[" + std::to_string(k) + "]";
    if (!set_option(list, field, name, value, journal, error)) return false;
  }
  return true;
}

bool apply_options(Ipopt::OptionsList& list, const IpoptOptions& options,
                   const std::string& hessian_approximation, bool warm_multipliers,
                   const CaptureJournal& journal, std::string* error) {
  using Value = std::variant<int, double, std::string>;
  struct Entry {
    const char* field;
    const char* name;
    Value value;
  };
  std::vector<Entry> entries{
      {"tol", "tol", options.tol},
      {"constr_viol_tol", "constr_viol_tol", options.constr_viol_tol},
      {"acceptable_tol", "acceptable_tol", options.acceptable_tol},
      {"acceptable_constr_viol_tol", "acceptable_constr_viol_tol",
       options.acceptable_constr_viol_tol},
      {"max_iter", "max_iter", options.max_iter},
      {"linear_solver", "linear_solver", options.linear_solver},
      {"hessian_approximation", "hessian_approximation", hessian_approximation},
      {"print_level", "print_level", options.print_level},
      {"print_level", "sb", std::string("yes")},
      {"derivative_test", "derivative_test", options.derivative_test},
  };
  if (options.max_wall_time_s > 0.0) {
    entries.push_back({"max_wall_time_s", "max_cpu_time", options.max_wall_time_s});
  }
  if (warm_multipliers) {
    entries.push_back({"warm_start", "warm_start_init_point", std::string("yes")});
    for (const char* push :
         {"warm_start_bound_push", "warm_start_bound_frac", "warm_start_slack_bound_push",
          "warm_start_slack_bound_frac", "warm_start_mult_bound_push"}) {
      entries.push_back({"warm_start", push, 1e-9});
    }
    entries.push_back({"warm_start", "mu_init", 1e-6});
  }
  for (const Entry& e : entries) {
    if (!set_option(list, e.field, e.name, e.value, journal, error)) return false;
  }
  return apply_extra_options(list, options, journal, error);
}

}  // namespace detail

bool IpoptOptions::is_valid(std::string* error) const {
  const auto fail = [error](std::string message) {
    if (error != nullptr) *error = std::move(message);
    return false;
  };
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  for (const auto& [name, value] :
       {std::pair{"tol", tol}, std::pair{"constr_viol_tol", constr_viol_tol},
        std::pair{"acceptable_tol", acceptable_tol},
        std::pair{"acceptable_constr_viol_tol", acceptable_constr_viol_tol}}) {
    if (!positive(value)) {
      return fail(std::string(name) + ": must be positive and finite (got " +
                  core::format_number(value) + ")");
    }
  }
  if (max_iter < 0) return fail("max_iter: must be >= 0 (got " + std::to_string(max_iter) + ")");
  if (!std::isfinite(max_wall_time_s) || max_wall_time_s < 0.0) {
    return fail("max_wall_time_s: must be >= 0 and finite, 0 = no limit (got " +
                core::format_number(max_wall_time_s) + ")");
  }
  if (linear_solver != "mumps") {
    const bool known = std::find(detail::kUnavailableLinearSolvers.begin(),
                                 detail::kUnavailableLinearSolvers.end(),
                                 linear_solver) != detail::kUnavailableLinearSolvers.end();
    if (known) {
      return fail("linear_solver: \"" + linear_solver +
                  "\" is not available in this Ipopt build (Debian coinor-libipopt 3.11.9 ships "
                  "MUMPS only; use \"mumps\")");
    }
    return fail("linear_solver: unknown linear solver \"" + linear_solver +
                "\" (available: \"mumps\")");
  }
  if (hessian_approximation != "exact" && hessian_approximation != "limited-memory") {
    return fail("hessian_approximation: must be \"exact\" or \"limited-memory\" (got \"" +
                hessian_approximation + "\")");
  }
  if (print_level < 0 || print_level > 12) {
    return fail("print_level: must be in 0..12 (got " + std::to_string(print_level) + ")");
  }
  if (derivative_test != "none" && derivative_test != "first-order" &&
      derivative_test != "second-order" && derivative_test != "only-second-order") {
    return fail(
        "derivative_test: must be \"none\", \"first-order\", \"second-order\" or "
        "\"only-second-order\" (got \"" +
        derivative_test + "\")");
  }
  for (std::size_t k = 0; k < extra.size(); ++k) {
    const std::string& name = extra[k].first;
    const std::string field = "extra[" + std::to_string(k) + "]";
    if (name.empty()) return fail(field + ": empty option name");
    if (std::find(detail::kTypedOptionNames.begin(), detail::kTypedOptionNames.end(), name) !=
        detail::kTypedOptionNames.end()) {
      return fail(field + ": \"" + name +
                  "\" is set by a typed field of IpoptOptions; set that field instead");
    }
  }
  if (extra.empty()) return true;
  // Let Ipopt's own registry judge names, types and values.
  Ipopt::SmartPtr<Ipopt::IpoptApplication> scratch = new Ipopt::IpoptApplication(false, false);
  Ipopt::SmartPtr<detail::CaptureJournal> journal =
      new detail::CaptureJournal("ocplab_validation", 4096);
  journal->SetAllPrintLevels(Ipopt::J_STRONGWARNING);
  scratch->Jnlst()->AddJournal(Ipopt::GetRawPtr(journal));
  std::string message;
  if (!detail::apply_extra_options(*scratch->Options(), *this, *journal, &message))
    return fail(message);
  return true;
}

}  // namespace ocplab::backends
