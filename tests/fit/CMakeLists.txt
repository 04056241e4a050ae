# liftmpc-fit tests (only when the fit library could be built).
if(TARGET liftmpc_fit_core)
  liftmpc_add_test(test_fit_data SOURCES test_fit_data.cpp LIBS liftmpc_fit_core)
  liftmpc_add_test(test_fit_identify SOURCES test_fit_identify.cpp LIBS liftmpc_fit_core)
  if(LIFTMPC_FIT_HAVE_VERIFY)
    liftmpc_add_test(test_fit_verify SOURCES test_fit_verify.cpp LIBS liftmpc_fit_core)
  endif()
endif()
