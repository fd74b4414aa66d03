ocplab_add_test(test_backends
  SOURCES test_ipopt.cpp test_ipopt_ocp.cpp test_transcription.cpp ../support/nlp_check.cpp
  LIBS ocplab_backends ocplab_problems)
