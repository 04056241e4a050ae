# cmake -DFASTDDSGEN=... -DIDL=... -DOUT_DIR=... -DOUTPUTS="a;b;..." -P run_fastddsgen.cmake
# Runs fastddsgen on IDL into OUT_DIR and checks that it wrote every file of OUTPUTS.
# fastddsgen can exit 0 having written only part of them (seen once on the shared
# 2-core machine: liftmpc.h/.cxx without liftmpcPubSubTypes.*, and every DDS source
# then failed to compile far from the cause): it is run again, up to three times,
# then the build stops naming the missing file.
file(MAKE_DIRECTORY ${OUT_DIR})
foreach(attempt 1 2 3)
  foreach(f ${OUTPUTS})
    file(REMOVE ${f})
  endforeach()
  execute_process(COMMAND ${FASTDDSGEN} -replace -cs -d ${OUT_DIR} ${IDL} RESULT_VARIABLE rc)
  set(missing "")
  foreach(f ${OUTPUTS})
    if(NOT EXISTS ${f})
      list(APPEND missing ${f})
    endif()
  endforeach()
  if(rc EQUAL 0 AND NOT missing)
    return()
  endif()
  message(WARNING "fastddsgen (attempt ${attempt}): exit ${rc}, did not write: ${missing}")
endforeach()
message(FATAL_ERROR "fastddsgen failed three times on ${IDL} (exit ${rc}); missing: ${missing}")
