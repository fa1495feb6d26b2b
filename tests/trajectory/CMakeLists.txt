# One executable per header under include/quadctl/trajectory/.
foreach(header polynomial min_snap flat_trajectory analytic)
  quadctl_add_test(trajectory_${header}_test SOURCES ${header}_test.cpp LABELS trajectory)
endforeach()
