# One executable per header under include/quadctl/trajectory/.
foreach(header polynomial min_snap flat_trajectory analytic)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${header}_test.cpp)
  quadctl_add_test(trajectory_${header}_test SOURCES ${header}_test.cpp LABELS trajectory)
  endif()
endforeach()
