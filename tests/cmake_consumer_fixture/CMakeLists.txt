# The package works for a downstream CMake project: tests/cmake_consumer is configured, built and
# run against (a) this build tree (quadctlConfig.cmake written by export()) and (b) an install
# of this build into a temporary prefix. The install's pkg-config file is checked too.
set(consumer_source ${PROJECT_SOURCE_DIR}/tests/cmake_consumer)
set(work ${CMAKE_CURRENT_BINARY_DIR})
set(prefix ${work}/install-prefix)
set(driver ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)

add_test(NAME cmake_consumer.build_tree
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${consumer_source} -DBUILD_DIR=${work}/build-tree
    -DGENERATOR=${CMAKE_GENERATOR} -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DQUADCTL_DIR=${PROJECT_BINARY_DIR} -P ${driver})

add_test(NAME cmake_consumer.install
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DPREFIX=${prefix}
    -DCONFIG_SUBDIR=${QUADCTL_CMAKE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/install_prefix.cmake)
add_test(NAME cmake_consumer.install_tree
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${consumer_source} -DBUILD_DIR=${work}/install-tree
    -DGENERATOR=${CMAKE_GENERATOR} -DCXX_COMPILER=${CMAKE_CXX_COMPILER} -DPREFIX=${prefix}
    -P ${driver})
add_test(NAME cmake_consumer.uninstall COMMAND ${CMAKE_COMMAND} -E rm -rf ${prefix})

set_tests_properties(cmake_consumer.install PROPERTIES FIXTURES_SETUP quadctl_install)
set_tests_properties(cmake_consumer.install_tree PROPERTIES FIXTURES_REQUIRED quadctl_install)
set_tests_properties(cmake_consumer.uninstall PROPERTIES FIXTURES_CLEANUP quadctl_install)

find_program(QUADCTL_PKG_CONFIG pkg-config)
if(QUADCTL_PKG_CONFIG)
  add_test(NAME cmake_consumer.pkg_config
    COMMAND ${CMAKE_COMMAND} -DPKG_CONFIG=${QUADCTL_PKG_CONFIG} -DPREFIX=${prefix}
      -DSOURCE=${consumer_source}/main.cpp -DOUTPUT=${work}/pkg-config-consumer
      -DCXX_COMPILER=${CMAKE_CXX_COMPILER} -P ${CMAKE_CURRENT_SOURCE_DIR}/pkg_config_check.cmake)
  set_tests_properties(cmake_consumer.pkg_config PROPERTIES FIXTURES_REQUIRED quadctl_install)
endif()

set_tests_properties(cmake_consumer.build_tree cmake_consumer.install cmake_consumer.install_tree
  cmake_consumer.uninstall PROPERTIES LABELS cmake_consumer)
if(QUADCTL_PKG_CONFIG)
  set_tests_properties(cmake_consumer.pkg_config PROPERTIES LABELS cmake_consumer)
endif()
