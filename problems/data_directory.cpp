#include "problems/data_directory.hpp"

#include <cstdlib>
#include <filesystem>
#include <system_error>

#if !defined(OCPLAB_SOURCE_DIR) || !defined(OCPLAB_INSTALL_DATA_DIR)
#error "OCPLAB_SOURCE_DIR and OCPLAB_INSTALL_DATA_DIR must be defined by the build (problems/CMakeLists.txt)"
#endif

namespace ocplab::problems {

std::string data_directory() {
  if (const char* env = std::getenv("OCPLAB_DATA_DIR"); env != nullptr && *env != '\0') return env;
  std::error_code ec;
  if (std::filesystem::is_directory(std::string(OCPLAB_SOURCE_DIR) + "/problems/freeflyer/scenarios", ec)) {
    return OCPLAB_SOURCE_DIR;
  }
  return OCPLAB_INSTALL_DATA_DIR;
}

}  // namespace ocplab::problems
