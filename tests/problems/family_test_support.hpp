#pragma once
// Shared by the model family tests: a family's model built from a `model:` section as a
// scenario loader builds it, and the message of the error a bad section raises.
#include <string>

#include "core/validation.hpp"
#include "problems/io/yaml_reader.hpp"
#include "problems/model_family.hpp"

namespace ocplab::problems::testing {

/// The `model:` section of `yaml` built by its family (the `family` key read first).
inline ModelSetup build_family(const std::string& yaml, const std::string& file = "model.yaml") {
  const io::YamlReader root = io::YamlReader::from_string(yaml, file);
  const io::YamlReader section = root["model"];
  return model_family(section["family"].as_string()).build(section);
}

/// The message of the ValidationError that build_family(yaml) throws ("" if none).
inline std::string family_error(const std::string& yaml, const std::string& file = "model.yaml") {
  try {
    (void)build_family(yaml, file);
  } catch (const core::ValidationError& e) {
    return e.what();
  }
  return "";
}

}  // namespace ocplab::problems::testing
