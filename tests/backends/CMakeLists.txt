ocplab_add_test(test_backends
  SOURCES test_ipopt.cpp test_ipopt_ocp.cpp test_model_plugin.cpp extending_example.cpp test_transcription.cpp test_slsqp.cpp test_option_tables.cpp test_soft_ocp.cpp
          ../support/nlp_check.cpp
  LIBS ocplab_backends ocplab_problems)
target_compile_definitions(test_backends PRIVATE OCPLAB_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

ocplab_add_test(test_qp
  SOURCES test_qp_structured.cpp test_qp_condensed.cpp test_qp_json.cpp test_qp_soft.cpp ../support/qp_samples.cpp
  LIBS ocplab_qp)

ocplab_add_test(test_rti
  SOURCES test_rti.cpp
  LIBS ocplab_backends ocplab_problems)

ocplab_add_test(test_altro
  SOURCES test_altro.cpp
  LIBS ocplab_backends ocplab_problems)

ocplab_add_test(test_nlopt
  SOURCES test_nlopt.cpp
  LIBS ocplab_nlopt)

ocplab_add_test(test_soft_planners
  SOURCES test_soft_planners.cpp ../support/nlp_check.cpp
  LIBS ocplab_backends ocplab_problems)

ocplab_add_test(test_free_time
  SOURCES test_free_time.cpp ../support/nlp_check.cpp
  LIBS ocplab_backends ocplab_problems)
