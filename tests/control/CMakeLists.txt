# One executable per header of include/quadctl/control (and trajectory/flat_reference.hpp, which
# the controller owns).
quadctl_add_test(control_types_test SOURCES types_test.cpp LABELS control)
quadctl_add_test(control_baseline_controller_test SOURCES baseline_controller_test.cpp LABELS control)
