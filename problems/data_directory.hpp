#pragma once
// Where ocplab's data files are: the shipped scenarios (problems/freeflyer/scenarios,
// problems/models/scenarios) and the report scripts (reports/), at the same relative
// paths in the source tree and in an installed package (<prefix>/share/ocplab).
#include <string>

namespace ocplab::problems {

/// The root of the data files, the first of: $OCPLAB_DATA_DIR when set and not empty
/// (used as given: a missing folder is not replaced by another); the source tree the
/// library was built from, while it still holds the shipped scenarios; the installed
/// <prefix>/share/ocplab (CMAKE_INSTALL_PREFIX at configure time).
std::string data_directory();

}  // namespace ocplab::problems
