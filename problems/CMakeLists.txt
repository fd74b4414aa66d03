# Model families: one self-contained file each in models/; the registration list
# is generated from the file names (problems/model_family.hpp).
file(GLOB OCPLAB_MODEL_FAMILY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/models/*.cpp)
set(OCPLAB_FAMILY_DECLARATIONS "")
set(OCPLAB_FAMILY_CALLS "")
foreach(file ${OCPLAB_MODEL_FAMILY_FILES})
  get_filename_component(stem ${file} NAME_WE)
  string(APPEND OCPLAB_FAMILY_DECLARATIONS "void register_model_family_${stem}();\n")
  string(APPEND OCPLAB_FAMILY_CALLS "  register_model_family_${stem}();\n")
endforeach()
configure_file(model_families.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/model_families.cpp @ONLY)

add_library(ocplab_problems
  freeflyer/vehicle.cpp
  freeflyer/assembly.cpp
  freeflyer/configurations.cpp
  freeflyer/rigid_transform.cpp
  freeflyer/freeflyer_model.cpp
  freeflyer/rotor_aero.cpp
  freeflyer/assembly_report.cpp
  freeflyer/assembly_spec.cpp
  freeflyer/costs.cpp
  io/yaml_reader.cpp
  model_family.cpp
  scenario.cpp
  scenario_yaml.cpp
  scenario_schema.cpp
  data_directory.cpp
  ${OCPLAB_MODEL_FAMILY_FILES}
  ${CMAKE_CURRENT_BINARY_DIR}/model_families.cpp
)
target_link_libraries(ocplab_problems PUBLIC ocplab_core ocplab_integrators yaml-cpp nlohmann_json::nlohmann_json PRIVATE ocplab_warnings)
# data_directory(): the shipped scenarios and report scripts, in the source tree or installed.
include(GNUInstallDirs)
set_source_files_properties(data_directory.cpp PROPERTIES COMPILE_DEFINITIONS
  "OCPLAB_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\";OCPLAB_INSTALL_DATA_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/ocplab\"")
