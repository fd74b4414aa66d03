// The backends' option tables: every row is a key the backend accepts, bad values
// and unknown keys are errors naming the option, the defaults are valid, and every
// transcription alias resolves in every NLP backend.
#include <gtest/gtest.h>

#include "backends/altro/altro_solver.hpp"
#include "backends/ipopt/ipopt_ocp_solver.hpp"
#include "backends/nlopt/slsqp.hpp"
#include "backends/rti/rti_sqp.hpp"
#include "backends/solver.hpp"
#include "core/transcription_kind.hpp"

namespace ocplab::backends {
namespace {

/// Options as (key, text) of a table's canonical text ("key: value" lines).
OptionMap options_of(const std::string& canonical) {
  OptionMap out;
  std::size_t at = 0;
  while (at < canonical.size()) {
    const std::size_t end = canonical.find('\n', at);
    const std::string line = canonical.substr(at, end - at);
    const std::size_t colon = line.find(": ");
    out.emplace_back(line.substr(0, colon), line.substr(colon + 2));
    at = end + 1;
  }
  return out;
}

std::string error_of(const std::string& backend, const OptionMap& options) {
  SolverConfig config;
  config.options = options;
  try {
    (void)make_solver(backend, config);
  } catch (const core::ValidationError& e) {
    return e.what();
  }
  return "";
}

template <class S>
void check_table(const std::string& backend, const core::OptionTable<S>& table, bool passes_unknown_keys) {
  SCOPED_TRACE(backend);
  const S defaults{};
  std::string why;
  EXPECT_TRUE(table.is_valid(defaults, &why)) << why;
  // The defaults written out are accepted as options, key by key.
  const OptionMap all = options_of(table.canonical(defaults));
  ASSERT_EQ(all.size(), table.rows().size());
  EXPECT_EQ(error_of(backend, all), "");
  // A value no row accepts is an error naming that option (text rows accept any text
  // and are judged by the options struct's own check, which names them too).
  for (const auto& row : table.rows()) {
    const std::string error = error_of(backend, {{row.key, "not-a-value?"}});
    EXPECT_EQ(error.rfind("planner.options." + row.key + ": ", 0), 0u) << row.key << ": " << error;
  }
  if (!passes_unknown_keys) {
    const std::string error = error_of(backend, {{"no_such_option", "1"}});
    EXPECT_EQ(error.rfind("planner.options.no_such_option: unknown option of backend " + backend, 0), 0u) << error;
    for (const std::string& key : table.keys()) EXPECT_NE(error.find(key), std::string::npos) << key;
  }
}

TEST(BackendOptionTables, EveryRowIsAKeyTheBackendAcceptsAndChecks) {
  check_table("rti", rti::rti_option_table(), false);
  check_table("altro", altro::altro_option_table(), false);
  check_table("nlopt-slsqp", nlopt::slsqp_option_table(), false);
  check_table("ipopt", ipopt_option_table(), true);  // other keys go to Ipopt verbatim
}

TEST(BackendOptionTables, OptionsReachTheirMembers) {
  SolverConfig config;
  config.options = {{"max_iterations_outer", "7"}, {"infeasible_start", "false"}, {"substeps", "3"}};
  const altro::AltroOptions expected = [] {
    altro::AltroOptions o;
    o.max_iterations_outer = 7;
    o.infeasible_start = altro::AltroOptions::InfeasibleStart::no;
    o.rk4.substeps = 3;
    return o;
  }();
  altro::AltroOptions parsed;
  altro::altro_option_table().set_all(parsed, config.options);
  EXPECT_EQ(altro::altro_option_table().canonical(parsed), altro::altro_option_table().canonical(expected));
  // Cross-field rules stay in is_valid and name the option.
  EXPECT_EQ(error_of("altro", {{"penalty_initial", "10"}, {"penalty_max", "1"}}),
            "planner.options.penalty_max: must be >= penalty_initial");
}

TEST(BackendOptionTables, EveryTranscriptionAliasResolvesInEveryNlpBackend) {
  const std::vector<std::pair<std::string, std::string>> aliases = {
      {"ms", "multiple_shooting"}, {"hermite_simpson", "collocation"}, {"ss", "single_shooting"},
      {"multiple_shooting", "multiple_shooting"}, {"collocation", "collocation"}, {"single_shooting", "single_shooting"}};
  for (const auto& [alias, name] : aliases) {
    SolverConfig config;
    config.transcription = alias;
    const IpoptOcpSolver ipopt(config);
    EXPECT_EQ(ipopt.transcription(), name) << alias;
    EXPECT_NO_THROW((void)make_solver("nlopt-slsqp", config)) << alias;
  }
  EXPECT_EQ(core::transcription_table().names().size(), 3u);
  SolverConfig bad;
  bad.transcription = "pseudospectral";
  try {
    (void)make_solver("nlopt-slsqp", bad);
    FAIL() << "accepted";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(std::string(e.what()),
              "transcription: unknown value 'pseudospectral' (expected one of: multiple_shooting, collocation, "
              "single_shooting)");
  }
}

}  // namespace
}  // namespace ocplab::backends
