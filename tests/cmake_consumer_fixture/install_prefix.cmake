# cmake -P driver: a fresh install of BUILD_DIR into PREFIX.
file(REMOVE_RECURSE "${PREFIX}")
execute_process(COMMAND "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${PREFIX}"
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install ${BUILD_DIR} --prefix ${PREFIX} failed (exit ${rc})")
endif()
if(NOT EXISTS "${PREFIX}/${CONFIG_SUBDIR}/quadctlConfig.cmake")
  message(FATAL_ERROR "the install has no ${CONFIG_SUBDIR}/quadctlConfig.cmake")
endif()
