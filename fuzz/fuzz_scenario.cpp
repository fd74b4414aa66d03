// libFuzzer target: the bytes are a scenario file's text.  A core::ValidationError
// is the expected answer to bad input; any other exception, a crash or undefined
// behaviour is a bug.  An accepted scenario must survive scenario_yaml() and load
// back to the same YAML (the round trip ocplab run's run.yaml relies on).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <typeinfo>

#include "core/validation.hpp"
#include "problems/scenario.hpp"

namespace {

[[noreturn]] void bug(const char* stage, const std::exception& e) {
  std::fprintf(stderr, "fuzz_scenario: %s threw %s: %s\n", stage, typeid(e).name(), e.what());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ocplab::problems::Scenario s;
  try {
    s = ocplab::problems::load_scenario_from_string(text, "fuzz.yaml");
  } catch (const ocplab::core::ValidationError& e) {
    if (e.field().empty()) bug("load_scenario_from_string (a ValidationError without a field)", e);
    return 0;
  } catch (const std::exception& e) {
    bug("load_scenario_from_string", e);
  }
  try {
    const std::string yaml = ocplab::problems::scenario_yaml(s);
    const ocplab::problems::Scenario again = ocplab::problems::load_scenario_from_string(yaml, "fuzz.yaml");
    if (ocplab::problems::scenario_yaml(again) != yaml) {
      std::fprintf(stderr, "fuzz_scenario: the round trip changed the scenario:\n%s\n---\n%s\n", yaml.c_str(),
                   ocplab::problems::scenario_yaml(again).c_str());
      std::abort();
    }
  } catch (const std::exception& e) {
    bug("the scenario_yaml round trip", e);
  }
  return 0;
}
