find_package(GTest REQUIRED)
include(GoogleTest)

# quadctl_add_test(<name> SOURCES ... [LIBS ...] [LABELS ...])
# One executable per header under test; each TEST becomes its own ctest entry.
function(quadctl_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE quadctl_dev quadctl_test_support GTest::gtest
    GTest::gtest_main ${ARG_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

add_library(quadctl_test_support INTERFACE)
target_include_directories(quadctl_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

foreach(area core model trajectory control estimation closed_loop sim cli cmake_consumer_fixture)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
